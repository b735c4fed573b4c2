"""The tuning run: throttle held at a few levels, rudder doublets at some of them.

Each level is held straight long enough for the speed to settle (the surge time constant
of a small boat is a few seconds); at the levels listed for a yaw test, doublets follow:
+delta for one step time, -delta for two, +delta for one, then centred. A doublet leaves the
heading where it began, so the run stays a string of straight lines on the water.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TuningPlan:
    """What the tuning run does; throttles are fractions 0..1 (ascending), angles rad, times s."""

    throttles: tuple[float, ...] = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)
    yaw_test_throttles: tuple[float, ...] = (0.3, 0.5, 0.6)
    """Levels with rudder doublets: about 0.8, 1.4 and 1.7 m/s on the simulated catamaran."""
    settle_s: float = 12.0
    """Straight run at each level before any doublet (covers 3 surge time constants of 4 s)."""
    rudder_rad: float = math.radians(5.0)
    step_s: float = 3.0
    """Duration of each half of a doublet's first and last steps: several yaw time constants."""
    doublets: int = 2
    rudder_travel_rad: float = math.radians(45.0)
    """Rudder angle of a full (+-1) command: the vehicle's RUDDER_MAX."""


@dataclass(frozen=True)
class Hold:
    """Throttle (0..1) and rudder (-1..1) commands held from start_s for duration_s."""

    start_s: float
    duration_s: float
    throttle: float
    rudder: float


def doublet_rudders(plan: TuningPlan) -> list[tuple[float, float]]:
    """(rudder command, duration) of one doublet and the centred pause after it."""
    command = plan.rudder_rad / plan.rudder_travel_rad
    return [(command, plan.step_s), (-command, 2.0 * plan.step_s), (command, plan.step_s), (0.0, plan.step_s)]


def schedule(plan: TuningPlan) -> list[Hold]:
    """Every hold of the run in order, ending with the motor stopped and the rudder centred."""
    holds: list[Hold] = []
    time_s = 0.0
    for throttle in plan.throttles:
        pieces = [(0.0, plan.settle_s)]
        if any(math.isclose(throttle, level) for level in plan.yaw_test_throttles):
            pieces += doublet_rudders(plan) * plan.doublets
        for rudder, duration in pieces:
            holds.append(Hold(time_s, duration, throttle, rudder))
            time_s += duration
    holds.append(Hold(time_s, plan.settle_s, 0.0, 0.0))
    return holds


def duration_s(plan: TuningPlan) -> float:
    """How long the whole run takes."""
    last = schedule(plan)[-1]
    return last.start_s + last.duration_s


def command_at(holds: list[Hold], elapsed_s: float) -> Hold | None:
    """The hold in force ``elapsed_s`` after the start (None once the run is over)."""
    for hold in holds:
        if hold.start_s <= elapsed_s < hold.start_s + hold.duration_s:
            return hold
    return None
