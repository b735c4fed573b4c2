"""AUTO: sail the mission (A-B-C-D with holds, DO_JUMP cycles, then home)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mission.errors import MissionError
from mission.geodesy import GeoPoint
from mission.sequencer import Phase
from mavboat.modes.base import Mode, ModeNumber
from mavboat.navigation.station import DRIFT, StationKeeper
from mavboat.state import Setpoint

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle


class AutoMode(Mode):
    """Follow the sequencer's legs with the selected navigator; keep station while holding."""

    number = ModeNumber.AUTO
    needs_position = True
    autonomous = True

    def __init__(self) -> None:
        self.station = StationKeeper()
        self._holding_seq: int | None = None

    def enter(self, vehicle: "Vehicle", now_s: float) -> str | None:
        if not vehicle.missions.has_mission:
            return "No Mission. Can't set AUTO."
        refusal = super().enter(vehicle, now_s)
        if refusal:
            return refusal
        for item in vehicle.missions.sequencer.mission.items[1:]:
            if item.is_global and (item.x or item.y) and vehicle.outside_fence(item.position):
                return f"AUTO: item {item.seq} outside the fence"
        try:
            vehicle.missions.start(now_s)
        except MissionError as error:
            return error.message
        vehicle.navigator.reset()
        return None

    def exit(self, vehicle: "Vehicle", now_s: float) -> None:
        vehicle.missions.pause()

    def update(self, vehicle: "Vehicle", now_s: float) -> Setpoint:
        nav = vehicle.nav
        if not nav.position_ok:
            return DRIFT
        out = vehicle.missions.update(now_s, GeoPoint(nav.lat_deg, nav.lon_deg), vehicle.navigator)
        leg = out.leg
        if leg is None or vehicle.mode is not self:
            return DRIFT
        if out.phase in (Phase.HOLDING, Phase.LOITERING):
            if out.current_seq != self._holding_seq:
                self._holding_seq = out.current_seq
                self.station.reset()
            if vehicle.seed_baseline:
                return DRIFT  # the seed stopped the motor and centred the rudder while waiting
            return self.station.setpoint(leg.target.lat_deg, leg.target.lon_deg, nav, vehicle.params)
        guidance = vehicle.guide(leg)
        return Setpoint(heading_rad=guidance.heading_rad, speed_m_s=guidance.speed_m_s)
