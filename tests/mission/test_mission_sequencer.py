"""The sequencer on its own: cycles, holds, jumps, DO and CONDITION items, end, restart."""

import logging
import math
from dataclasses import dataclass, field

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.builders import (
    change_speed_item,
    condition_delay_item,
    do_jump_item,
    home_item,
    loiter_time_item,
    loiter_unlimited_item,
    return_to_launch_item,
    set_home_item,
    set_servo_item,
    waypoint_item,
)
from mission.errors import MissionError
from mission.events import (
    DoneBehaviour,
    HoldStarted,
    HomeSet,
    ItemReached,
    JumpTaken,
    MissionDone,
    ReturnHome,
    ServoSet,
    SpeedChanged,
)
from mission.geodesy import GeoPoint, LocalFrame
from mission.items import Mission, MissionItem, MissionType
from mission.lake_vicchio import HOLD_TIME_S, HOME, POINT_A as A, POINT_B as B, POINT_C as C, POINT_D as D, lake_vicchio_mission
from mission.legs import Leg
from mission.sequencer import (
    MissionState,
    Phase,
    RadiusOrLineCheck,
    Sequencer,
    SequencerConfig,
    SequencerOutput,
)

OFFSHORE = GeoPoint(43.9365, 11.4652)


def mission_of(*items: MissionItem) -> Mission:
    return Mission.numbered([home_item(HOME), *items])


class Always:
    """Arrives as soon as it is asked."""

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        return True


@dataclass
class Gate:
    """Arrives only while the test holds it open; records every leg it is asked about."""

    open: bool = False
    asked: list[Leg] = field(default_factory=list)

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        self.asked.append(leg)
        return self.open


def events_until_done(
    sequencer: Sequencer, start_s: float = 0.0, step_s: float = 0.5, limit_s: float = 10_000.0
) -> list[tuple[float, object]]:
    """Update every ``step_s`` with an always-arriving check until COMPLETE; (time, event) pairs."""
    now_s = start_s
    timeline: list[tuple[float, object]] = []
    while sequencer.mission_state == MissionState.ACTIVE and now_s <= limit_s:
        output = sequencer.update(now_s, OFFSHORE, Always())
        timeline.extend((now_s, event) for event in output.events)
        now_s += step_s
    return timeline


DEFAULT_CONFIG = SequencerConfig()


def started(mission: Mission, config: SequencerConfig = DEFAULT_CONFIG, now_s: float = 0.0) -> Sequencer:
    sequencer = Sequencer(mission, config)
    sequencer.start(now_s)
    return sequencer


def test_seed_mission_runs_five_cycles_in_order_then_returns_home() -> None:
    timeline = events_until_done(started(lake_vicchio_mission()))
    expected: list[object] = []
    for cycle in range(5):
        for seq in (1, 2, 3, 4):
            expected += [HoldStarted(seq, HOLD_TIME_S), ItemReached(seq)]
        if cycle < 4:
            expected.append(JumpTaken(5, 1, 3 - cycle))
    expected += [ReturnHome(), ItemReached(6), MissionDone(DoneBehaviour.HOLD)]
    assert [event for _, event in timeline] == expected


def test_hold_time_is_a_timer_on_the_fed_clock() -> None:
    gate = Gate()
    sequencer = started(mission_of(waypoint_item(A, hold_time_s=5.0), waypoint_item(B)), now_s=100.0)
    assert sequencer.update(100.0, OFFSHORE, gate).leg is not None
    assert sequencer.update(101.0, OFFSHORE, gate).events == ()
    gate.open = True
    arrival = sequencer.update(103.25, A, gate)
    assert arrival.events == (HoldStarted(1, 5.0),)
    assert arrival.phase == Phase.HOLDING
    gate.open = False  # drifting off the point does not restart the hold
    asked_before = len(gate.asked)
    holding = sequencer.update(106.25, OFFSHORE, gate)
    assert holding.hold_remaining_s == pytest.approx(2.0)
    assert sequencer.update(108.0, OFFSHORE, gate).events == ()
    assert len(gate.asked) == asked_before  # nobody asks about arrival during a hold
    done = sequencer.update(108.25, OFFSHORE, gate)
    assert done.events == (ItemReached(1),)
    assert done.phase == Phase.SAILING and done.current_seq == 2


def test_a_waypoint_without_hold_completes_on_arrival() -> None:
    gate = Gate()
    sequencer = started(mission_of(waypoint_item(A), waypoint_item(B)))
    sequencer.update(0.0, OFFSHORE, gate)
    gate.open = True
    output = sequencer.update(0.1, A, gate)
    assert output.events == (ItemReached(1),)
    assert output.leg is not None and output.leg.seq == 2


def test_do_jump_forever_never_completes() -> None:
    sequencer = started(mission_of(waypoint_item(A), waypoint_item(B), do_jump_item(1, -1)))
    timeline = events_until_done(sequencer, limit_s=30.0)
    assert sequencer.mission_state == MissionState.ACTIVE
    reached = [event.seq for _, event in timeline if isinstance(event, ItemReached)]
    jumps = [event for _, event in timeline if isinstance(event, JumpTaken)]
    assert len(reached) >= 20
    assert reached == [1, 2] * (len(reached) // 2) + [1] * (len(reached) % 2)
    assert set(jumps) == {JumpTaken(3, 1, -1)}


def test_a_jump_as_the_last_item_ends_the_mission_after_its_last_pass() -> None:
    timeline = events_until_done(started(mission_of(waypoint_item(A), waypoint_item(B), do_jump_item(1, 2))))
    assert [event for _, event in timeline] == [
        ItemReached(1),
        ItemReached(2),
        JumpTaken(3, 1, 1),
        ItemReached(1),
        ItemReached(2),
        JumpTaken(3, 1, 0),
        ItemReached(1),
        ItemReached(2),
        MissionDone(DoneBehaviour.HOLD),
    ]


def test_nested_loops_repeat_the_inner_loop_on_every_outer_pass() -> None:
    # 1 A, 2 B, 3 jump to 2 once, 4 C, 5 jump to 1 once: A B B C A B B C.
    mission = mission_of(
        waypoint_item(A), waypoint_item(B), do_jump_item(2, 1), waypoint_item(C), do_jump_item(1, 1)
    )
    timeline = events_until_done(started(mission))
    reached = [event.seq for _, event in timeline if isinstance(event, ItemReached)]
    assert reached == [1, 2, 2, 4, 1, 2, 2, 4]
    jumps = [event for _, event in timeline if isinstance(event, JumpTaken)]
    assert jumps == [JumpTaken(3, 2, 0), JumpTaken(5, 1, 0), JumpTaken(3, 2, 0)]


def test_condition_delay_holds_back_the_do_items_after_it() -> None:
    gate = Gate()
    mission = mission_of(
        waypoint_item(A),
        condition_delay_item(3.0),
        set_servo_item(9, 1900),
        change_speed_item(1.25),
        waypoint_item(B),
    )
    sequencer = started(mission)
    sequencer.update(0.0, OFFSHORE, gate)
    gate.open = True
    assert sequencer.update(10.0, A, gate).events == (ItemReached(1),)  # B starts, the delay starts
    gate.open = False
    for now_s in (10.5, 11.0, 12.0, 12.75):
        assert sequencer.update(now_s, A, gate).events == ()
    output = sequencer.update(13.0, A, gate)
    assert output.events == (ServoSet(9, 1900), SpeedChanged(1.25))
    assert output.leg is not None and output.leg.speed_m_s == 1.25


def test_do_items_still_waiting_are_dropped_when_their_nav_item_completes() -> None:
    gate = Gate(open=True)
    mission = mission_of(
        waypoint_item(A),
        condition_delay_item(3.0),
        set_servo_item(9, 1900),
        waypoint_item(B),
        waypoint_item(C),
    )
    sequencer = started(mission)
    sequencer.update(0.0, OFFSHORE, gate)
    assert sequencer.update(10.0, A, gate).events == (ItemReached(1),)
    assert sequencer.update(11.0, B, gate).events == (ItemReached(4),)
    later = [sequencer.update(now_s, B, Gate()).events for now_s in (12.0, 14.0, 20.0)]
    assert later == [(), (), ()]


def test_change_speed_sets_keeps_and_restores_the_leg_speed() -> None:
    gate = Gate()
    mission = mission_of(
        change_speed_item(3.5),
        waypoint_item(A),
        change_speed_item(-1.0),
        waypoint_item(B),
        change_speed_item(-2.0),
        waypoint_item(C),
    )
    sequencer = started(mission, SequencerConfig(default_speed_m_s=1.5))
    first = sequencer.update(0.0, OFFSHORE, gate)
    assert first.events == (SpeedChanged(3.5),)
    assert first.leg is not None and first.leg.speed_m_s == 3.5
    gate.open = True
    to_b = sequencer.update(1.0, A, gate)
    assert to_b.events == (ItemReached(2),)  # -1 means "no change": no event
    assert to_b.leg is not None and to_b.leg.speed_m_s == 3.5
    to_c = sequencer.update(2.0, B, gate)
    assert to_c.events == (ItemReached(4), SpeedChanged(1.5))
    assert to_c.leg is not None and to_c.leg.speed_m_s == 1.5


def test_resuming_forgets_the_mission_speed() -> None:
    sequencer = started(mission_of(change_speed_item(3.5), waypoint_item(A), waypoint_item(B)))
    assert sequencer.update(0.0, OFFSHORE, Gate()).leg.speed_m_s == 3.5  # type: ignore[union-attr]
    sequencer.pause()
    sequencer.start(5.0, restart=False)
    assert sequencer.update(5.0, OFFSHORE, Gate()).leg.speed_m_s == 2.0  # type: ignore[union-attr]


@pytest.mark.parametrize("behaviour", [DoneBehaviour.HOLD, DoneBehaviour.LOITER, DoneBehaviour.MANUAL])
def test_end_of_mission_reports_the_configured_behaviour(behaviour: DoneBehaviour) -> None:
    sequencer = started(mission_of(waypoint_item(A)), SequencerConfig(done_behaviour=behaviour))
    timeline = events_until_done(sequencer)
    assert timeline[-1][1] == MissionDone(behaviour)
    final = sequencer.status()
    assert (final.phase, final.mission_state, final.leg) == (Phase.DONE, MissionState.COMPLETE, None)
    assert final.mission_state == mavlink.MISSION_STATE_COMPLETE
    assert sequencer.update(99.0, A, Always()).events == ()


def test_restart_resets_the_jump_counters() -> None:
    sequencer = started(lake_vicchio_mission())
    now_s = 0.0
    seen: list[object] = []
    while not any(isinstance(event, JumpTaken) for event in seen):
        seen += sequencer.update(now_s, OFFSHORE, Always()).events
        now_s += 1.0
    assert JumpTaken(5, 1, 3) in seen
    sequencer.start(now_s, restart=True)
    timeline = events_until_done(sequencer, start_s=now_s)
    jumps = [event.remaining for _, event in timeline if isinstance(event, JumpTaken)]
    assert jumps == [3, 2, 1, 0]
    assert sum(isinstance(event, ItemReached) and event.seq == 1 for _, event in timeline) == 5


def test_a_complete_mission_starts_again_from_item_one() -> None:
    sequencer = started(mission_of(waypoint_item(A), waypoint_item(B), do_jump_item(1, 1)))
    first = events_until_done(sequencer)
    sequencer.start(1000.0, restart=False)
    assert sequencer.mission_state == MissionState.ACTIVE
    second = events_until_done(sequencer, start_s=1000.0)
    assert [event for _, event in second] == [event for _, event in first]


def test_set_current_mid_mission_turns_for_that_item_from_where_the_boat_is() -> None:
    gate = Gate()
    sequencer = started(lake_vicchio_mission())
    sequencer.update(0.0, OFFSHORE, gate)
    sequencer.set_current(3, 1.0)
    here = GeoPoint(43.9363, 11.4655)
    output = sequencer.update(1.5, here, gate)
    assert output.current_seq == 3 and output.phase == Phase.SAILING
    assert output.leg is not None and output.leg.target == C and output.leg.origin == here
    timeline = events_until_done(sequencer, start_s=2.0)
    reached = [event.seq for _, event in timeline if isinstance(event, ItemReached)]
    assert reached == [3, 4] + [1, 2, 3, 4] * 4 + [6]


def test_set_current_to_a_jump_takes_it_and_zero_means_item_one() -> None:
    sequencer = started(lake_vicchio_mission())
    sequencer.update(0.0, OFFSHORE, Gate())
    sequencer.set_current(5, 1.0)
    output = sequencer.update(1.0, OFFSHORE, Gate())
    assert output.events == (JumpTaken(5, 1, 3),)
    assert output.current_seq == 1
    sequencer.set_current(0, 2.0, reset_jumps=True)
    sequencer.update(2.0, OFFSHORE, Gate())
    assert sequencer.current_seq == 1
    sequencer.set_current(5, 3.0)
    assert sequencer.update(3.0, OFFSHORE, Gate()).events == (JumpTaken(5, 1, 3),)


def test_set_current_refuses_a_missing_item() -> None:
    sequencer = started(lake_vicchio_mission())
    with pytest.raises(MissionError) as caught:
        sequencer.set_current(7, 0.0)
    assert caught.value.result == mavlink.MAV_MISSION_INVALID_SEQUENCE
    assert caught.value.message == "no item 7 (mission has 7)"


def test_set_current_on_a_complete_mission_pauses_it_there() -> None:
    sequencer = started(mission_of(waypoint_item(A), waypoint_item(B), waypoint_item(C)))
    events_until_done(sequencer)
    sequencer.set_current(2, 50.0)
    assert sequencer.mission_state == MissionState.PAUSED
    sequencer.start(51.0, restart=False)
    timeline = events_until_done(sequencer, start_s=51.0)
    assert [event.seq for _, event in timeline if isinstance(event, ItemReached)] == [2, 3]


def test_set_current_before_start_is_where_a_resume_begins_and_a_restart_ignores() -> None:
    mission = mission_of(waypoint_item(A), waypoint_item(B), waypoint_item(C))
    resumed = Sequencer(mission)
    resumed.set_current(3, 0.0)
    assert resumed.mission_state == MissionState.NOT_STARTED and resumed.current_seq == 3
    resumed.start(0.0, restart=False)
    assert [event.seq for _, event in events_until_done(resumed) if isinstance(event, ItemReached)] == [3]
    restarted = Sequencer(mission)
    restarted.set_current(3, 0.0)
    restarted.start(0.0, restart=True)
    assert [event.seq for _, event in events_until_done(restarted) if isinstance(event, ItemReached)] == [
        1,
        2,
        3,
    ]


def test_pause_and_resume_restart_the_current_item_from_the_boats_position() -> None:
    gate = Gate(open=True)
    sequencer = started(lake_vicchio_mission())
    sequencer.update(0.0, OFFSHORE, gate)
    assert sequencer.update(1.0, A, gate).events == (HoldStarted(1, HOLD_TIME_S),)
    sequencer.pause()
    assert sequencer.mission_state == MissionState.PAUSED
    assert sequencer.update(2.0, A, gate).events == ()
    assert sequencer.update(60.0, A, gate).events == ()  # paused: the hold does not run out
    sequencer.start(100.0, restart=False)
    gate.open = False
    drifted = GeoPoint(43.9366, 11.4658)
    output = sequencer.update(100.0, drifted, gate)
    assert output.mission_state == MissionState.ACTIVE and output.phase == Phase.SAILING
    assert output.leg is not None and output.leg.seq == 1 and output.leg.origin == drifted
    gate.open = True
    assert sequencer.update(101.0, A, gate).events == (HoldStarted(1, HOLD_TIME_S),)
    assert sequencer.update(105.5, A, gate).events == ()
    assert sequencer.update(106.0, A, gate).events == (ItemReached(1),)


def test_legs_start_at_the_boat_then_at_the_previous_target() -> None:
    gate = Gate()
    mission = mission_of(waypoint_item(A, acceptance_radius_m=2.0), waypoint_item(B), waypoint_item(C))
    sequencer = started(mission, SequencerConfig(wp_radius_m=3.5))
    first = sequencer.update(0.0, OFFSHORE, gate).leg
    assert first is not None
    assert (first.origin, first.target, first.acceptance_radius_m) == (OFFSHORE, A, 2.0)
    gate.open = True
    second = sequencer.update(1.0, GeoPoint(43.93645, 11.46565), gate).leg
    assert second is not None
    assert (second.origin, second.target, second.acceptance_radius_m) == (A, B, 3.5)
    sequencer.update_config(SequencerConfig(wp_radius_m=5.0))
    assert sequencer.status().leg.acceptance_radius_m == 5.0  # type: ignore[union-attr]


def test_loiter_time_station_keeps_for_its_time_then_goes_on() -> None:
    gate = Gate()
    sequencer = started(mission_of(loiter_time_item(A, 30.0), waypoint_item(B)))
    sequencer.update(0.0, OFFSHORE, gate)
    gate.open = True
    arrived = sequencer.update(2.0, A, gate)
    assert arrived.events == (HoldStarted(1, 30.0),) and arrived.phase == Phase.LOITERING
    assert sequencer.update(31.5, A, gate).events == ()
    assert sequencer.update(32.0, A, gate).events == (ItemReached(1),)


def test_loiter_unlimited_never_completes_until_moved_on() -> None:
    gate = Gate(open=True)
    sequencer = started(mission_of(loiter_unlimited_item(A), waypoint_item(B)))
    sequencer.update(0.0, OFFSHORE, gate)
    arrived = sequencer.update(1.0, A, gate)
    assert arrived.events == (HoldStarted(1, math.inf),)
    far_later = sequencer.update(1e7, A, gate)
    assert far_later.events == () and far_later.phase == Phase.LOITERING
    assert far_later.hold_remaining_s == math.inf
    sequencer.set_current(2, 1e7)
    assert sequencer.update(1e7 + 1, A, gate).leg.target == B  # type: ignore[union-attr]


def test_return_to_launch_leads_to_home_wherever_home_moves() -> None:
    gate = Gate()
    sequencer = started(mission_of(waypoint_item(A), return_to_launch_item(), waypoint_item(C)))
    sequencer.update(0.0, OFFSHORE, gate)
    gate.open = True
    returning = sequencer.update(1.0, A, gate)
    assert returning.events == (ItemReached(1), ReturnHome())
    assert returning.phase == Phase.RETURNING
    assert (
        returning.leg is not None
        and returning.leg.target == HOME
        and returning.leg.command == cmd.NAV_RETURN_TO_LAUNCH
    )
    new_home = GeoPoint(43.9366, 11.4651)
    sequencer.set_home(new_home)
    assert sequencer.status().leg.target == new_home  # type: ignore[union-attr]
    assert sequencer.update(2.0, new_home, gate).events == (ItemReached(2),)


def test_set_home_at_the_boat_or_at_a_point_moves_the_rtl_target() -> None:
    gate = Gate(open=True)
    mission = mission_of(
        waypoint_item(A), set_home_item(None), waypoint_item(B), set_home_item(C), return_to_launch_item()
    )
    sequencer = started(mission)
    sequencer.update(0.0, OFFSHORE, gate)
    boat = GeoPoint(43.93644, 11.46564)
    first = sequencer.update(1.0, boat, gate)
    assert first.events[0] == ItemReached(1)
    home_here = first.events[1]
    assert isinstance(home_here, HomeSet)
    assert (home_here.lat_deg, home_here.lon_deg, home_here.from_current_position) == (
        boat.lat_deg,
        boat.lon_deg,
        True,
    )
    assert math.isnan(home_here.alt_m)
    second = sequencer.update(2.0, B, gate)
    assert second.events == (ItemReached(3), ReturnHome(), HomeSet(C.lat_deg, C.lon_deg, 0.0, False))
    assert second.leg is not None and second.leg.target == C
    assert sequencer.home == C


def test_do_items_before_the_first_and_after_the_last_nav_item_run() -> None:
    sequencer = started(mission_of(set_servo_item(9, 1100), waypoint_item(A), set_servo_item(9, 1900)))
    timeline = events_until_done(sequencer)
    assert [event for _, event in timeline] == [
        ServoSet(9, 1100),
        ItemReached(2),
        ServoSet(9, 1900),
        MissionDone(DoneBehaviour.HOLD),
    ]


def test_rtl_without_a_known_home_is_skipped_with_a_warning(caplog: pytest.LogCaptureFixture) -> None:
    mission = Mission.numbered([home_item(GeoPoint(0.0, 0.0)), waypoint_item(A), return_to_launch_item()])
    with caplog.at_level(logging.WARNING, logger="mission.sequencer"):
        timeline = events_until_done(started(mission))
    assert [event for _, event in timeline] == [
        ItemReached(1),
        ItemReached(2),
        MissionDone(DoneBehaviour.HOLD),
    ]
    assert "RTL skipped" in caplog.text


def test_states_follow_mavlink_mission_state() -> None:
    sequencer = Sequencer(mission_of(waypoint_item(A)))
    assert sequencer.mission_state == MissionState.NOT_STARTED == mavlink.MISSION_STATE_NOT_STARTED
    assert sequencer.status().phase == Phase.IDLE
    sequencer.start(0.0)
    assert sequencer.mission_state == MissionState.ACTIVE == mavlink.MISSION_STATE_ACTIVE
    sequencer.pause()
    assert sequencer.mission_state == MissionState.PAUSED == mavlink.MISSION_STATE_PAUSED
    sequencer.start(1.0, restart=False)
    output: SequencerOutput = sequencer.update(1.0, OFFSHORE, Always())
    assert (output.current_seq, output.item_count) == (1, 2)


@pytest.mark.parametrize("mission", [Mission.empty(), Mission.numbered([home_item(HOME)])])
def test_a_mission_with_nothing_after_home_cannot_start(mission: Mission) -> None:
    sequencer = Sequencer(mission)
    assert sequencer.mission_state == MissionState.NO_MISSION
    assert sequencer.current_seq == 0
    with pytest.raises(MissionError, match="no mission items"):
        sequencer.start(0.0)
    with pytest.raises(MissionError):
        sequencer.set_current(1, 0.0)


def test_the_sequencer_refuses_invalid_missions_and_other_lists() -> None:
    with pytest.raises(MissionError):
        Sequencer(mission_of(waypoint_item(A), do_jump_item(9, 1)))
    with pytest.raises(ValueError, match="MISSION lists"):
        Sequencer(Mission.empty(MissionType.FENCE))
    with pytest.raises(ValueError, match="positive"):
        SequencerConfig(wp_radius_m=0.0)
    with pytest.raises(ValueError, match="finite"):
        started(mission_of(waypoint_item(A))).update(math.nan, A, Always())


class SeedBox:
    """The seed's arrival test, standing in for the navigator: |dlat| and |dlon| <= 0.00002 deg."""

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        return (
            abs(position.lat_deg - leg.target.lat_deg) <= 0.00002
            and abs(position.lon_deg - leg.target.lon_deg) <= 0.00002
        )


@pytest.mark.parametrize("check", [RadiusOrLineCheck(), SeedBox()], ids=["radius-or-line", "seed-box"])
def test_a_simulated_boat_sails_the_seed_mission_with_either_arrival_test(check: object) -> None:
    # A boat that moves straight at the leg speed (no dynamics): the whole mission, 5 laps of
    # a ~30 m diamond with 5 s holds, ends back home.
    sequencer = started(lake_vicchio_mission())
    position, now_s, step_s = HOME, 0.0, 0.1
    reached: list[int] = []
    while sequencer.mission_state == MissionState.ACTIVE and now_s < 2000.0:
        output = sequencer.update(now_s, position, check)  # type: ignore[arg-type]
        reached += [event.seq for event in output.events if isinstance(event, ItemReached)]
        if output.leg is not None and output.phase in (Phase.SAILING, Phase.RETURNING):
            frame = LocalFrame(position.lat_deg, position.lon_deg)
            north_m, east_m = frame.to_ne(output.leg.target.lat_deg, output.leg.target.lon_deg)
            distance = math.hypot(north_m, east_m)
            fraction = min(1.0, output.leg.speed_m_s * step_s / distance) if distance > 0 else 0.0
            position = frame.to_latlon(north_m * fraction, east_m * fraction)
        now_s += step_s
    assert sequencer.mission_state == MissionState.COMPLETE
    assert reached == [1, 2, 3, 4] * 5 + [6]
    frame = LocalFrame(HOME.lat_deg, HOME.lon_deg)
    assert math.hypot(*frame.to_ne(position.lat_deg, position.lon_deg)) < 2.5


def test_the_upcoming_target_is_the_next_legs_through_every_jump_and_home_at_the_end() -> None:
    """On every leg of the seed mission the upcoming target is the target of the leg that follows:
    A after D while the jump is still taken, home after the last D, none on the way home."""
    sequencer = started(lake_vicchio_mission())
    legs: list[tuple[GeoPoint, GeoPoint | None]] = []
    last_seq = None
    now_s = 0.0
    while sequencer.mission_state == MissionState.ACTIVE:
        output = sequencer.update(now_s, OFFSHORE, Always())
        if output.leg is not None and output.current_seq != last_seq:
            last_seq = output.current_seq
            legs.append((output.leg.target, sequencer.upcoming_target()))
        now_s += 0.5
    targets = [target for target, _ in legs]
    assert targets[:5] == [A, B, C, D, A] and targets[-2:] == [D, HOME]
    for (_, upcoming), (next_target, _) in zip(legs, legs[1:]):
        assert upcoming == next_target
    assert legs[-1][1] is None
