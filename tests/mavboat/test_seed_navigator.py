"""The seed navigator reproduces the thesis' algorithm (its Arduino appendix):

    DifLat = RifLat - Lat;  DifLon = RifLon - Lon;
    TetaD = atan2(DifLon, DifLat) * RAD_TO_DEG;             // the bearing, raw degrees
    if ((abs(DifLon) <= RaggioGPS) && (abs(DifLat) <= RaggioGPS))  // arrival: a box
        ... next point ...
    float RaggioGPS = 0.000020;

so the bearing ignores cos(latitude) and the arrival is a box of +-0.00002 deg in both
latitude and longitude, inclusive, with no finish line; the speed is the leg's. These
tests check the faults are reproduced, against answers worked from those two lines.
"""

import math

import pytest

from mission.geodesy import GeoPoint, LocalFrame, bearing_rad
from mission.legs import Leg
from mavboat.mavlink import mavlink
from mavboat.navigation.seed import SeedNavigator, seed_bearing_rad, seed_box_reached
from mavboat.parameters import declared_params
from mavboat.state import NavState

# Lake Vicchio, the thesis' test mission (DIGEST.md): A and B
POINT_A = GeoPoint(43.936445, 11.465644)
POINT_B = GeoPoint(43.936275, 11.465941)


def leg_to(target: GeoPoint, *, origin: GeoPoint = POINT_A, radius_m: float = 2.0, hold_time_s: float = 0.0,
           speed_m_s: float = 1.4) -> Leg:
    return Leg(seq=1, command=mavlink.MAV_CMD_NAV_WAYPOINT, origin=origin, target=target,
               acceptance_radius_m=radius_m, hold_time_s=hold_time_s, speed_m_s=speed_m_s)


def nav_at(point: GeoPoint) -> NavState:
    return NavState(0.0, point.lat_deg, point.lon_deg, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), True, True)


def offset(point: GeoPoint, dlat_deg: float, dlon_deg: float) -> GeoPoint:
    return GeoPoint(point.lat_deg + dlat_deg, point.lon_deg + dlon_deg)


def test_the_seed_bearing_is_atan2_of_the_raw_longitude_and_latitude_differences():
    """Equal degree differences give 45 deg at any latitude, and each quadrant its own sign:
    atan2(dlon, dlat) for (+,+) 45, (+,-) 135, (-,-) -135, (-,+) -45 deg; due south is +180."""
    boat = POINT_A
    assert seed_bearing_rad(boat, offset(boat, 0.001, 0.001)) == pytest.approx(math.radians(45.0))
    assert seed_bearing_rad(boat, offset(boat, -0.001, 0.001)) == pytest.approx(math.radians(135.0))
    assert seed_bearing_rad(boat, offset(boat, -0.001, -0.001)) == pytest.approx(math.radians(-135.0))
    assert seed_bearing_rad(boat, offset(boat, 0.001, -0.001)) == pytest.approx(math.radians(-45.0))
    assert seed_bearing_rad(boat, offset(boat, -0.001, 0.0)) == pytest.approx(math.pi)
    assert seed_bearing_rad(boat, offset(boat, 0.0, 0.001)) == pytest.approx(math.pi / 2)


def test_the_seed_bearing_keeps_the_thesis_fault_of_unscaled_longitude():
    """At 43.9 N a point equally far north and east in metres (true bearing 45 deg) is
    0.000900 deg north but 0.001245 deg east, so the seed aims at atan(M / (N cos(lat)))
    = atan(0.99652 / 0.72011) = 54.15 deg, 9 deg east of the true bearing."""
    target = LocalFrame(POINT_A.lat_deg, POINT_A.lon_deg).to_latlon(100.0, 100.0)
    assert bearing_rad(POINT_A, target) == pytest.approx(math.radians(45.0), abs=1e-3)
    assert math.degrees(seed_bearing_rad(POINT_A, target)) == pytest.approx(54.15, abs=0.01)


def test_the_thesis_leg_a_to_b_is_aimed_at_by_raw_differences():
    """A -> B of the Lake Vicchio mission: dlat = -0.000170, dlon = +0.000297 deg,
    atan2(0.000297, -0.000170) = 180 - 60.21 = 119.79 deg (the true bearing is 128.4 deg)."""
    guidance = SeedNavigator(declared_params()).guide(leg_to(POINT_B), nav_at(POINT_A), 0.05)
    assert math.degrees(guidance.heading_rad) == pytest.approx(119.79, abs=0.01)
    assert guidance.heading_rad == guidance.bearing_rad
    assert math.degrees(bearing_rad(POINT_A, POINT_B)) == pytest.approx(128.4, abs=0.05)


def test_arrival_is_the_thesis_box_of_two_hundred_thousandths_of_a_degree_in_both_axes():
    """|dlat| <= 0.00002 and |dlon| <= 0.00002 deg (SEED_WP_BOX): inside both is arrived,
    outside either is not, whichever side."""
    target = POINT_B
    for dlat, dlon in ((0.0000195, 0.0000195), (-0.0000195, 0.0), (0.0, -0.0000195), (0.0, 0.0)):
        assert seed_box_reached(offset(target, dlat, dlon), target, 0.00002), (dlat, dlon)
    for dlat, dlon in ((0.0000205, 0.0), (0.0, 0.0000205), (-0.0000205, -0.0000205), (0.0000195, -0.0000205)):
        assert not seed_box_reached(offset(target, dlat, dlon), target, 0.00002), (dlat, dlon)


def test_the_box_reaches_further_at_its_corner_than_along_its_sides():
    """At 43.9 N the box is 2.22 m north-south and 1.60 m east-west (half-sizes): a point near its
    corner, (0.0000195, 0.0000195) deg, is 2.17 m north and 1.56 m east, 2.67 m away, and counts
    as arrived; a point 0.000021 deg (2.33 m) due north does not."""
    navigator = SeedNavigator(declared_params())
    leg = leg_to(POINT_B)
    corner = offset(POINT_B, 0.0000195, 0.0000195)
    north = offset(POINT_B, 0.000021, 0.0)
    assert navigator.reached(leg, corner) and not navigator.reached(leg, north)
    frame = LocalFrame(POINT_B.lat_deg, POINT_B.lon_deg)
    assert math.hypot(*frame.to_ne(corner.lat_deg, corner.lon_deg)) == pytest.approx(2.67, abs=0.01)
    assert math.hypot(*frame.to_ne(north.lat_deg, north.lon_deg)) == pytest.approx(2.33, abs=0.01)


def test_the_legs_acceptance_radius_and_finish_line_play_no_part():
    """The seed knows no radius and no finish line: 5 m from the target with a 10 m radius,
    or 5 m past the target, is not arrived."""
    navigator = SeedNavigator(declared_params())
    frame = LocalFrame(POINT_B.lat_deg, POINT_B.lon_deg)
    leg = leg_to(POINT_B, radius_m=10.0)
    assert not navigator.reached(leg, frame.to_latlon(5.0, 0.0))
    beyond = frame.to_latlon(-3.5, 3.5)  # past B on the A -> B direction (south-east)
    assert not navigator.reached(leg, beyond)


def test_the_box_follows_seed_wp_box():
    params = declared_params()
    navigator = SeedNavigator(params)
    leg = leg_to(POINT_B)
    point = offset(POINT_B, 0.00004, 0.0)
    assert not navigator.reached(leg, point)
    params.set("SEED_WP_BOX", 0.00005)
    assert navigator.reached(leg, point)


def test_the_speed_is_the_legs_even_before_a_hold():
    """The thesis drove at its set point right up to the point and stopped there."""
    guidance = SeedNavigator(declared_params()).guide(leg_to(POINT_B, hold_time_s=10.0, speed_m_s=1.4),
                                                      nav_at(offset(POINT_B, 0.00003, 0.0)), 0.05)
    assert guidance.speed_m_s == 1.4


def test_the_seed_navigator_has_no_cross_track_and_no_memory():
    """It aims at the point: no cross-track error (NaN), the same answer before and after reset."""
    navigator = SeedNavigator(declared_params())
    leg = leg_to(POINT_B)
    first = navigator.guide(leg, nav_at(POINT_A), 0.05)
    navigator.reset()
    again = navigator.guide(leg, nav_at(POINT_A), 0.05)
    assert math.isnan(first.cross_track_m)
    assert (first.heading_rad, first.distance_m) == (again.heading_rad, again.distance_m)


def test_the_logged_distance_is_metres_on_a_sphere():
    """Only for the logs: 0.001 deg of latitude on a 6371 km sphere is 111.19 m."""
    guidance = SeedNavigator(declared_params()).guide(leg_to(offset(POINT_A, 0.001, 0.0)), nav_at(POINT_A), 0.05)
    assert guidance.distance_m == pytest.approx(6_371_000.0 * math.radians(0.001), rel=1e-9)
