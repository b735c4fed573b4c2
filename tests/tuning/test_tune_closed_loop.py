"""``mavboat tune`` on the simulator: the tuning run driven through the vehicle's MAVLink port in
the closed loop, identified from the state log alone, against the model's own K, T and speeds
(``sitl.identify``, from truth in flat water, at the same throttles)."""

import pytest

from benchmarks.tune import CALM, sail_tuning_run
from mavboat.tuning.analysis import tune_log
from sitl.identify import nomoto_fit, steady_run
from sitl.scenario import load_scenario


@pytest.mark.slow
def test_tune_recovers_the_models_hull(tmp_path):
    run = sail_tuning_run(tmp_path, load_scenario(CALM), seed=1)
    result = tune_log(run)
    assert len(result.yaw_fits) == 3 and result.rejected == ()
    for fit in result.yaw_fits:
        model = nomoto_fit(fit.throttle)
        assert fit.speed_m_s == pytest.approx(model.speed_m_s, rel=0.03)
        assert fit.gain_per_s == pytest.approx(model.gain_per_s, rel=0.15)
        assert fit.time_constant_s == pytest.approx(model.time_constant_s, rel=0.15)
    for point in result.speed_points:
        assert point.speed_m_s == pytest.approx(steady_run(point.throttle).speed_m_s, rel=0.03)
