"""`python -m sitl.bench`: per-step cost of the simulator side of the HIL loop.

Prints microseconds per 0.01 s step for (1) the boat physics alone, (2) the sensors on top
of it (the whole Simulation.step), and (3) the full HIL-side step: Simulation.step plus
building and packing every message the HIL loop sends (sockets excluded). Commands sweep
the rudder and throttle so that every branch runs.
"""

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from sitl.boat import Boat, BoatParams, Environment
from sitl.hil import TRUTH_PERIOD_STEPS, sensor_messages, truth_messages
from sitl.hil_messages import mavlink
from sitl.noise import NoiseSource
from sitl.scenario import SCENARIO_DIR, load_scenario
from sitl.simulation import DT_S, Simulation


def _commands(step: int) -> tuple[float, float]:
    phase = step * DT_S
    return math.sin(0.5 * phase), 0.5 + 0.4 * math.sin(0.1 * phase)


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
    packer = mavlink.MAVLink(None, srcSystem=1, srcComponent=25)

    def hil_side(steps: int) -> None:
        for step in range(steps):
            for message in sensor_messages(hil_sim):
                message.pack(packer)
            hil_sim.step(*_commands(step))
            if hil_sim.step_index % TRUTH_PERIOD_STEPS == 0:
                for message in truth_messages(hil_sim):
                    message.pack(packer)

    print(f"sitl per-step cost, {args.steps} steps of {DT_S * 1e3:.0f} ms, scenario {args.scenario}")
    for label, run in (
        ("physics (Boat.step)", physics),
        ("physics + sensors (Simulation.step)", sensors),
        ("full HIL side (step + build + pack)", hil_side),
    ):
        print(f"  {label:<40} {_microseconds_per_step(run, args.steps):7.1f} us/step")


if __name__ == "__main__":
    main()
