"""RTL: sail the straight line home, then keep station there (a boat loiters, as in Rover)."""

from __future__ import annotations

import dataclasses
import math
from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.mavlink import mavlink
from mavboat.modes.base import Mode, ModeContext, ModeNumber
from mavboat.navigation.station import StationKeeper
from mavboat.state import Setpoint


class RtlMode(Mode):
    """Return to home along the leg from where RTL began; station keeping on arrival."""

    number = ModeNumber.RTL
    needs_position = True
    autonomous = True
    can_arm_in = False

    def __init__(self, ctx: ModeContext) -> None:
        super().__init__(ctx)
        self.station = StationKeeper()
        self.leg: Leg | None = None
        self.arrived = False

    def enter(self, now_s: float) -> str | None:
        if self.ctx.state.home is None:
            return "RTL: home not set"
        refusal = super().enter(now_s)
        if refusal:
            return refusal
        self.station.reset()
        speed = self.ctx.params["RTL_SPEED"] or self.ctx.params["WP_SPEED"]
        self.leg = Leg(
            seq=0, command=mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
            origin=GeoPoint(self.ctx.state.nav.lat_deg, self.ctx.state.nav.lon_deg),
            target=GeoPoint(self.ctx.state.home.lat_deg, self.ctx.state.home.lon_deg),
            acceptance_radius_m=float(self.ctx.params["WP_RADIUS"]), hold_time_s=math.inf, speed_m_s=float(speed),
        )
        self.arrived = False
        self.ctx.helm.navigator.reset()
        return None

    def change_speed(self, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED while returning: this return goes at ``speed_m_s``."""
        self.leg = dataclasses.replace(self.leg, speed_m_s=speed_m_s)

    def update(self, now_s: float) -> Setpoint:
        nav = self.ctx.state.nav
        if not self.arrived and self.ctx.helm.navigator.reached(self.leg, GeoPoint(nav.lat_deg, nav.lon_deg)):
            self.arrived = True
            self.ctx.status.info("Reached destination")
        if self.arrived:
            return self.station.setpoint(self.leg.target.lat_deg, self.leg.target.lon_deg, nav, self.ctx.params)
        guidance = self.ctx.helm.guide(self.leg)
        return Setpoint(heading_rad=guidance.heading_rad, speed_m_s=guidance.speed_m_s)
