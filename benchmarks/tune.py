"""``python benchmarks/tune.py``: ``mavboat tune`` on the simulator against the model's own figures.

Sails the tuning run (``mavboat.tuning.plan``) in the in-process closed loop, driven as the
ground station drives it (MANUAL, RC_CHANNELS_OVERRIDE through the vehicle's MAVLink port)
and recorded as ``mavboat sitl`` records a run, then identifies the hull from the state log
alone and prints, beside it, what ``python -m sitl.identify`` measures on the model from
truth at the same throttles: steady speed, Nomoto K and T. The gains it implies follow, as
``--param`` options for ``benchmarks/guidance.py``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mavboat.closed_loop import ClosedLoop  # noqa: E402
from mavboat.logs.recorder import RunRecorder  # noqa: E402
from mavboat.tuning.analysis import TuningResult, tune_log  # noqa: E402
from mavboat.tuning.driver import TuningDriver  # noqa: E402
from mavboat.tuning.plan import TuningPlan  # noqa: E402
from mavboat.tuning.report import format_report  # noqa: E402
from sitl.identify import nomoto_fit, steady_run  # noqa: E402
from sitl.scenario import Scenario, load_scenario  # noqa: E402

CALM = ROOT / "sitl" / "scenarios" / "calm.toml"


def sail_tuning_run(folder: Path, scenario: Scenario, seed: int, plan: TuningPlan = TuningPlan()) -> Path:
    """Fly ``plan`` in the closed loop, state log and tlog in ``folder/run``; return that folder."""
    run = folder / "run"
    run.mkdir(parents=True)
    loop = ClosedLoop(folder / "state", scenario=scenario, seed=seed)
    recorder = RunRecorder(run, lambda: loop.vehicle.clock.now_s(), {"benchmark": "tune"})
    recorder.attach(loop.vehicle)
    try:
        loop.wait_ready()
        driver = TuningDriver(plan)
        for message in driver.start_messages():
            loop.gcs_send(message)
        loop.arm()
        start_s = loop.sim.time_s
        while not driver.finished(elapsed := loop.sim.time_s - start_s):
            for message in driver.messages(elapsed):
                loop.gcs_send(message)
            loop.step()
        for message in driver.stop_messages():
            loop.gcs_send(message)
        loop.run(1.0)
    finally:
        recorder.close()
        loop.close()
    return run


def model_reference(result: TuningResult) -> list[str]:
    """Lines comparing the identified figures with sitl.identify's at the same throttles."""
    lines = ["Identified from the log vs the model (python -m sitl.identify, truth, flat water)",
             "  throttle  speed m/s (model)   K 1/s (model)  err     T s (model)  err"]
    for fit in result.yaw_fits:
        model = nomoto_fit(fit.throttle)
        k_err = fit.gain_per_s / model.gain_per_s - 1.0
        t_err = fit.time_constant_s / model.time_constant_s - 1.0
        lines.append(f"  {fit.throttle:8.2f}  {fit.speed_m_s:5.2f} ({model.speed_m_s:5.2f})"
                     f"   {fit.gain_per_s:5.2f} ({model.gain_per_s:5.2f})  {k_err:+5.1%}"
                     f"   {fit.time_constant_s:5.3f} ({model.time_constant_s:5.3f})  {t_err:+5.1%}")
    lines.append("  steady speed: throttle  log m/s  model m/s")
    for point in result.speed_points:
        lines.append(f"    {point.throttle:.2f}  {point.speed_m_s:.3f}  {steady_run(point.throttle).speed_m_s:.3f}")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Sail, identify, compare, print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=CALM, help="scenario TOML (default: calm water)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        run = sail_tuning_run(Path(folder), scenario, args.seed)
        sailed = time.perf_counter() - started
        result = tune_log(run)
        print(format_report(result), end="")
        print("\n".join(model_reference(result)))
        print("\nguidance.py options: " + " ".join(f"--param {n}={v:.4g}" for n, v in result.gains.params().items()))
        print(f"(tuning run sailed in {sailed:.0f} s of computer time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
