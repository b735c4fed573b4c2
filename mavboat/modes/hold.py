"""HOLD: motor stopped, rudder centred. A boat drifts in HOLD, as in ArduPilot Rover."""

from __future__ import annotations

from mavboat.modes.base import Mode, ModeNumber
from mavboat.state import Setpoint


_STOPPED = Setpoint(rudder=0.0, throttle=0.0)


class HoldMode(Mode):
    """Stop the motor and centre the rudder; the safe state every failsafe can fall back to."""

    number = ModeNumber.HOLD

    def update(self, now_s: float) -> Setpoint:
        return _STOPPED
