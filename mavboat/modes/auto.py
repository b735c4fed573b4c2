"""AUTO: sail the mission (A-B-C-D with holds, DO_JUMP cycles, then home).

The navigator is told the target after the current one, to begin its turn before a waypoint
it passes through; a hold at a waypoint is kept on the next leg's line, the bow along it.
"""

from __future__ import annotations

from mission.errors import MissionError
from mission.geodesy import GeoPoint, bearing_rad
from mission.sequencer import Phase
from mavboat.modes.base import Mode, ModeContext, ModeNumber
from mavboat.navigation.base import TurnPlanner
from mavboat.navigation.station import DRIFT, LINE_CREEP_SPEED_M_S, StationKeeper
from mavboat.state import Setpoint


class AutoMode(Mode):
    """Follow the sequencer's legs with the selected navigator; keep station while holding."""

    number = ModeNumber.AUTO
    needs_position = True
    autonomous = True

    def __init__(self, ctx: ModeContext) -> None:
        super().__init__(ctx)
        self.station = StationKeeper()
        self._holding_seq: int | None = None

    def enter(self, now_s: float) -> str | None:
        if not self.ctx.missions.has_mission:
            return "No Mission. Can't set AUTO."
        refusal = super().enter(now_s)
        if refusal:
            return refusal
        for item in self.ctx.missions.sequencer.mission.items[1:]:
            if item.is_global and (item.x or item.y) and self.ctx.outside_fence(item.position):
                return f"AUTO: item {item.seq} outside the fence"
        try:
            self.ctx.missions.start(now_s)
        except MissionError as error:
            return error.message
        self.ctx.helm.navigator.reset()
        return None

    def exit(self, now_s: float) -> None:
        self.ctx.missions.pause()

    def update(self, now_s: float) -> Setpoint:
        nav = self.ctx.state.nav
        if not nav.position_ok:
            return DRIFT
        out = self.ctx.missions.update(now_s, GeoPoint(nav.lat_deg, nav.lon_deg), self.ctx.helm.navigator)
        leg = out.leg
        if leg is None or self.ctx.state.mode is not self:
            return DRIFT
        upcoming = self.ctx.missions.sequencer.upcoming_target()
        if out.phase in (Phase.HOLDING, Phase.LOITERING):
            if out.current_seq != self._holding_seq:
                self._holding_seq = out.current_seq
                self.station.reset()
                if upcoming is not None and out.phase == Phase.HOLDING:
                    self._hold_on_next_line(bearing_rad(leg.target, upcoming))
            if not self.ctx.helm.keeps_station_at_holds:
                return DRIFT  # the seed stopped the motor and centred the rudder while waiting
            return self.station.setpoint(leg.target.lat_deg, leg.target.lon_deg, nav, self.ctx.params)
        guidance = self.ctx.helm.guide(leg, upcoming)
        return Setpoint(heading_rad=guidance.heading_rad, speed_m_s=guidance.speed_m_s)

    def _hold_on_next_line(self, path_rad: float) -> None:
        """Keep the hold on the next leg's line, crabbed as the navigator's current model asks."""
        navigator = self.ctx.helm.navigator
        crab = navigator.crab_for(path_rad, LINE_CREEP_SPEED_M_S) if isinstance(navigator, TurnPlanner) else 0.0
        self.station.hold_along(path_rad, crab)
