"""The gains formula against docs/control.md, the speed interpolation and the throttle map."""

import pytest

from mavboat.control.speed import PARAMS as SPEED_PARAMS
from mavboat.control.steering import PARAMS as STEERING_PARAMS
from mavboat.tuning.gains import fit_throttle_map, heading_gains, nomoto_at_speed

DEFAULTS = {spec.name: spec.default for spec in STEERING_PARAMS + SPEED_PARAMS}


def test_the_docs_hull_gives_the_default_gains():
    """docs/control.md: K 2.3 /s, T 0.23 s at CRUISE_SPEED give STR_ANG_P 0.62, STR_RATE_D 0.07, STR_ANG_I 0.15."""
    gains = heading_gains(2.3, 0.23)
    assert gains.kp == pytest.approx(DEFAULTS["STR_ANG_P"], abs=0.01)
    assert gains.kd == pytest.approx(DEFAULTS["STR_RATE_D"], abs=0.01)
    assert gains.ki == pytest.approx(DEFAULTS["STR_ANG_I"], abs=0.01)
    assert gains.nomoto_k_per_s == DEFAULTS["STR_NOMOTO_K"]


def test_pole_placement_closes_the_loop_at_omega_n_and_zeta():
    """T psi'' + (1 + K Kd) psi' + K Kp psi = 0 has omega_n^2 = K Kp / T and 2 zeta omega_n = (1 + K Kd) / T."""
    k, t = 1.3, 0.9
    gains = heading_gains(k, t, omega_n_rad_s=2.0, zeta=0.8)
    assert k * gains.kp / t == pytest.approx(4.0)
    assert (1.0 + k * gains.kd) / t == pytest.approx(2.0 * 0.8 * 2.0)


def test_a_hull_that_damps_itself_gets_no_negative_derivative():
    assert heading_gains(2.0, 0.1).kd == 0.0
    with pytest.raises(ValueError):
        heading_gains(0.0, 0.3)


def test_nomoto_fits_are_brought_to_cruise_speed():
    speeds = [0.8, 1.4]
    k, t = nomoto_at_speed(speeds, [1.2 * u for u in speeds], [0.4 / u for u in speeds], 1.67)
    assert (k, t) == pytest.approx((1.2 * 1.67, 0.4 / 1.67))
    # A hull whose K' drifts with speed: the line through the fits, not K ~ U from the origin.
    k, _ = nomoto_at_speed([0.8, 1.4, 1.7], [0.9, 1.9, 2.4], [0.4, 0.3, 0.27], 1.7)
    assert k == pytest.approx(2.4, abs=0.03)
    # One speed only: K ~ U, T ~ 1/U.
    assert nomoto_at_speed([1.0], [1.5], [0.5], 2.0) == pytest.approx((3.0, 0.25))


def test_the_throttle_map_recovers_the_line():
    throttles = [0.2, 0.4, 0.6, 0.8]
    speeds = [1.67 * (x - 0.06) / (0.59 - 0.06) for x in throttles]
    line = fit_throttle_map(throttles, speeds)
    assert line.zero_throttle == pytest.approx(0.06)
    assert line.throttle_for(1.67) == pytest.approx(0.59)
    assert line.r_squared == pytest.approx(1.0)
    with pytest.raises(ValueError, match="two throttles"):
        fit_throttle_map([0.5, 0.5], [1.0, 1.1])
    with pytest.raises(ValueError, match="falls"):
        fit_throttle_map([0.3, 0.5], [1.0, 0.8])
