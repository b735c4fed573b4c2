"""``python benchmarks/physics.py``: per-step cost of the simulator side of the HIL loop, printed, never asserted.

Prints the cost of a 0.01 s step for (1) the boat physics alone, the baseline, (2) the
sensors on top of it (the whole Simulation.step), and (3) the full HIL side: HilRunner's
loop itself, building and framing every message it sends to the vehicle and the truth
endpoint and parsing the vehicle's answers, against stand-in links that answer at once
(the sockets' system calls are excluded: benchmarks/realtime.py measures the whole
process); (2) and (3) also as ratios to the baseline. Commands sweep the rudder and
throttle so that every branch runs.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from benchmarks.figures import Cost, print_against_baseline  # noqa: E402
from sitl.boat import Boat, BoatParams, Environment  # noqa: E402
from sitl.hil import DEFAULT_FRAME_STEPS, HilRunner, time_usec  # noqa: E402
from sitl.hil_messages import mavlink  # noqa: E402
from sitl.mavlink_wire import Mavlink2Writer  # noqa: E402
from sitl.noise import NoiseSource  # noqa: E402
from sitl.scenario import SCENARIO_DIR, load_scenario  # noqa: E402
from sitl.simulation import DT_S, Simulation  # noqa: E402


def _commands(step: int) -> tuple[float, float]:
    phase = step * DT_S
    return math.sin(0.5 * phase), 0.5 + 0.4 * math.sin(0.1 * phase)


class _AnsweringVehicle:
    """A stand-in vehicle link: each datagram sent is answered at once with the next reply."""

    def __init__(self, replies: list[bytes]) -> None:
        self._replies = iter(replies)
        self._waiting: bytes | None = None

    def send(self, datagram: bytes) -> None:
        self._waiting = next(self._replies)

    def receive(self) -> bytes | None:
        reply, self._waiting = self._waiting, None
        return reply

    def wait(self, timeout_s: float) -> None:
        pass


class _TruthSink:
    """A stand-in truth link that drops what it is given."""

    def write(self, buffer: bytes) -> None:
        pass


def _replies(steps: int) -> list[bytes]:
    """The vehicle's HIL_ACTUATOR_CONTROLS for each frame of a run of steps, sweeping the commands."""
    writer = Mavlink2Writer(1, 1)
    replies = []
    for last_step in range(DEFAULT_FRAME_STEPS - 1, steps + DEFAULT_FRAME_STEPS, DEFAULT_FRAME_STEPS):
        rudder, throttle = _commands(last_step)
        controls = (0.0, 0.0, rudder, throttle) + (0.0,) * 12
        fields = (time_usec(last_step * DT_S), 0, *controls, 0)
        replies.append(writer.frame(mavlink.MAVLink_hil_actuator_controls_message, fields))
    return replies


def _seconds_per_step(run: Callable[[int], None], steps: int) -> float:
    start = time.perf_counter()
    run(steps)
    return (time.perf_counter() - start) / steps


def main(argv: list[str] | None = None) -> int:
    """Run the three timings and print them, against the baseline; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per timing (default 20000)")
    parser.add_argument("--scenario", default=str(SCENARIO_DIR / "current_and_wind.toml"))
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)

    environment = Environment(scenario.current, scenario.wind, scenario.waves)
    boat = Boat(BoatParams(), environment, NoiseSource(np.random.default_rng(0)), DT_S)

    def physics(steps: int) -> None:
        for step in range(steps):
            boat.step(*_commands(step))

    sim = Simulation(scenario)

    def sensors(steps: int) -> None:
        for step in range(steps):
            sim.step(*_commands(step))

    hil_sim = Simulation(scenario)
    vehicle = _AnsweringVehicle(_replies(args.steps))
    runner = HilRunner(hil_sim, vehicle, _TruthSink(), 0.0, 1)

    def hil_side(steps: int) -> None:
        runner.run(max_steps=steps)

    baseline = Cost("physics (Boat.step)", _seconds_per_step(physics, args.steps))
    costs = [Cost("physics + sensors (Simulation.step)", _seconds_per_step(sensors, args.steps)),
             Cost("full HIL side (HilRunner, links stubbed)", _seconds_per_step(hil_side, args.steps))]
    print_against_baseline(f"sitl per-step cost, {args.steps} steps of {DT_S * 1e3:.0f} ms, scenario {args.scenario}",
                           baseline, costs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
