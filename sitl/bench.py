"""`python -m sitl.bench`: per-step cost of the simulator side of the HIL loop.

Prints microseconds per 0.01 s step for (1) the boat physics alone, (2) the sensors on top
of it (the whole Simulation.step), and (3) the full HIL side: HilRunner's loop itself,
building and framing every message it sends to the vehicle and the truth endpoint and
parsing the vehicle's answers, against stand-in links that answer at once (the sockets'
system calls are excluded: benchmarks/realtime.py measures the whole process). Commands
sweep the rudder and throttle so that every branch runs.
"""

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from sitl.boat import Boat, BoatParams, Environment
from sitl.hil import DEFAULT_FRAME_STEPS, HilRunner, time_usec
from sitl.hil_messages import mavlink
from sitl.mavlink_wire import Mavlink2Writer
from sitl.noise import NoiseSource
from sitl.scenario import SCENARIO_DIR, load_scenario
from sitl.simulation import DT_S, Simulation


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


def _microseconds_per_step(run: Callable[[int], None], steps: int) -> float:
    start = time.perf_counter()
    run(steps)
    return (time.perf_counter() - start) / steps * 1e6


def main(argv: list[str] | None = None) -> None:
    """Run the three timings and print them."""
    parser = argparse.ArgumentParser(prog="python -m sitl.bench", description=__doc__.splitlines()[0])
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

    print(f"sitl per-step cost, {args.steps} steps of {DT_S * 1e3:.0f} ms, scenario {args.scenario}")
    for label, run in (
        ("physics (Boat.step)", physics),
        ("physics + sensors (Simulation.step)", sensors),
        ("full HIL side (HilRunner, links stubbed)", hil_side),
    ):
        print(f"  {label:<40} {_microseconds_per_step(run, args.steps):7.1f} us/step")


if __name__ == "__main__":
    main()
