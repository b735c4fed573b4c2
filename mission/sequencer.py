"""The mission sequencer: a pure state machine that runs a MISSION from fed position and time.

It has no clock and never blocks: the vehicle calls ``update(now_s, position, reached)`` every
control tick, and a hold time is a timer compared with ``now_s``. Semantics follow ArduPilot's
AP_Mission with Rover's AUTO mode (research: ardupilot-rover.md sections 1.3 and 2):

- Item 0 is home; the mission runs from item 1.
- One NAV item runs at a time. It is reached when the navigator's ``ReachedCheck`` says so
  (default: acceptance radius or finish line); then its hold time (NAV_WAYPOINT param1,
  NAV_LOITER_TIME param1) runs from that first arrival; then it is complete
  (``ItemReached``). NAV_LOITER_UNLIM never completes. NAV_RETURN_TO_LAUNCH leads home.
- DO and CONDITION items found on the way from one NAV item to the next run, in order, once
  that next NAV item has started; a CONDITION_DELAY holds back the DO items after it for
  param1 seconds; whatever is still waiting when that NAV item completes is dropped.
- DO_JUMP (param1 target seq, param2 repeat count, -1 forever) is taken while it has been
  taken fewer than param2 times, so its loop body runs param2 + 1 times; a finished loop's
  counter resets (ArduPilot PR #29763) so nested loops repeat fully; all counters reset on
  restart.
- DO_CHANGE_SPEED lasts until the next one or until the mission is (re)started.
- When the last item is done: ``MissionDone(config.done_behaviour)`` (MIS_DONE_BEHAVE).
- The autocontinue flag is ignored, as ArduPilot does.
"""

import logging
import math
from collections import deque
from dataclasses import dataclass
from enum import Enum, IntEnum

from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.commands import CommandKind, command_kind
from mission.errors import MissionError
from mission.events import (
    DoneBehaviour,
    HoldStarted,
    HomeSet,
    ItemReached,
    JumpTaken,
    MissionDone,
    ReturnHome,
    SequencerEvent,
    ServoSet,
    SpeedChanged,
)
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionType
from mission.legs import Leg, RadiusOrLineCheck, ReachedCheck, reached_radius_or_line
from mission.validation import validate_mission

__all__ = [
    "DoneBehaviour",
    "Leg",
    "MissionState",
    "Phase",
    "RadiusOrLineCheck",
    "ReachedCheck",
    "Sequencer",
    "SequencerConfig",
    "SequencerOutput",
    "reached_radius_or_line",
]

logger = logging.getLogger(__name__)

CLOCK_ROUNDING_S = 1e-9
"""Vehicle times are sums of fixed steps: a 5 s hold that has lasted 4.999999999 s is served."""


class Phase(Enum):
    """What the boat is doing for the mission."""

    IDLE = "idle"
    """Not started, or no mission."""
    SAILING = "sailing"
    """Heading for the target of a waypoint or loiter item."""
    HOLDING = "holding"
    """Arrived at a waypoint, serving its hold time."""
    LOITERING = "loitering"
    """Arrived at a loiter item, station-keeping for its time (or forever)."""
    RETURNING = "returning"
    """Heading home for NAV_RETURN_TO_LAUNCH."""
    DONE = "done"
    """The mission is complete."""


class MissionState(IntEnum):
    """MISSION_CURRENT.mission_state (MAVLink MISSION_STATE values)."""

    UNKNOWN = mavlink.MISSION_STATE_UNKNOWN
    NO_MISSION = mavlink.MISSION_STATE_NO_MISSION
    NOT_STARTED = mavlink.MISSION_STATE_NOT_STARTED
    ACTIVE = mavlink.MISSION_STATE_ACTIVE
    PAUSED = mavlink.MISSION_STATE_PAUSED
    COMPLETE = mavlink.MISSION_STATE_COMPLETE


@dataclass(frozen=True, kw_only=True)
class SequencerConfig:
    """Vehicle parameters the sequencer uses.

    Attributes
    ----------
    wp_radius_m : float
        WP_RADIUS: acceptance radius in metres when an item gives none (> 0).
    done_behaviour : DoneBehaviour
        MIS_DONE_BEHAVE: what to do when the mission is complete.
    default_speed_m_s : float
        WP_SPEED: desired speed in m/s until a DO_CHANGE_SPEED (> 0).

    Raises
    ------
    ValueError
        When a radius or speed is not a positive finite number.
    """

    wp_radius_m: float = 2.0
    done_behaviour: DoneBehaviour = DoneBehaviour.HOLD
    default_speed_m_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("wp_radius_m", "default_speed_m_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"SequencerConfig.{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True, kw_only=True)
class SequencerOutput:
    """The sequencer's answer to one ``update`` (or ``status``).

    Attributes
    ----------
    phase : Phase
        What the boat is doing for the mission.
    mission_state : MissionState
        For MISSION_CURRENT.mission_state.
    current_seq : int
        The current (or next) NAV item, for MISSION_CURRENT.seq.
    item_count : int
        Items in the mission including home (MISSION_CURRENT.total excludes home: count - 1).
    leg : Leg | None
        The leg to follow, None when there is none (idle, paused before a leg began, done).
    hold_remaining_s : float | None
        Seconds of hold left after arrival (inf for an unlimited loiter), else None.
    events : tuple
        What happened during this update, in order (``mission.events``).
    """

    phase: Phase
    mission_state: MissionState
    current_seq: int
    item_count: int
    leg: Leg | None
    hold_remaining_s: float | None
    events: tuple[SequencerEvent, ...] = ()


@dataclass
class _ActiveNav:
    """Mutable bookkeeping for the NAV item being run."""

    item: MissionItem
    origin: GeoPoint | None
    arrived_s: float | None = None


@dataclass
class _Pending:
    """A walk requested by start/set_current, performed at the next update."""

    from_seq: int
    requested_s: float


class Sequencer:
    """Run one MISSION: feed it time and position, follow its legs, act on its events.

    Parameters
    ----------
    mission : Mission
        A MISSION list (item 0 home); it is validated here.
    config : SequencerConfig
        WP_RADIUS, MIS_DONE_BEHAVE, WP_SPEED; replace it later with ``update_config``.

    Raises
    ------
    MissionError
        When ``mission`` is not valid (see ``validate_mission``).
    ValueError
        When ``mission`` is not a MISSION list.
    """

    def __init__(self, mission: Mission, config: SequencerConfig = SequencerConfig()) -> None:
        if mission.mission_type != MissionType.MISSION:
            raise ValueError(f"the sequencer runs MISSION lists, not {mission.mission_type.name}")
        validate_mission(mission)
        self._mission = mission
        self._config = config
        self._home: GeoPoint | None = mission.home_position
        self._state = MissionState.NO_MISSION if len(mission.items) <= 1 else MissionState.NOT_STARTED
        self._phase = Phase.IDLE
        self._current_seq = 0 if self._state == MissionState.NO_MISSION else 1
        self._jump_counts: dict[int, int] = {}
        self._nav: _ActiveNav | None = None
        self._do_queue: deque[MissionItem] = deque()
        self._condition_started_s: float | None = None
        self._speed_override_m_s: float | None = None
        self._previous_target: GeoPoint | None = None
        self._pending: _Pending | None = None
        self._last_update_s: float | None = None

    @property
    def mission(self) -> Mission:
        """The mission being run."""
        return self._mission

    @property
    def config(self) -> SequencerConfig:
        """The parameters in use."""
        return self._config

    @property
    def mission_state(self) -> MissionState:
        """NO_MISSION, NOT_STARTED, ACTIVE, PAUSED or COMPLETE."""
        return self._state

    @property
    def phase(self) -> Phase:
        """What the boat is doing for the mission."""
        return self._phase

    @property
    def current_seq(self) -> int:
        """The current (or next) NAV item."""
        return self._current_seq

    @property
    def home(self) -> GeoPoint | None:
        """Where NAV_RETURN_TO_LAUNCH leads, or None when no home is known."""
        return self._home

    def update_config(self, config: SequencerConfig) -> None:
        """Use new parameters from now on (the current leg picks them up at once)."""
        self._config = config

    def change_speed(self, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED received as a command: the running and later legs take ``speed_m_s``."""
        if not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
            raise ValueError(f"speed must be a positive finite number, got {speed_m_s!r}")
        self._speed_override_m_s = speed_m_s

    def set_home(self, position: GeoPoint) -> None:
        """Home moved (arming, MAV_CMD_DO_SET_HOME, a better fix): RTL legs lead there."""
        self._home = position

    def start(self, now_s: float, restart: bool = True) -> None:
        """Enter AUTO at ``now_s`` (seconds on the vehicle's clock).

        ``restart=True`` (MIS_RESTART=1) runs from item 1 with all jump counters reset.
        ``restart=False`` (MIS_RESTART=0) resumes a paused mission by restarting its current
        NAV item (origin = the boat's position, arrival and hold timer reset), or starts from
        the item chosen with ``set_current``; a mission never started or complete runs from
        item 1; an active mission carries on. Otherwise DO_CHANGE_SPEED is forgotten, as
        ArduPilot does on entering AUTO.

        Raises
        ------
        MissionError
            MAV_MISSION_ERROR when there is nothing after home ("No Mission").
        """
        if self._state == MissionState.NO_MISSION:
            raise MissionError(mavlink.MAV_MISSION_ERROR, None, "no mission items after home")
        if self._state == MissionState.ACTIVE and not restart:
            return
        self._speed_override_m_s = None
        if not restart and self._pending is not None:
            self._pending.requested_s = now_s
        elif not restart and self._state == MissionState.PAUSED and self._nav is not None:
            self._nav.origin = None
            self._nav.arrived_s = None
            self._condition_started_s = None
            self._phase = (
                Phase.RETURNING if self._nav.item.command == cmd.NAV_RETURN_TO_LAUNCH else Phase.SAILING
            )
        else:
            self._jump_counts.clear()
            self._request_walk(1, now_s)
        self._previous_target = None
        self._state = MissionState.ACTIVE

    def pause(self) -> None:
        """Leave AUTO: the mission keeps its place and reports PAUSED until ``start``."""
        if self._state == MissionState.ACTIVE:
            self._state = MissionState.PAUSED

    def set_current(self, seq: int, now_s: float, reset_jumps: bool = False) -> None:
        """Make ``seq`` the current item (MISSION_SET_CURRENT, MAV_CMD_DO_SET_MISSION_CURRENT).

        Seq 0 means 1, as in ArduPilot. When the mission is active the boat turns for that item
        at the next ``update`` (leg origin = its position); otherwise the item is where
        ``start(restart=False)`` will begin, and a complete mission becomes PAUSED there.
        A DO item walks on to the next NAV item, running the DO items on the way.
        ``reset_jumps`` resets all DO_JUMP counters (DO_SET_MISSION_CURRENT param2 = 1).

        Raises
        ------
        MissionError
            MAV_MISSION_INVALID_SEQUENCE when ``seq`` is not an item of the mission.
        """
        count = len(self._mission.items)
        if self._state == MissionState.NO_MISSION or not 0 <= seq < count:
            raise MissionError(
                mavlink.MAV_MISSION_INVALID_SEQUENCE,
                seq,
                f"no item {seq} (mission has {count})",
            )
        if reset_jumps:
            self._jump_counts.clear()
        self._request_walk(max(seq, 1), now_s)
        self._previous_target = None
        if self._state == MissionState.COMPLETE:
            self._state = MissionState.PAUSED

    def upcoming_target(self) -> GeoPoint | None:
        """Where the NAV item after the current one leads, or None (no more, or unknown).

        The walk the sequencer will take once the current item is done, DO_JUMPs followed as
        their counters stand now, without changing anything: the navigator plans its turn at
        a waypoint with it (ArduPilot's ``get_next_nav_cmd``).
        """
        if self._nav is None:
            return None
        items = self._mission.items
        taken: dict[int, int] = {}
        seq = self._nav.item.seq + 1
        for _ in range(2 * len(items)):
            if seq >= len(items):
                return None
            item = items[seq]
            kind = command_kind(MissionType.MISSION, item.command)
            if kind == CommandKind.JUMP:
                times = self._jump_counts.get(item.seq, 0) + taken.get(item.seq, 0)
                repeat = int(item.param2)
                if repeat == -1 or times < repeat:
                    taken[item.seq] = taken.get(item.seq, 0) + 1
                    seq = int(item.param1)
                else:
                    seq += 1
            elif kind == CommandKind.NAV:
                return self._home if item.command == cmd.NAV_RETURN_TO_LAUNCH else item.position
            else:
                seq += 1
        return None

    def status(self) -> SequencerOutput:
        """The current output without advancing anything and with no events."""
        return self._output(())

    def update(self, now_s: float, position: GeoPoint, reached: ReachedCheck) -> SequencerOutput:
        """Advance the mission to ``now_s`` with the boat at ``position``.

        Call once per control tick while in AUTO. ``reached`` answers whether the boat has
        arrived at the current leg's target. A NAV item that starts during this call is asked
        about arrival from the next call on. Does nothing unless the mission is ACTIVE.

        Raises
        ------
        ValueError
            When ``now_s`` is not finite.
        """
        if not math.isfinite(now_s):
            raise ValueError(f"now_s must be finite, got {now_s!r}")
        if self._state != MissionState.ACTIVE:
            return self._output(())
        self._last_update_s = now_s
        events: list[SequencerEvent] = []
        if self._pending is not None:
            pending, self._pending = self._pending, None
            self._advance(pending.from_seq, pending.requested_s, position, events)
        elif self._nav is not None:
            if self._nav.origin is None:
                self._nav.origin = position
            self._run_do_queue(now_s, position, events)
            self._progress_nav(now_s, position, reached, events)
        return self._output(tuple(events))

    def _request_walk(self, from_seq: int, now_s: float) -> None:
        self._nav = None
        self._do_queue.clear()
        self._condition_started_s = None
        self._pending = _Pending(from_seq, now_s)
        self._current_seq = from_seq
        self._phase = Phase.IDLE

    def _hold_time_s(self, item: MissionItem) -> float:
        if item.command == cmd.NAV_LOITER_UNLIM:
            return math.inf
        if item.command in (cmd.NAV_WAYPOINT, cmd.NAV_LOITER_TIME):
            return item.param1
        return 0.0

    def _leg(self) -> Leg | None:
        nav = self._nav
        if nav is None or nav.origin is None:
            return None
        item = nav.item
        radius_m = self._config.wp_radius_m
        if item.command == cmd.NAV_RETURN_TO_LAUNCH:
            target = self._home
        else:
            target = item.position
            if item.command == cmd.NAV_WAYPOINT and math.isfinite(item.param2) and item.param2 > 0.0:
                radius_m = item.param2
        if target is None:
            return None
        speed = (
            self._speed_override_m_s
            if self._speed_override_m_s is not None
            else self._config.default_speed_m_s
        )
        return Leg(
            seq=item.seq,
            command=item.command,
            origin=nav.origin,
            target=target,
            acceptance_radius_m=radius_m,
            hold_time_s=self._hold_time_s(item),
            speed_m_s=speed,
        )

    def _advance(self, from_seq: int, now_s: float, position: GeoPoint, events: list[SequencerEvent]) -> None:
        """Walk from ``from_seq`` to the next NAV item, taking jumps and queueing DO items."""
        items = self._mission.items
        queued: list[MissionItem] = []
        seq = from_seq
        while seq < len(items):
            item = items[seq]
            kind = command_kind(MissionType.MISSION, item.command)
            if kind == CommandKind.JUMP:
                seq = self._jump(item, events)
            elif kind == CommandKind.NAV and item.command == cmd.NAV_RETURN_TO_LAUNCH and self._home is None:
                logger.warning("item %d: RTL skipped, no home known", item.seq)
                events.append(ItemReached(item.seq))
                seq += 1
            elif kind == CommandKind.NAV:
                self._start_nav(item, queued, now_s, position, events)
                return
            else:
                queued.append(item)
                seq += 1
        self._do_queue = deque(queued)
        self._run_do_queue(now_s, position, events)
        self._finish(events)

    def _jump(self, jump: MissionItem, events: list[SequencerEvent]) -> int:
        """Take or pass DO_JUMP ``jump``; return the seq to walk on from."""
        target, repeat = int(jump.param1), int(jump.param2)
        times_taken = self._jump_counts.get(jump.seq, 0)
        if repeat == -1 or times_taken < repeat:
            self._jump_counts[jump.seq] = times_taken + 1
            remaining = -1 if repeat == -1 else repeat - times_taken - 1
            events.append(JumpTaken(jump.seq, target, remaining))
            return target
        self._jump_counts.pop(jump.seq, None)
        return jump.seq + 1

    def _start_nav(
        self,
        item: MissionItem,
        queued: list[MissionItem],
        now_s: float,
        position: GeoPoint,
        events: list[SequencerEvent],
    ) -> None:
        self._nav = _ActiveNav(item, origin=self._previous_target or position)
        self._current_seq = item.seq
        self._do_queue = deque(queued)
        self._condition_started_s = None
        if item.command == cmd.NAV_RETURN_TO_LAUNCH:
            self._phase = Phase.RETURNING
            events.append(ReturnHome())
        else:
            self._phase = Phase.SAILING
        self._run_do_queue(now_s, position, events)

    def _progress_nav(
        self, now_s: float, position: GeoPoint, reached: ReachedCheck, events: list[SequencerEvent]
    ) -> None:
        nav = self._nav
        leg = self._leg()
        if nav is None or leg is None:
            return
        hold_time_s = leg.hold_time_s
        if nav.arrived_s is None:
            if not reached.reached(leg, position):
                return
            nav.arrived_s = now_s
            if hold_time_s > 0.0:
                events.append(HoldStarted(nav.item.seq, hold_time_s))
                self._phase = Phase.HOLDING if nav.item.command == cmd.NAV_WAYPOINT else Phase.LOITERING
        if now_s - nav.arrived_s < hold_time_s - CLOCK_ROUNDING_S:
            return
        events.append(ItemReached(nav.item.seq))
        self._previous_target = leg.target
        self._nav = None
        self._advance(nav.item.seq + 1, now_s, position, events)

    def _run_do_queue(self, now_s: float, position: GeoPoint, events: list[SequencerEvent]) -> None:
        while self._do_queue:
            item = self._do_queue[0]
            if item.command == cmd.CONDITION_DELAY:
                if self._condition_started_s is None:
                    self._condition_started_s = now_s
                if now_s - self._condition_started_s < item.param1:
                    return
                self._condition_started_s = None
            else:
                self._run_do(item, position, events)
            self._do_queue.popleft()

    def _run_do(self, item: MissionItem, position: GeoPoint, events: list[SequencerEvent]) -> None:
        if item.command == cmd.DO_CHANGE_SPEED:
            speed = item.param2
            if speed == -1.0:
                return
            self._speed_override_m_s = None if speed == -2.0 else speed
            events.append(SpeedChanged(self._config.default_speed_m_s if speed == -2.0 else speed))
        elif item.command == cmd.DO_SET_SERVO:
            events.append(ServoSet(int(item.param1), int(item.param2)))
        elif item.command == cmd.DO_SET_HOME:
            from_current = item.param1 == 1.0
            self._home = position if from_current else item.position
            altitude_m = math.nan if from_current else item.z
            events.append(HomeSet(self._home.lat_deg, self._home.lon_deg, altitude_m, from_current))

    def _finish(self, events: list[SequencerEvent]) -> None:
        self._do_queue.clear()
        self._nav = None
        self._phase = Phase.DONE
        self._state = MissionState.COMPLETE
        events.append(MissionDone(self._config.done_behaviour))

    def _output(self, events: tuple[SequencerEvent, ...]) -> SequencerOutput:
        nav = self._nav
        hold_remaining_s = None
        if nav is not None and nav.arrived_s is not None and self._last_update_s is not None:
            hold_remaining_s = max(0.0, self._hold_time_s(nav.item) - (self._last_update_s - nav.arrived_s))
        return SequencerOutput(
            phase=self._phase,
            mission_state=self._state,
            current_seq=self._current_seq,
            item_count=len(self._mission.items),
            leg=self._leg(),
            hold_remaining_s=hold_remaining_s,
            events=events,
        )
