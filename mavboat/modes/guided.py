"""GUIDED: go where the ground station points (DO_REPOSITION, SET_POSITION_TARGET_GLOBAL_INT,
a "go here" MISSION_ITEM), then keep station; with no target yet, keep station where it is."""

from __future__ import annotations

import math
from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.mavlink import mavlink
from mavboat.modes.base import Mode, ModeContext, ModeNumber
from mavboat.navigation.station import DRIFT, StationKeeper
from mavboat.state import Setpoint


class GuidedMode(Mode):
    """Go to the latest target; MISSION_ITEM_REACHED(0) on arrival, as Rover sends."""

    number = ModeNumber.GUIDED
    needs_position = True
    autonomous = True

    def __init__(self, ctx: ModeContext) -> None:
        super().__init__(ctx)
        self.station = StationKeeper()
        self.leg: Leg | None = None
        self.arrived = False
        self.hold_at: GeoPoint | None = None

    def enter(self, now_s: float) -> str | None:
        refusal = super().enter(now_s)
        if refusal:
            return refusal
        self.station.reset()
        self.leg = None
        self.arrived = False
        self.hold_at = GeoPoint(self.ctx.state.nav.lat_deg, self.ctx.state.nav.lon_deg)
        return None

    def go_to(self, lat_deg: float, lon_deg: float, speed_m_s: float | None) -> None:
        """Sail to the point from where the boat is now."""
        speed = speed_m_s if speed_m_s and speed_m_s > 0 else float(self.ctx.params["WP_SPEED"])
        self.leg = Leg(
            seq=0, command=mavlink.MAV_CMD_NAV_WAYPOINT,
            origin=GeoPoint(self.ctx.state.nav.lat_deg, self.ctx.state.nav.lon_deg), target=GeoPoint(lat_deg, lon_deg),
            acceptance_radius_m=float(self.ctx.params["WP_RADIUS"]), hold_time_s=math.inf, speed_m_s=speed,
        )
        self.arrived = False
        self.station.reset()
        self.ctx.helm.navigator.reset()

    def update(self, now_s: float) -> Setpoint:
        nav = self.ctx.state.nav
        if not nav.position_ok:
            return DRIFT
        if self.leg is None:
            return self.station.setpoint(self.hold_at.lat_deg, self.hold_at.lon_deg, nav, self.ctx.params)
        if not self.arrived and self.ctx.helm.navigator.reached(self.leg, GeoPoint(nav.lat_deg, nav.lon_deg)):
            self.arrived = True
            self.ctx.broadcast(mavlink.MAVLink_mission_item_reached_message(0))
            self.ctx.status.info("Reached destination")
        if self.arrived:
            return self.station.setpoint(self.leg.target.lat_deg, self.leg.target.lon_deg, nav, self.ctx.params)
        guidance = self.ctx.helm.guide(self.leg)
        return Setpoint(heading_rad=guidance.heading_rad, speed_m_s=guidance.speed_m_s)
