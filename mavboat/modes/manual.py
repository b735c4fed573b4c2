"""MANUAL: the pilot's sticks straight to rudder and throttle (RC, or the ground station's)."""

from __future__ import annotations

from mavboat.modes.base import Mode, ModeNumber
from mavboat.state import Setpoint


class ManualMode(Mode):
    """Pass the pilot's steering and throttle through; neutral when no pilot input is fresh."""

    number = ModeNumber.MANUAL
    uses_pilot_input = True

    def update(self, now_s: float) -> Setpoint:
        sticks = self.ctx.pilot.sticks(now_s)
        return Setpoint(rudder=sticks.steering, throttle=sticks.throttle)
