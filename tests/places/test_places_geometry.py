"""The geometry at every place: both local frames, geodesics, the geofence and mission validation,
on both sides of the equator and of Greenwich, at 71 N and across the 180th meridian."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mission.builders import fence_circle_item, fence_polygon_items, home_item, waypoint_item
from mission.errors import MissionError
from mission.geodesy import GeoPoint, LocalFrame, bearing_rad, distance_m
from mission.items import Mission, MissionType
from mission.validation import validate_mission
from mavboat.fence import Geofence
from sitl.geodesy import LocalFrame as SimulatorFrame
from tests.places.places import CHUKOTKA, PLACES, TAVEUNI, TITICACA, offset, square_about

MERIDIAN = GeoPoint(TAVEUNI.lat_deg, 180.0)
"""On the 180th meridian by Taveuni, Fiji."""


@pytest.mark.parametrize("place", PLACES, ids=[place.name for place in PLACES])
def test_both_local_frames_put_each_corner_at_its_geodesic_distance(place):
    autopilot = LocalFrame(place.lat_deg, place.lon_deg)
    simulator = SimulatorFrame(place.lat_deg, place.lon_deg)
    for corner in place.square():
        north_m, east_m = autopilot.to_ne(corner.lat_deg, corner.lon_deg)
        sim_north_m, sim_east_m, _ = simulator.to_local(corner.lat_deg, corner.lon_deg, 0.0)
        assert math.hypot(north_m - sim_north_m, east_m - sim_east_m) < 1e-6
        assert math.hypot(north_m, east_m) == pytest.approx(distance_m(place.home, corner), abs=0.005)
        assert math.atan2(east_m, north_m) == pytest.approx(bearing_rad(place.home, corner), abs=1e-4)
        back = autopilot.to_latlon(north_m, east_m)
        sim_lat, sim_lon, _ = simulator.to_geodetic(sim_north_m, sim_east_m)
        for lat, lon in ((back.lat_deg, back.lon_deg), (sim_lat, sim_lon)):
            assert lat == pytest.approx(corner.lat_deg, abs=1e-10)
            assert math.remainder(lon - corner.lon_deg, 360.0) == pytest.approx(0.0, abs=1e-10)


@pytest.mark.parametrize("place", (TAVEUNI, CHUKOTKA), ids=lambda place: place.name)
def test_a_frame_on_either_side_of_the_meridian_measures_the_short_way(place):
    west, east = place.home, place.square()[0]
    assert west.lon_deg > 179.999 and east.lon_deg < -179.999
    across_m = distance_m(west, east)
    assert 39.0 < across_m < 41.0
    autopilot = LocalFrame(west.lat_deg, west.lon_deg).to_ne(east.lat_deg, east.lon_deg)
    simulator = SimulatorFrame(west.lat_deg, west.lon_deg).to_local(east.lat_deg, east.lon_deg, 0.0)[:2]
    for north_m, east_m in (autopilot, simulator):
        assert east_m == pytest.approx(across_m, abs=0.01) and abs(north_m) < 0.01
    back = LocalFrame(east.lat_deg, east.lon_deg).to_ne(west.lat_deg, west.lon_deg)
    assert back[1] == pytest.approx(-across_m, abs=0.01)
    assert -180.0 <= LocalFrame(west.lat_deg, west.lon_deg).to_latlon(0.0, 100.0).lon_deg < -179.99


def test_geodesics_across_the_meridian_are_the_ones_beside_it():
    """Distance and bearing depend on the longitude difference only: across 180 deg as at 10 deg E."""
    start, end = GeoPoint(TAVEUNI.lat_deg, 179.9998), GeoPoint(TAVEUNI.lat_deg, -179.9998)
    beside_start, beside_end = GeoPoint(TAVEUNI.lat_deg, 10.0), GeoPoint(TAVEUNI.lat_deg, 10.0004)
    assert distance_m(start, end) == pytest.approx(distance_m(beside_start, beside_end), abs=1e-6)
    assert bearing_rad(start, end) == pytest.approx(bearing_rad(beside_start, beside_end), abs=1e-9)
    assert bearing_rad(start, end) == pytest.approx(math.pi / 2, abs=1e-5)  # east, not 360 deg round the world
    assert bearing_rad(end, start) == pytest.approx(-math.pi / 2, abs=1e-5)
    assert distance_m(GeoPoint(-16.8, 180.0), GeoPoint(-16.8, -180.0)) == 0.0


def _fence(*items) -> Geofence:
    return Geofence(Mission.numbered([item for group in items for item in group], MissionType.FENCE))


def test_a_polygon_fence_across_the_meridian_holds_both_sides():
    corners = square_about(MERIDIAN, 15.0)
    assert corners[0].lon_deg > 179.99 and corners[1].lon_deg < -179.99
    fence = _fence(fence_polygon_items(corners))
    insides = (MERIDIAN, GeoPoint(MERIDIAN.lat_deg, -180.0), offset(MERIDIAN, 5.0, 10.0), offset(MERIDIAN, -5.0, -10.0))
    for inside in insides:
        assert fence.breach_m(inside, None, 0.0) < -4.0
    for east_m in (25.0, -25.0):
        assert fence.breach_m(offset(MERIDIAN, 0.0, east_m), None, 0.0) == pytest.approx(10.0, abs=0.05)


def test_circle_fences_and_the_home_radius_measure_across_the_meridian():
    west, east = offset(MERIDIAN, 0.0, -10.0), offset(MERIDIAN, 0.0, 10.0)
    inclusion = _fence([fence_circle_item(west, 25.0)])
    assert inclusion.breach_m(east, None, 0.0) == pytest.approx(-5.0, abs=0.05)
    exclusion = _fence([fence_circle_item(west, 25.0, inclusion=False)])
    assert exclusion.breach_m(east, None, 0.0) == pytest.approx(5.0, abs=0.05)
    assert _fence().breach_m(east, west, 30.0) == pytest.approx(-10.0, abs=0.05)


def test_a_polygon_fence_in_the_south_west_holds_its_inside():
    centre = TITICACA.home
    corners = square_about(centre, 20.0)
    fence = _fence(fence_polygon_items(corners))
    assert fence.breach_m(centre, None, 0.0) == pytest.approx(-20.0, abs=0.2)  # sphere vs WGS-84: 0.5 %
    assert fence.breach_m(offset(centre, -30.0, 0.0), None, 0.0) == pytest.approx(10.0, abs=0.2)


@pytest.mark.parametrize("place", PLACES, ids=[place.name for place in PLACES])
def test_every_place_s_mission_is_valid(place):
    validate_mission(place.mission())


def test_a_fence_across_the_meridian_encloses_an_area():
    corners = square_about(MERIDIAN, 15.0)[:3]
    validate_mission(Mission.numbered(fence_polygon_items(corners), MissionType.FENCE))


@pytest.mark.parametrize("lat_deg", (90.0, -90.0))
def test_a_waypoint_at_a_pole_is_refused(lat_deg):
    """East is undefined at a pole: no leg could be sailed to it (the local frame refuses it)."""
    mission = Mission.numbered([home_item(TAVEUNI.home), waypoint_item(GeoPoint(lat_deg, 0.0))])
    with pytest.raises(MissionError) as refusal:
        validate_mission(mission)
    assert refusal.value.result == mavlink.MAV_MISSION_INVALID_PARAM5_X and refusal.value.seq == 1
    assert "pole" in str(refusal.value)


def test_the_meridian_itself_is_a_place_either_way_it_is_written():
    validate_mission(Mission.numbered([home_item(MERIDIAN), waypoint_item(GeoPoint(MERIDIAN.lat_deg, -180.0))]))
