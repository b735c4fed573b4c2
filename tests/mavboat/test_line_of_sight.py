"""The line-of-sight navigator against answers worked from its law.

With the path angle pi_p of origin -> target, the cross-track error y (positive to
starboard of the path), the look-ahead Delta (NAV_LOS_DIST) and the integral gain kappa
(NAV_LOS_KI), the navigator commands

    psi_d = pi_p - atan((y + kappa * y_int) / Delta),
    y_int <- y_int + dt * Delta * y / (Delta^2 + (y + kappa * y_int)^2), |y_int| <= NAV_LOS_IMAX,

so with kappa = 0 it aims at the point Delta ahead of the boat's projection on the leg.
Delta = max(NAV_LOS_DIST, NAV_LOS_TIME * U) = max(3, 2 * 1.5) = 3 m here, kappa = 0.1, and the
integral grows only within NAV_LOS_IZONE = 1 m with the bow within 20 deg of the path. With the
boat at rest the crab angle is not learnt and the cross-track observer sees the position as
it is; tests that move the boat between steps turn the observer off (NAV_XTE_TC = 0).
Boat positions are placed in a local north/east frame at the leg's origin, so the
navigator's own frame sees them exactly where the test put them.
"""

import math

import pytest

from mission.geodesy import GeoPoint, LocalFrame, bearing_rad, distance_m
from mission.legs import Leg
from mavboat.mavlink import mavlink
from mavboat.navigation.line_of_sight import LineOfSightNavigator
from mavboat.parameters import declared_params
from mavboat.state import NavState

LAKE = GeoPoint(43.936445, 11.465400)  # the seed's Home on Lake Vicchio
SPEED_M_S = 1.5


def leg_from(origin: GeoPoint, north_m: float, east_m: float, *, seq: int = 1, hold_time_s: float = 0.0,
             radius_m: float = 2.0, speed_m_s: float = SPEED_M_S) -> Leg:
    """A leg from ``origin`` to the point ``north_m``, ``east_m`` from it."""
    target = LocalFrame(origin.lat_deg, origin.lon_deg).to_latlon(north_m, east_m)
    return Leg(seq=seq, command=mavlink.MAV_CMD_NAV_WAYPOINT, origin=origin, target=target,
               acceptance_radius_m=radius_m, hold_time_s=hold_time_s, speed_m_s=speed_m_s)


def boat_at(leg: Leg, north_m: float, east_m: float, yaw_rad: float = 0.0) -> NavState:
    """The boat ``north_m``, ``east_m`` from the leg's origin."""
    point = LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg).to_latlon(north_m, east_m)
    return NavState(0.0, point.lat_deg, point.lon_deg, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, yaw_rad,
                    (0.0, 0.0, 0.0), True, True)


def navigator(**values) -> LineOfSightNavigator:
    params = declared_params()
    for name, value in values.items():
        params.set(name, value)
    return LineOfSightNavigator(params)


def test_on_the_line_the_boat_is_steered_along_the_path():
    """On a north-east leg with no cross-track error psi_d = pi_p = 45 deg."""
    leg = leg_from(LAKE, 100.0, 100.0)
    guidance = navigator().guide(leg, boat_at(leg, 30.0, 30.0), 0.1)
    assert guidance.cross_track_m == pytest.approx(0.0, abs=1e-9)
    assert guidance.heading_rad == pytest.approx(math.pi / 4, abs=1e-9)


def test_a_boat_to_starboard_of_the_line_has_a_positive_cross_track_error_and_turns_to_port():
    """Northbound leg, boat 3 m east (starboard): y = +3, and with y_int = 0 at dt = 0,
    psi_d = 0 - atan(3 / 3) = -45 deg: it turns towards the line, to port."""
    leg = leg_from(LAKE, 100.0, 0.0)
    guidance = navigator().guide(leg, boat_at(leg, 20.0, 3.0), 0.0)
    assert guidance.cross_track_m == pytest.approx(3.0, abs=1e-6)
    assert guidance.heading_rad == pytest.approx(-math.pi / 4, abs=1e-6)


def test_a_boat_to_port_of_the_line_has_a_negative_cross_track_error_and_turns_to_starboard():
    """Eastbound leg (pi_p = 90 deg), boat 1.5 m north of it (port): y = -1.5,
    psi_d = 90 deg - atan(-1.5 / 3) = 90 + 26.565 deg = 116.565 deg, a turn towards the south."""
    leg = leg_from(LAKE, 0.0, 100.0)
    guidance = navigator().guide(leg, boat_at(leg, 1.5, 40.0), 0.0)
    assert guidance.cross_track_m == pytest.approx(-1.5, abs=1e-6)
    assert guidance.heading_rad == pytest.approx(math.pi / 2 + math.atan(0.5), abs=1e-6)


def test_with_no_integral_the_heading_points_at_the_look_ahead_point_on_the_leg():
    """kappa = 0: the heading is the bearing from the boat to the point Delta = 3 m ahead of
    its projection on the leg (checked against the geodesic bearing, an independent formula)."""
    leg = leg_from(LAKE, 0.0, 100.0)  # eastbound
    nav = boat_at(leg, -4.0, 25.0)  # 4 m south, to starboard
    guidance = navigator(NAV_LOS_KI=0.0).guide(leg, nav, 0.1)
    look_ahead = LocalFrame(LAKE.lat_deg, LAKE.lon_deg).to_latlon(0.0, 28.0)
    expected = bearing_rad(GeoPoint(nav.lat_deg, nav.lon_deg), look_ahead)
    assert guidance.heading_rad == pytest.approx(expected, abs=1e-4)
    assert guidance.heading_rad == pytest.approx(math.pi / 2 - math.atan(4.0 / 3.0), abs=1e-6)  # y = +4


def test_a_steady_cross_track_error_integrates_and_turns_the_boat_further_toward_the_line():
    """Northbound, y = 0.5 m held (inside NAV_LOS_IZONE = 1 m, bow on the path), Delta = 3,
    kappa = 0.1, dt = 1 s. Step 1: y_int = 3 * 0.5 / (9 + 0.25), psi_d = -atan((0.5 + 0.1 y_int) / 3).
    Step 2: y_int += 3 * 0.5 / (9 + (0.5 + 0.1 y_int)^2)."""
    leg = leg_from(LAKE, 100.0, 0.0)
    nav = navigator()
    kappa = 0.1
    first = nav.guide(leg, boat_at(leg, 10.0, 0.5), 1.0)
    y_int = 1.5 / 9.25
    assert first.heading_rad == pytest.approx(-math.atan((0.5 + kappa * y_int) / 3.0), abs=1e-6)
    second = nav.guide(leg, boat_at(leg, 10.0, 0.5), 1.0)
    y_int += 1.5 / (9.0 + (0.5 + kappa * y_int) ** 2)
    assert second.heading_rad == pytest.approx(-math.atan((0.5 + kappa * y_int) / 3.0), abs=1e-6)
    assert second.heading_rad < first.heading_rad < -math.atan(0.5 / 3.0)


def test_the_cross_track_integral_is_limited_by_nav_los_imax():
    """Held long enough, y_int stops at NAV_LOS_IMAX = 5 m: psi_d = -atan((0.5 + 0.1 * 5) / 3)."""
    leg = leg_from(LAKE, 100.0, 0.0)
    nav = navigator()
    for _ in range(400):
        guidance = nav.guide(leg, boat_at(leg, 10.0, 0.5), 1.0)
    assert guidance.heading_rad == pytest.approx(-math.atan(1.0 / 3.0), abs=1e-6)


def test_the_integral_does_not_grow_while_capturing_the_line_or_turning():
    """2 m off (beyond NAV_LOS_IZONE), or 0.5 m off with the bow 30 deg from the path: pure LOS."""
    leg = leg_from(LAKE, 100.0, 0.0)
    nav = navigator()
    for _ in range(20):
        far = nav.guide(leg, boat_at(leg, 10.0, 2.0), 1.0)
    assert far.heading_rad == pytest.approx(-math.atan(2.0 / 3.0), abs=1e-9)
    nav = navigator()
    for _ in range(20):
        turning = nav.guide(leg, boat_at(leg, 10.0, 0.5, yaw_rad=math.radians(30.0)), 1.0)
    assert turning.heading_rad == pytest.approx(-math.atan(0.5 / 3.0), abs=1e-9)


def test_reset_and_a_new_leg_both_forget_the_integral():
    """After reset (or on a new leg) the first step with dt = 0 is the pure LOS answer -atan(0.5 / 3)."""
    leg = leg_from(LAKE, 100.0, 0.0)
    nav = navigator()
    for _ in range(20):
        nav.guide(leg, boat_at(leg, 10.0, 0.5), 1.0)
    nav.reset()
    assert nav.guide(leg, boat_at(leg, 10.0, 0.5), 0.0).heading_rad == pytest.approx(-math.atan(0.5 / 3.0), abs=1e-6)
    for _ in range(20):
        nav.guide(leg, boat_at(leg, 10.0, 0.5), 1.0)
    next_leg = leg_from(LAKE, 100.0, 0.0, seq=2)
    assert nav.guide(next_leg, boat_at(next_leg, 10.0, 0.5), 0.0).heading_rad == pytest.approx(
        -math.atan(0.5 / 3.0), abs=1e-6)


def test_distance_and_bearing_to_the_target_are_reported():
    """Boat at the origin of a leg 30 m north, 40 m east: distance 50 m, bearing atan2(40, 30)."""
    leg = leg_from(LAKE, 30.0, 40.0)
    guidance = navigator().guide(leg, boat_at(leg, 0.0, 0.0), 0.1)
    assert guidance.distance_m == pytest.approx(50.0, abs=1e-6)
    assert guidance.bearing_rad == pytest.approx(math.atan2(40.0, 30.0), abs=1e-9)


def test_a_leg_of_zero_length_steers_straight_at_the_target():
    """Origin == target: no path angle, so the heading is the bearing to the target (due west here)."""
    leg = leg_from(LAKE, 0.0, 0.0)
    guidance = navigator().guide(leg, boat_at(leg, 0.0, 5.0), 0.1)
    assert guidance.heading_rad == pytest.approx(-math.pi / 2, abs=1e-9)
    assert guidance.cross_track_m == 0.0 and guidance.distance_m == pytest.approx(5.0, abs=1e-6)


def test_without_a_hold_the_speed_is_the_legs_all_the_way_to_the_point():
    leg = leg_from(LAKE, 100.0, 0.0, hold_time_s=0.0)
    assert navigator().guide(leg, boat_at(leg, 99.0, 0.0), 0.1).speed_m_s == SPEED_M_S


def test_before_a_hold_the_speed_ramps_down_over_nav_slow_dist_to_a_floor_of_thirty_percent():
    """speed = max(0.3 v, min(v, v * d / NAV_SLOW_DIST)), NAV_SLOW_DIST = 4 m, v = 1.5 m/s:
    d = 10 m -> 1.5; d = 2 m -> 0.75; d = 0.5 m -> max(0.45, 0.1875) = 0.45."""
    leg = leg_from(LAKE, 100.0, 0.0, hold_time_s=5.0)
    nav = navigator(NAV_XTE_TC=0.0)
    assert nav.guide(leg, boat_at(leg, 90.0, 0.0), 0.1).speed_m_s == pytest.approx(1.5)
    assert nav.guide(leg, boat_at(leg, 98.0, 0.0), 0.1).speed_m_s == pytest.approx(0.75, abs=1e-6)
    assert nav.guide(leg, boat_at(leg, 99.5, 0.0), 0.1).speed_m_s == pytest.approx(0.45, abs=1e-6)


def test_arrival_within_the_acceptance_radius():
    leg = leg_from(LAKE, 100.0, 0.0, radius_m=2.0)
    nav = navigator()
    assert nav.reached(leg, position_of(leg, 98.5, 0.5))  # 1.58 m from the target
    assert not nav.reached(leg, position_of(leg, 97.0, 0.0))  # 3 m short, before the line


def test_arrival_past_the_finish_line_even_far_off_the_leg():
    """The finish line passes through the target perpendicular to the leg: a boat pushed 20 m
    off to the side but 0.1 m past it has arrived; one 0.1 m before it has not."""
    leg = leg_from(LAKE, 100.0, 0.0, radius_m=2.0)
    nav = navigator()
    assert nav.reached(leg, position_of(leg, 100.1, 20.0))
    assert not nav.reached(leg, position_of(leg, 99.9, 20.0))


def position_of(leg: Leg, north_m: float, east_m: float) -> GeoPoint:
    return LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg).to_latlon(north_m, east_m)


ANTIMERIDIAN_FIJI = GeoPoint(-16.8, 179.9995)  # Taveuni, Fiji: south of the equator, on the 180th meridian


def test_an_eastbound_leg_across_the_antimeridian_is_due_east_and_short():
    """From 179.9995 E to 179.9995 W is 0.001 deg of longitude east (about 106.6 m at 16.8 S),
    not 359.999 deg west; a boat on the line half-way is steered due east."""
    target = GeoPoint(-16.8, -179.9995)
    leg = Leg(seq=1, command=mavlink.MAV_CMD_NAV_WAYPOINT, origin=ANTIMERIDIAN_FIJI, target=target,
              acceptance_radius_m=2.0, hold_time_s=0.0, speed_m_s=SPEED_M_S)
    nav = navigator(NAV_XTE_TC=0.0)
    start = nav.guide(leg, boat_at(leg, 0.0, 0.0), 0.1)
    assert start.distance_m == pytest.approx(distance_m(ANTIMERIDIAN_FIJI, target), abs=1e-3)
    assert 100.0 < start.distance_m < 110.0
    assert start.heading_rad == pytest.approx(math.pi / 2, abs=1e-9)
    half_way = nav.guide(leg, boat_at(leg, 0.0, start.distance_m / 2), 0.1)
    assert half_way.heading_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert half_way.distance_m == pytest.approx(start.distance_m / 2, abs=1e-6)


def test_across_the_antimeridian_the_cross_track_sign_and_the_arrival_hold():
    """Eastbound over 180 deg: a boat 2 m south is to starboard (y = +2,
    psi_d = 90 - atan(2 / 3) = 56.3 deg, back north towards the line); arrival is past the target, not before it."""
    target = GeoPoint(-16.8, -179.9995)
    leg = Leg(seq=1, command=mavlink.MAV_CMD_NAV_WAYPOINT, origin=ANTIMERIDIAN_FIJI, target=target,
              acceptance_radius_m=2.0, hold_time_s=0.0, speed_m_s=SPEED_M_S)
    nav = navigator(NAV_XTE_TC=0.0)
    length = nav.guide(leg, boat_at(leg, 0.0, 0.0), 0.0).distance_m
    guidance = nav.guide(leg, boat_at(leg, -2.0, length - 20.0), 0.0)
    assert guidance.cross_track_m == pytest.approx(2.0, abs=1e-6)
    assert guidance.heading_rad == pytest.approx(math.pi / 2 - math.atan(2.0 / 3.0), abs=1e-6)
    assert not nav.reached(leg, position_of(leg, 0.0, length - 5.0))
    assert nav.reached(leg, position_of(leg, 10.0, length + 0.5))


def test_south_of_the_equator_a_north_east_leg_is_steered_as_in_the_north():
    """At 33.9 S (Sydney) the geometry is the same: a north-east leg is 45 deg, and a boat
    3 m to its south-east (starboard) side is steered 45 - atan(3 / 3) = 0 deg."""
    sydney = GeoPoint(-33.87, 151.21)
    leg = leg_from(sydney, 100.0, 100.0)
    offset = 3.0 / math.sqrt(2.0)
    guidance = navigator().guide(leg, boat_at(leg, 40.0 - offset, 40.0 + offset), 0.0)
    assert guidance.cross_track_m == pytest.approx(3.0, abs=1e-6)
    assert guidance.heading_rad == pytest.approx(0.0, abs=1e-6)


def moving_boat(leg: Leg, north_m: float, east_m: float, yaw_rad: float, course_rad: float, speed_m_s: float,
                yaw_rate_rad_s: float = 0.0) -> NavState:
    """The boat heading ``yaw_rad`` while making ``speed_m_s`` over ground along ``course_rad``."""
    point = LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg).to_latlon(north_m, east_m)
    velocity = (speed_m_s * math.cos(course_rad), speed_m_s * math.sin(course_rad), 0.0)
    return NavState(0.0, point.lat_deg, point.lon_deg, 0.0, velocity, 0.0, 0.0, yaw_rad,
                    (0.0, 0.0, yaw_rate_rad_s), True, True)


def test_a_measured_crab_angle_turns_the_bow_up_current_by_as_much():
    """On the line of a northbound leg, bow north but the ground track 10 deg to starboard at
    1.5 m/s (a current from port): after 60 s of 0.1 s steps the current learnt is the slip
    across the bow, 1.5 sin(10 deg) = 0.26 m/s east, which on this leg needs 10 deg of crab; the
    bow is asked about 10 deg to port of the path (the residual filter takes the last 0.2 deg)."""
    leg = leg_from(LAKE, 100.0, 0.0)
    nav = navigator(NAV_XTE_TC=0.0)
    crab = math.radians(10.0)
    for _ in range(600):
        guidance = nav.guide(leg, moving_boat(leg, 10.0, 0.0, 0.0, crab, SPEED_M_S), 0.1)
    assert nav.current.current_ne[1] == pytest.approx(SPEED_M_S * math.sin(crab), rel=0.01)
    assert nav.crab_rad == pytest.approx(crab, abs=math.radians(0.3))
    assert guidance.heading_rad == pytest.approx(-nav.crab_rad, abs=1e-9)


def test_a_current_learnt_on_one_leg_gives_the_next_leg_its_crab_angle_at_once():
    """0.3 m/s of current toward the north learnt sailing east; on a fresh westbound leg, making
    1.5 m/s, the first step already asks asin(0.3 / 1.5) = 11.5 deg of crab: the current sets
    the boat to starboard, so the bow points that much south of west, up-current."""
    nav = navigator(NAV_XTE_TC=0.0)
    east = leg_from(LAKE, 0.0, 100.0)
    # bow east, slipping north at 0.3 m/s: ground velocity (0.3, 1.5)
    boat = moving_boat(east, 0.0, 10.0, math.pi / 2, math.atan2(1.5, 0.3), math.hypot(1.5, 0.3))
    for _ in range(300):
        nav.guide(east, boat, 0.1)
    west = leg_from(LocalFrame(LAKE.lat_deg, LAKE.lon_deg).to_latlon(0.0, 100.0), 0.0, -100.0, seq=2)
    nav.guide(west, moving_boat(west, 0.0, -1.0, -math.pi / 2 - math.atan(0.3 / 1.5), -math.pi / 2, SPEED_M_S), 0.1)
    expected = math.asin(0.3 / 1.5)
    assert nav.current.current_ne[0] == pytest.approx(0.3, rel=0.02)
    assert nav.crab_rad - nav.crab_residual_rad == pytest.approx(expected, abs=1e-3)


def test_the_crab_angle_is_for_the_speed_being_made_slowing_for_a_hold_or_still_slow():
    """0.3 m/s of current toward the north learnt sailing east. Westbound, at rest 2 m before a point
    with a hold, the speed planned there is 1.5 x 2 / NAV_SLOW_DIST 4 = 0.75 m/s: the crab asked is
    asin(0.3 / 0.75) = 23.6 deg, not the 11.5 deg of the leg speed. At rest at the start of a long
    leg it is the crab of 60 % of the leg speed (the boat is still getting under way):
    asin(0.3 / 0.9) = 19.5 deg; ``crab_for`` gives the same for any path and speed."""
    nav = navigator(NAV_XTE_TC=0.0)
    east = leg_from(LAKE, 0.0, 100.0)
    boat = moving_boat(east, 0.0, 10.0, math.pi / 2, math.atan2(1.5, 0.3), math.hypot(1.5, 0.3))
    for _ in range(300):
        nav.guide(east, boat, 0.1)
    start = LocalFrame(LAKE.lat_deg, LAKE.lon_deg).to_latlon(0.0, 100.0)
    for seq, hold_s, length_m, expected in ((2, 5.0, -12.0, math.asin(0.3 / 0.75)), (3, 0.0, -100.0, math.asin(0.3 / 0.9))):
        west = leg_from(start, 0.0, length_m, seq=seq, hold_time_s=hold_s)
        nav.guide(west, boat_at(west, 0.0, length_m + 2.0 if hold_s else -1.0, yaw_rad=-math.pi / 2), 0.1)
        assert nav.crab_rad - nav.crab_residual_rad == pytest.approx(expected, abs=2e-3)
    assert nav.crab_for(-math.pi / 2, 0.4) - nav.crab_residual_rad == pytest.approx(math.asin(0.3 / 0.4), abs=2e-3)


def test_the_crab_angle_is_not_learnt_slow_turning_or_beyond_35_degrees():
    leg = leg_from(LAKE, 100.0, 0.0)
    cases = [moving_boat(leg, 10.0, 0.0, 0.0, math.radians(10.0), 0.5 * SPEED_M_S),  # slow: COG is noise
             moving_boat(leg, 10.0, 0.0, 0.0, math.radians(10.0), SPEED_M_S, yaw_rate_rad_s=0.5),  # turning
             moving_boat(leg, 10.0, 0.0, 0.0, math.radians(50.0), SPEED_M_S)]  # a turn, not a current
    for boat in cases:
        nav = navigator()
        for _ in range(50):
            nav.guide(leg, boat, 0.1)
        assert nav.crab_rad == 0.0


def test_the_look_ahead_grows_with_the_leg_speed():
    """At 3 m/s Delta = 2 s * 3 m/s = 6 m: 1 m off the line, psi_d = -atan(1 / 6)."""
    leg = leg_from(LAKE, 100.0, 0.0, speed_m_s=3.0)
    assert navigator().guide(leg, boat_at(leg, 10.0, 1.0), 0.0).heading_rad == pytest.approx(
        -math.atan(1.0 / 6.0), abs=1e-9)


def test_a_turn_at_a_waypoint_without_a_hold_begins_r_tan_half_the_turn_before_it():
    """Northbound 100 m leg, then east: a 90 deg turn with NAV_TURN_RADIUS 1.5 m begins 1.5 m
    before the waypoint: there the waypoint counts as reached and the boat is steered onto the
    eastbound line (1.5 m north of the boat: psi_d = 90 + atan(1.5 / 3) deg)."""
    leg = leg_from(LAKE, 100.0, 0.0, radius_m=0.5)
    upcoming = position_of(leg, 100.0, 50.0)
    nav = navigator(NAV_XTE_TC=0.0)
    nav.plan_turn(upcoming)
    assert not nav.reached(leg, position_of(leg, 98.4, 0.0))
    assert nav.reached(leg, position_of(leg, 98.6, 0.0))
    before = nav.guide(leg, boat_at(leg, 98.0, 0.0), 0.1)
    assert before.heading_rad == pytest.approx(0.0, abs=1e-6)
    turning = nav.guide(leg, boat_at(leg, 98.6, 0.0), 0.1)
    assert turning.heading_rad == pytest.approx(math.pi / 2 - math.atan(1.4 / 3.0), abs=1e-4)


def test_no_turn_is_planned_before_a_hold_or_without_a_next_point():
    leg = leg_from(LAKE, 100.0, 0.0, hold_time_s=5.0, radius_m=0.5)
    nav = navigator()
    nav.plan_turn(position_of(leg, 100.0, 50.0))
    assert not nav.reached(leg, position_of(leg, 99.0, 0.0))
    nav.plan_turn(None)
    assert not nav.reached(leg_from(LAKE, 100.0, 0.0, radius_m=0.5), position_of(leg, 99.0, 0.0))
