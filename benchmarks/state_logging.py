"""``python benchmarks/state_logging.py``: what recording costs the loop, printed, never asserted.

A vehicle sails the Lake Vicchio diamond in the in-process closed loop
(``mavboat.closed_loop``) for a minute of simulated time. The baseline is the vehicle's
own work per lockstep frame (``Vehicle.on_events``: sensors in, tasks, actuators out,
without recording), timed over the next ten seconds. Then, on its state as it is at the end:
1. one state row read off the vehicle (``state_row``);
2. one row appended to the state log, block writes included (amortised over the rows);
3. one call of the whole recorder hook, row included;
4. one message into the tlog (buffer, timestamp, block writes amortised);
each as a ratio to the baseline; and the size of a row, in bytes and MB per hour at the
control rate of the default lockstep frame (one row per frame: 20 Hz) and at the full
50 Hz (20 ms frames, or a live IMU).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import mavboat  # noqa: E402, F401  (MAVLink 2 before pymavlink loads)
from benchmarks.figures import Cost, print_against_baseline  # noqa: E402
from mavboat.closed_loop import ClosedLoop  # noqa: E402
from mavboat.helm import CONTROL_RATE_HZ  # noqa: E402
from mavboat.logs.recorder import RunRecorder  # noqa: E402
from mavboat.logs.state_columns import STATE_COLUMNS, state_row  # noqa: E402
from mavboat.logs.state_log import row_dtype  # noqa: E402
from mavboat.logs.tlog import LINK_SENT  # noqa: E402
from mavboat.mavlink import mavlink  # noqa: E402
from mavboat.modes import ModeNumber  # noqa: E402
from mission.lake_vicchio import lake_vicchio_mission  # noqa: E402
from sitl.hil import DEFAULT_FRAME_STEPS  # noqa: E402
from sitl.simulation import DT_S  # noqa: E402


def _sailing_loop(state_dir: Path, seconds: float) -> ClosedLoop:
    """A closed loop whose vehicle has sailed ``seconds`` of the Lake Vicchio mission in AUTO."""
    loop = ClosedLoop(state_dir)
    loop.vehicle.mission_service.replace(lake_vicchio_mission())
    loop.wait_ready()
    loop.arm()
    loop.vehicle.modes.set_mode(ModeNumber.AUTO, "benchmark")
    loop.run(seconds)
    return loop


def _vehicle_frame_s(loop: ClosedLoop, seconds: float) -> float:
    """Mean seconds the vehicle spends on one lockstep frame (``on_events``) over ``seconds`` more of sailing."""
    vehicle = loop.vehicle
    handle_frame = vehicle.on_events
    spent: list[float] = []

    def timed(events) -> None:
        started = time.perf_counter()
        handle_frame(events)
        spent.append(time.perf_counter() - started)

    vehicle.on_events = timed
    try:
        loop.run(seconds)
    finally:
        del vehicle.on_events
    return sum(spent) / len(spent)


def _per_call_s(action: Callable[[], object], calls: int) -> float:
    started = time.perf_counter()
    for _ in range(calls):
        action()
    return (time.perf_counter() - started) / calls


def main(argv: list[str] | None = None) -> int:
    """Print the figures; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=50_000, help="calls per figure")
    parser.add_argument("--baseline-seconds", type=float, default=10.0,
                        help="simulated seconds of sailing over which the vehicle's frame is timed")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        loop = _sailing_loop(folder / "state", 60.0)
        vehicle = loop.vehicle
        baseline = Cost("the vehicle's frame, without recording", _vehicle_frame_s(loop, args.baseline_seconds))
        now = vehicle.clock.now_s()
        recorder = RunRecorder(folder, lambda: 1.7e9 + vehicle.clock.now_s(), {"bench": True})
        message = mavlink.MAVLink_attitude_message(1234, 0.1, 0.2, 0.3, 0.01, 0.02, 0.03)
        message.pack(mavlink.MAVLink(None, 1, 1))
        actions = (
            ("state row read off the vehicle", lambda: state_row(vehicle, now)),
            ("row appended to the state log (blocks amortised)",
             lambda: recorder.state_log.append(state_row(vehicle, now))),
            ("whole recorder hook (one state row)", lambda: recorder.record(vehicle, now)),
            ("message into the tlog", lambda: recorder.tlog.record(message, LINK_SENT)),
        )
        costs = [Cost(label, _per_call_s(action, args.rows)) for label, action in actions]
        print_against_baseline(f"mavboat logs: cost of recording, {args.rows} calls each", baseline, costs)
        recorder.close()
        loop.close()
    row_bytes = row_dtype(STATE_COLUMNS).itemsize + 12 / 50  # a 12-byte block header every 50 rows
    default_rate_hz = min(CONTROL_RATE_HZ, 1.0 / (DEFAULT_FRAME_STEPS * DT_S))
    print(f"  state row: {len(STATE_COLUMNS)} columns, {row_bytes:.0f} bytes, "
          f"{row_bytes * default_rate_hz * 3600 / 1e6:.0f} MB per hour at {default_rate_hz:.0f} Hz "
          f"(default lockstep frame), {row_bytes * CONTROL_RATE_HZ * 3600 / 1e6:.0f} at {CONTROL_RATE_HZ:.0f} Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
