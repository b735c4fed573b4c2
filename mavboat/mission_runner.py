"""Runs the accepted MISSION for the AUTO mode: the sequencer, its events, MISSION_CURRENT.

The sequencer (``mission.sequencer``) is pure; this is where its events touch the world:
MISSION_ITEM_REACHED and STATUSTEXT to the ground stations, servo outputs, a new home,
and the end-of-mission behaviour (MIS_DONE_BEHAVE).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from mission.events import (
    DoneBehaviour, HoldStarted, HomeSet, ItemReached, JumpTaken, MissionDone, ReturnHome, ServoSet, SpeedChanged,
)
from mission.geodesy import GeoPoint
from mission.items import Mission
from mission.sequencer import MissionState, Phase, Sequencer, SequencerConfig, SequencerOutput
from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.clock import Clock
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.services.statustext import StatusText
from mavboat.state import Home
from mavboat.vehicle_state import VehicleState

logger = logging.getLogger(__name__)

PARAMS = (
    ParamSpec("WP_RADIUS", ParamType.REAL32, 2.0, 0.1, 100.0, "m", "Waypoint acceptance radius when an item gives none"),
    ParamSpec("WP_SPEED", ParamType.REAL32, 1.67, 0.1, 5.0, "m/s", "Speed in AUTO, GUIDED and RTL (the seed's 6 km/h)"),
    ParamSpec("RTL_SPEED", ParamType.REAL32, 0.0, 0.0, 5.0, "m/s", "Speed returning home; 0 = WP_SPEED"),
    ParamSpec("MIS_DONE_BEHAVE", ParamType.INT8, 1, 0, 1, "", "At mission end: 0 = HOLD, 1 = LOITER (station keeping)"),
    ParamSpec("MIS_RESTART", ParamType.INT8, 0, 0, 1, "", "Entering AUTO: 0 = resume the mission, 1 = restart it"),
)

_UINT16_MAX = 65535


@dataclass(frozen=True)
class MissionContext:
    """What the mission runner reads (state, parameters, clock) and what its events may do."""

    state: VehicleState
    params: ParamRegistry
    clock: Clock
    status: StatusText
    broadcast: Callable[[mavlink.MAVLink_message], None]
    send_now: Callable[[str], object]
    set_mode: Callable[[int, str], str | None]
    set_servo: Callable[[int, int], None]
    set_home: Callable[[Home, str], None]


class MissionRunner:
    """The MISSION being run and its sequencer; rebuilt whenever a new mission is accepted."""

    def __init__(self, ctx: MissionContext) -> None:
        self._ctx = ctx
        self.sequencer: Sequencer | None = None
        self.last: SequencerOutput | None = None
        self._last_reported_seq: int | None = None

    def config(self) -> SequencerConfig:
        """Sequencer settings from the parameters."""
        p = self._ctx.params
        behaviour = DoneBehaviour.LOITER if p["MIS_DONE_BEHAVE"] else DoneBehaviour.HOLD
        return SequencerConfig(wp_radius_m=float(p["WP_RADIUS"]), done_behaviour=behaviour,
                               default_speed_m_s=float(p["WP_SPEED"]))

    def load(self, mission: Mission) -> None:
        """Take a newly accepted MISSION; an AUTO run restarts the item it was on."""
        previous = self.sequencer.current_seq if self.sequencer else None
        self.sequencer = Sequencer(mission, self.config()) if len(mission.items) > 1 else None
        self.last = None
        ctx = self._ctx
        if self.sequencer is not None and ctx.state.home is not None:
            self.sequencer.set_home(ctx.state.home_point)
        if ctx.state.mode.number == ModeNumber.AUTO:
            now = ctx.clock.now_s()
            if self.sequencer is None:
                ctx.status.warning("Mission cleared: holding")
                ctx.set_mode(ModeNumber.HOLD, "mission cleared")
            else:
                seq = previous if previous and previous < len(mission.items) else 1
                self.sequencer.start(now, restart=True)
                self.sequencer.set_current(seq, now)
                ctx.status.info("Auto mission changed, restarted command")
        ctx.send_now("MISSION_CURRENT")

    @property
    def has_mission(self) -> bool:
        return self.sequencer is not None

    def start(self, now_s: float) -> None:
        """Begin or resume (MIS_RESTART) the mission for AUTO."""
        seq = self.sequencer
        done = seq.mission_state == MissionState.COMPLETE
        seq.update_config(self.config())
        seq.start(now_s, restart=bool(self._ctx.params["MIS_RESTART"]) or done)

    def pause(self) -> None:
        """AUTO was left: the mission pauses where it is."""
        if self.sequencer is not None and self.sequencer.mission_state == MissionState.ACTIVE:
            self.sequencer.pause()

    def set_current(self, seq: int, now_s: float, reset_jumps: bool = False) -> str | None:
        """Jump to item ``seq``; None on success, else why not."""
        if self.sequencer is None:
            return "no mission"
        if not 1 <= seq < len(self.sequencer.mission.items):
            return f"no mission item {seq}"
        self.sequencer.set_current(seq, now_s, reset_jumps=reset_jumps)
        self._ctx.send_now("MISSION_CURRENT")
        return None

    def update(self, now_s: float, position: GeoPoint, navigator) -> SequencerOutput:
        """One sequencer step; its events are acted on here."""
        out = self.sequencer.update(now_s, position, navigator)
        self.last = out
        for event in out.events:
            self._on_event(event)
        if out.current_seq != self._last_reported_seq:
            self._last_reported_seq = out.current_seq
            self._ctx.send_now("MISSION_CURRENT")
        return out

    def _on_event(self, event) -> None:
        ctx = self._ctx
        if isinstance(event, ItemReached):
            ctx.broadcast(mavlink.MAVLink_mission_item_reached_message(event.seq))
            ctx.status.info(f"Reached waypoint #{event.seq}")
        elif isinstance(event, HoldStarted):
            hold = "ever" if event.hold_time_s == float("inf") else f"{event.hold_time_s:g} seconds"
            ctx.status.info(f"Reached waypoint #{event.seq}. Hold for {hold}")
        elif isinstance(event, JumpTaken):
            ctx.status.info(f"Jump to #{event.to_seq}, {event.remaining} left")
        elif isinstance(event, ServoSet):
            ctx.set_servo(event.channel, event.pwm_us)
        elif isinstance(event, HomeSet):
            nav = ctx.state.nav
            if event.from_current_position and nav is not None:
                home = Home(nav.lat_deg, nav.lon_deg, nav.alt_m)
            else:
                home = Home(event.lat_deg, event.lon_deg, event.alt_m)
            ctx.set_home(home, "mission")
        elif isinstance(event, SpeedChanged):
            ctx.status.info(f"Speed {event.speed_m_s:.2f} m/s")
        elif isinstance(event, ReturnHome):
            ctx.status.info("Returning home")
        elif isinstance(event, MissionDone):
            ctx.status.info("Mission complete")
            ctx.send_now("MISSION_CURRENT")
            done_mode = ModeNumber.LOITER if event.behaviour == DoneBehaviour.LOITER else ModeNumber.HOLD
            ctx.set_mode(done_mode, "mission complete")

    def mission_current_message(self) -> mavlink.MAVLink_message:
        """MISSION_CURRENT with the v2 fields (total excludes home, as the spec asks)."""
        seq = self.sequencer
        if seq is None:
            return mavlink.MAVLink_mission_current_message(0, _UINT16_MAX, mavlink.MISSION_STATE_NO_MISSION, 0)
        in_auto = 1 if self._ctx.state.mode.number == ModeNumber.AUTO else 0
        return mavlink.MAVLink_mission_current_message(
            seq.current_seq, len(seq.mission.items) - 1, int(seq.mission_state), in_auto)

    def phase(self) -> Phase:
        """What the mission is doing (IDLE without one)."""
        return self.sequencer.phase if self.sequencer else Phase.IDLE
