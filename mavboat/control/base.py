"""What every heading and speed controller offers, so that NAV_TYPE can swap them.

mavboat's controllers and the thesis' PIDs stand behind these two interfaces: the helm
hands each the desired value, the navigation state, the time since the last control
step and the vehicle time (the thesis' PIDs keep their own 50 ms sample clock); the speed
controller also what is known of the water current and the battery voltage.
"""

from __future__ import annotations

from typing import Protocol

from mavboat.control.speed import UNKNOWN_CONDITIONS, SpeedConditions, SpeedOutput
from mavboat.control.steering import SteeringOutput
from mavboat.state import NavState


class HeadingControl(Protocol):
    """A heading controller: desired heading (true, rad) to a rudder command."""

    def reset(self) -> None:
        """Forget integrators and held samples (a new mode, or the outputs held safe)."""
        ...

    def update(self, desired_rad: float, nav: NavState, dt_s: float, now_s: float) -> SteeringOutput:
        """Rudder that turns the boat in ``nav`` to ``desired_rad``."""
        ...


class SpeedControl(Protocol):
    """A speed controller: desired speed over ground (m/s) to a throttle command."""

    def reset(self) -> None:
        """Forget integrators and held samples."""
        ...

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float,
               conditions: SpeedConditions = UNKNOWN_CONDITIONS) -> SpeedOutput:
        """Throttle that makes good ``desired_m_s`` for the boat in ``nav`` (in the current and on
        the battery of ``conditions``, for a controller that uses them)."""
        ...
