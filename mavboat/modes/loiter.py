"""LOITER: keep station where the mode was entered (ArduPilot Rover's boat loiter)."""

from __future__ import annotations

from mavboat.modes.base import Mode, ModeContext, ModeNumber
from mavboat.navigation.station import StationKeeper
from mavboat.state import Home, Setpoint


class LoiterMode(Mode):
    """Station keeping at the point where LOITER began."""

    number = ModeNumber.LOITER
    needs_position = True
    autonomous = True

    def __init__(self, ctx: ModeContext) -> None:
        super().__init__(ctx)
        self.station = StationKeeper()
        self.target: Home | None = None

    def enter(self, now_s: float) -> str | None:
        refusal = super().enter(now_s)
        if refusal:
            return refusal
        self.station.reset()
        self.target = Home(self.ctx.state.nav.lat_deg, self.ctx.state.nav.lon_deg, self.ctx.state.nav.alt_m)
        return None

    def update(self, now_s: float) -> Setpoint:
        return self.station.setpoint(self.target.lat_deg, self.target.lon_deg, self.ctx.state.nav, self.ctx.params)
