"""``python -m mavboat.logs.bench``: what recording costs the loop, printed, never asserted.

A vehicle sails the Lake Vicchio diamond in process (the simulator stepped directly, its
HIL messages decoded by the vehicle's own backend) for a minute of simulated time, then,
on its state as it is at the end:
1. one state row read off the vehicle (``state_row``);
2. one row appended to the state log, block writes included (amortised over the rows);
3. one call of the whole recorder hook, row included;
4. one message into the tlog (buffer, timestamp, block writes amortised);
and the size of a row, in bytes and MB per hour at the control rate of the default lockstep frame
(one row per frame: 20 Hz) and at the full 50 Hz (20 ms frames, or a live IMU).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Callable

import mavboat  # noqa: F401  (MAVLink 2 before pymavlink loads)
from mavboat.clock import SimClock
from mavboat.hal.sitl import HilBackend, InProcessHilLink
from mavboat.link.router import Router
from mavboat.logs.recorder import RunRecorder
from mavboat.logs.state_columns import STATE_COLUMNS, state_row
from mavboat.logs.state_log import row_dtype
from mavboat.logs.tlog import LINK_SENT
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mavboat.vehicle import CONTROL_RATE_HZ, Vehicle, VehicleConfig


def _sailing_vehicle(state_dir: Path, seconds: float) -> Vehicle:
    """A vehicle that has sailed ``seconds`` of the Lake Vicchio mission in AUTO."""
    from mission.lake_vicchio import lake_vicchio_mission
    from sitl.hil import commands_from_controls, sensor_messages
    from sitl.scenario import Scenario
    from sitl.simulation import Simulation

    sim = Simulation(Scenario.default(), seed=1)
    wire = InProcessHilLink()
    backend = HilBackend(wire)
    vehicle = Vehicle(VehicleConfig(state_dir=state_dir), SimClock(), backend, Router([], 1, 1))
    vehicle.mission_service.replace(lake_vicchio_mission())

    def step() -> None:
        events = [e for e in (backend.convert(m.get_msgId(), m) for m in sensor_messages(sim)) if e is not None]
        vehicle.on_events(events)
        sim.step(*commands_from_controls(wire.last_controls()))

    while vehicle.arming.prearm_failures() and sim.time_s < 30.0:
        step()
    vehicle.arming.arm()
    vehicle.modes.set_mode(ModeNumber.AUTO, "bench")
    end = sim.time_s + seconds
    while sim.time_s < end:
        step()
    return vehicle


def _per_call_us(action: Callable[[], object], calls: int) -> float:
    started = time.perf_counter()
    for _ in range(calls):
        action()
    return (time.perf_counter() - started) / calls * 1e6


def main(argv: list[str] | None = None) -> int:
    """Print the figures; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=50_000, help="calls per figure")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        vehicle = _sailing_vehicle(folder / "state", 60.0)
        now = vehicle.clock.now_s()
        recorder = RunRecorder(folder, lambda: 1.7e9 + vehicle.clock.now_s(), {"bench": True})
        message = mavlink.MAVLink_attitude_message(1234, 0.1, 0.2, 0.3, 0.01, 0.02, 0.03)
        message.pack(mavlink.MAVLink(None, 1, 1))
        figures = (
            ("state row read off the vehicle", lambda: state_row(vehicle, now)),
            ("row appended to the state log (blocks amortised)",
             lambda: recorder.state_log.append(state_row(vehicle, now))),
            ("whole recorder hook (one state row)", lambda: recorder.record(vehicle, now)),
            ("message into the tlog", lambda: recorder.tlog.record(message, LINK_SENT)),
        )
        print(f"mavboat logs: cost of recording, {args.rows} calls each")
        for label, action in figures:
            print(f"  {label:<52} {_per_call_us(action, args.rows):6.2f} us")
        recorder.close()
    row_bytes = row_dtype(STATE_COLUMNS).itemsize + 12 / 50  # a 12-byte block header every 50 rows
    from sitl.hil import DEFAULT_FRAME_STEPS
    from sitl.simulation import DT_S

    default_rate_hz = min(CONTROL_RATE_HZ, 1.0 / (DEFAULT_FRAME_STEPS * DT_S))
    print(f"  state row: {len(STATE_COLUMNS)} columns, {row_bytes:.0f} bytes, "
          f"{row_bytes * default_rate_hz * 3600 / 1e6:.0f} MB per hour at {default_rate_hz:.0f} Hz "
          f"(default lockstep frame), {row_bytes * CONTROL_RATE_HZ * 3600 / 1e6:.0f} at {CONTROL_RATE_HZ:.0f} Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
