"""Station keeping's states: return from beyond the radius, hold bow-on close to the spot, turn round
when a current from astern carries the boat off. Positions are taken raw (NAV_XTE_TC = 0) so a test
can move the boat between steps."""

import math

import pytest

from mission.geodesy import LocalFrame
from mavboat.navigation.station import LINE_CREEP_SPEED_M_S, LINE_TURN_SPEED_M_S, StationKeeper
from mavboat.parameters import declared_params
from mavboat.state import NavState

TARGET = (43.936445, 11.465400)


def nav_at(north_m, east_m, yaw_rad=0.0, velocity=(0.0, 0.0), time_s=0.0):
    point = LocalFrame(*TARGET).to_latlon(north_m, east_m)
    return NavState(time_s, point.lat_deg, point.lon_deg, 0.0, (*velocity, 0.0), 0.0, 0.0, yaw_rad, (0.0, 0.0, 0.0),
                    True, True)


def params(**values):
    p = declared_params()
    p.set("NAV_XTE_TC", 0.0)
    for name, value in values.items():
        p.set(name, value)
    return p


def test_beyond_the_radius_it_returns_and_holds_once_within_half_of_it():
    keeper, p = StationKeeper(), params()
    assert keeper.setpoint(*TARGET, nav_at(3.0, 0.0, yaw_rad=math.pi), p).speed_m_s > 0 and keeper.returning
    # GPS noise puts it just inside the radius: it keeps returning, it does not toggle
    keeper.setpoint(*TARGET, nav_at(1.8, 0.0, yaw_rad=math.pi), p)
    assert keeper.returning
    keeper.setpoint(*TARGET, nav_at(0.9, 0.0, yaw_rad=math.pi), p)
    assert not keeper.returning
    assert keeper.hold_heading_rad == math.pi  # the heading it came in on


def test_a_spot_beyond_the_radius_but_off_the_bow_is_held_on_to_not_circled():
    """Holding bow south, the spot 2.5 m ahead (beyond 2 m, within 60 deg of the bow): it holds on;
    5 m ahead (beyond twice the radius): it returns."""
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(0.5, 0.0, yaw_rad=math.pi), p)
    keeper.setpoint(*TARGET, nav_at(2.5, 0.0, yaw_rad=math.pi), p)
    assert not keeper.returning
    keeper.setpoint(*TARGET, nav_at(5.0, 0.0, yaw_rad=math.pi), p)
    assert keeper.returning


def test_a_spot_beyond_the_radius_abeam_makes_it_return():
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(0.5, 0.0, yaw_rad=math.pi), p)
    keeper.setpoint(*TARGET, nav_at(0.0, 2.5, yaw_rad=math.pi), p)
    assert keeper.returning


def test_carried_off_bow_first_by_a_current_from_astern_it_turns_round_and_takes_the_opposite_heading():
    """Holding bow north, the spot 0.6 m astern (beyond a quarter of the radius) and the boat still
    making 0.2 m/s north with the motor stopped: it returns at once and will hold bow south."""
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(0.1, 0.0, yaw_rad=0.0), p)
    assert keeper.hold_heading_rad == 0.0
    keeper.setpoint(*TARGET, nav_at(0.6, 0.0, yaw_rad=0.0, velocity=(0.2, 0.0)), p)
    assert keeper.returning and abs(keeper.hold_heading_rad) == math.pi


def test_drifting_back_down_current_with_the_bow_into_it_is_not_turning_round():
    """Holding bow north, pushed 0.6 m south (the spot ahead): it holds on and asks for speed."""
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(0.1, 0.0, yaw_rad=0.0), p)
    out = keeper.setpoint(*TARGET, nav_at(-0.6, 0.0, yaw_rad=0.0, velocity=(-0.2, 0.0)), p)
    assert not keeper.returning and out.speed_m_s > 0


def test_reset_forgets_the_hold_heading_and_the_return():
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(3.0, 0.0, yaw_rad=math.pi), p)
    keeper.reset()
    assert not keeper.returning and keeper.hold_heading_rad is None


def test_a_new_target_starts_afresh():
    keeper, p = StationKeeper(), params()
    keeper.setpoint(*TARGET, nav_at(3.0, 0.0, yaw_rad=math.pi), p)
    other = LocalFrame(*TARGET).to_latlon(3.0, 0.0)
    keeper.setpoint(other.lat_deg, other.lon_deg, nav_at(3.0, 0.0, yaw_rad=math.pi), p)
    assert not keeper.returning and keeper.hold_heading_rad == math.pi


def test_a_hold_on_the_next_legs_line_steers_onto_it_and_gives_way_to_turn():
    """AUTO holds a waypoint on the next leg's line: the bow north, the line east through a spot
    0.2 m south: psi_d = 90 + atan(0.2 / LINE_LOOKAHEAD_M 1.5) deg, 98 deg off the bow, so the boat is given
    LINE_TURN_SPEED_M_S (a forward-only boat does not turn with the motor stopped)."""
    keeper, p = StationKeeper(), params()
    keeper.hold_along(math.pi / 2)
    out = keeper.setpoint(*TARGET, nav_at(0.2, 0.0, yaw_rad=0.0), p)
    assert keeper.hold_heading_rad == math.pi / 2 and not keeper.returning
    assert out.heading_rad == pytest.approx(math.pi / 2 + math.atan(0.2 / 1.5), abs=1e-9)
    assert out.speed_m_s == pytest.approx(LINE_TURN_SPEED_M_S)


def test_turned_onto_the_line_it_creeps_along_it_crabbed_until_a_radius_past_the_spot():
    """Bow east along the line, 0.3 m north of it, making 0.5 m/s: 1.5 m past the spot it creeps on at
    LINE_CREEP_SPEED_M_S, 2.5 m past (beyond LOIT_RADIUS 2 m) it stops the motor (LOIT_SPEED_GAIN x
    ahead < 0) and coasts; the plain keeper would turn round (carried off bow-first). The bow is
    asked psi_d = 90 + atan(0.3 / 1.5) deg less the 20 deg of crab given, the hold heading stays the
    line's (it does not turn into a current)."""
    crab = math.radians(20.0)
    for past_m, speed in ((1.5, LINE_CREEP_SPEED_M_S), (2.5, -0.5 * 2.5)):
        keeper, p = StationKeeper(), params()
        keeper.hold_along(math.pi / 2, crab)
        for step in range(5):
            boat = nav_at(0.3, past_m, yaw_rad=math.pi / 2 - crab, velocity=(0.0, 0.5), time_s=0.1 * step)
            out = keeper.setpoint(*TARGET, boat, p)
        assert not keeper.returning and keeper.hold_heading_rad == math.pi / 2
        assert out.speed_m_s == pytest.approx(speed)
        assert out.heading_rad == pytest.approx(math.pi / 2 + math.atan(0.3 / 1.5) - crab, abs=1e-9)


def test_beyond_twice_the_radius_a_line_hold_returns_and_then_keeps_station_as_usual():
    keeper, p = StationKeeper(), params()
    keeper.hold_along(math.pi / 2)
    keeper.setpoint(*TARGET, nav_at(0.0, 4.5, yaw_rad=math.pi / 2, velocity=(0.0, 0.3)), p)
    assert keeper.returning and keeper.line_rad is None
