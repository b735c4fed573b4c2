"""RTL: sail the straight line home, then keep station there (a boat loiters, as in Rover)."""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.mavlink import mavlink
from mavboat.modes.base import Mode, ModeNumber
from mavboat.navigation.station import StationKeeper
from mavboat.state import Setpoint

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle


class RtlMode(Mode):
    """Return to home along the leg from where RTL began; station keeping on arrival."""

    number = ModeNumber.RTL
    needs_position = True
    autonomous = True
    can_arm_in = False

    def __init__(self) -> None:
        self.station = StationKeeper()
        self.leg: Leg | None = None
        self.arrived = False

    def enter(self, vehicle: "Vehicle", now_s: float) -> str | None:
        if vehicle.home is None:
            return "RTL: home not set"
        refusal = super().enter(vehicle, now_s)
        if refusal:
            return refusal
        self.station.reset()
        speed = vehicle.params["RTL_SPEED"] or vehicle.params["WP_SPEED"]
        self.leg = Leg(
            seq=0, command=mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
            origin=GeoPoint(vehicle.nav.lat_deg, vehicle.nav.lon_deg),
            target=GeoPoint(vehicle.home.lat_deg, vehicle.home.lon_deg),
            acceptance_radius_m=float(vehicle.params["WP_RADIUS"]), hold_time_s=math.inf, speed_m_s=float(speed),
        )
        self.arrived = False
        vehicle.navigator.reset()
        return None

    def change_speed(self, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED while returning: this return goes at ``speed_m_s``."""
        self.leg = dataclasses.replace(self.leg, speed_m_s=speed_m_s)

    def update(self, vehicle: "Vehicle", now_s: float) -> Setpoint:
        nav = vehicle.nav
        if not self.arrived and vehicle.navigator.reached(self.leg, GeoPoint(nav.lat_deg, nav.lon_deg)):
            self.arrived = True
            vehicle.status.info("Reached destination")
        if self.arrived:
            return self.station.setpoint(self.leg.target.lat_deg, self.leg.target.lon_deg, nav, vehicle.params)
        guidance = vehicle.guide(self.leg)
        return Setpoint(heading_rad=guidance.heading_rad, speed_m_s=guidance.speed_m_s)
