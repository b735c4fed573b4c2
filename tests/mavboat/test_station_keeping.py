"""Station keeping's return set point against worked answers (test_station.py covers the drift/return
hysteresis; these pin its numbers).

Beyond LOIT_RADIUS (2 m) the keeper heads for the target at

    speed = min(WP_SPEED, (d - LOIT_RADIUS / 2) * LOIT_SPEED_GAIN) * (1 - 0.5 * min(|heading error|, 90 deg) / 90 deg),

with LOIT_SPEED_GAIN = 0.5 /s: half speed when the bow points 90 deg or more away from the target.
"""

import math

import pytest

from mission.geodesy import GeoPoint, LocalFrame
from mavboat.navigation.station import DRIFT, StationKeeper
from mavboat.parameters import declared_params
from mavboat.state import NavState

TARGET = GeoPoint(43.936445, 11.465400)


def nav_at(north_m: float, east_m: float, yaw_rad: float, target: GeoPoint = TARGET) -> NavState:
    """The boat ``north_m``, ``east_m`` from the target, heading ``yaw_rad``."""
    point = LocalFrame(target.lat_deg, target.lon_deg).to_latlon(north_m, east_m)
    return NavState(0.0, point.lat_deg, point.lon_deg, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, yaw_rad, (0.0, 0.0, 0.0),
                    True, True)


def keep(nav: NavState, target: GeoPoint = TARGET, params=None):
    return StationKeeper().setpoint(target.lat_deg, target.lon_deg, nav, params or declared_params())


def test_the_return_speed_is_the_gain_times_the_distance_beyond_half_the_radius():
    """3 m north, bow to the target (south): (3 - 1) * 0.5 = 1.0 m/s, heading 180 deg."""
    setpoint = keep(nav_at(3.0, 0.0, math.pi))
    assert setpoint.speed_m_s == pytest.approx(1.0, rel=1e-6)
    assert abs(setpoint.heading_rad) == pytest.approx(math.pi, abs=1e-6)


def test_the_return_speed_halves_when_the_bow_points_away_from_the_target():
    """3 m north: bow north (180 deg off) or east (90 deg off): 1.0 * 0.5 = 0.5 m/s;
    bow south-east (45 deg off): 1.0 * (1 - 0.5 * 0.5) = 0.75 m/s."""
    assert keep(nav_at(3.0, 0.0, 0.0)).speed_m_s == pytest.approx(0.5, rel=1e-6)
    assert keep(nav_at(3.0, 0.0, math.pi / 2)).speed_m_s == pytest.approx(0.5, rel=1e-6)
    assert keep(nav_at(3.0, 0.0, 3 * math.pi / 4)).speed_m_s == pytest.approx(0.75, rel=1e-6)


def test_the_return_heading_is_the_bearing_to_the_target():
    """3 m east: head west (-90 deg); 3 m south-west: head north-east (45 deg)."""
    assert keep(nav_at(0.0, 3.0, 0.0)).heading_rad == pytest.approx(-math.pi / 2, abs=1e-6)
    d = 3.0 / math.sqrt(2.0)
    assert keep(nav_at(-d, -d, 0.0)).heading_rad == pytest.approx(math.pi / 4, abs=1e-6)


def test_the_return_speed_follows_loit_speed_gain_and_is_capped_by_wp_speed():
    """LOIT_SPEED_GAIN = 1 /s at 3 m: 2 m/s, capped by WP_SPEED = 1.67 m/s; WP_SPEED 1.2 m/s: 1.2."""
    params = declared_params()
    params.set("LOIT_SPEED_GAIN", 1.0)
    assert keep(nav_at(3.0, 0.0, math.pi), params=params).speed_m_s == pytest.approx(1.67, rel=1e-6)
    params.set("WP_SPEED", 1.2)
    assert keep(nav_at(3.0, 0.0, math.pi), params=params).speed_m_s == pytest.approx(1.2, rel=1e-6)


def test_loit_radius_sets_where_the_drift_ends():
    """LOIT_RADIUS = 5 m: 4 m out it still drifts; 6 m out it returns at (6 - 2.5) * 0.5 = 1.75,
    capped by WP_SPEED (1.67)."""
    params = declared_params()
    params.set("LOIT_RADIUS", 5.0)
    assert keep(nav_at(4.0, 0.0, math.pi), params=params) == DRIFT
    assert keep(nav_at(6.0, 0.0, math.pi), params=params).speed_m_s == pytest.approx(1.67, rel=1e-6)


def test_reset_forgets_that_the_boat_was_returning():
    """Returning from 3 m, then reset: back at 1.5 m (inside the radius, beyond its half) it drifts."""
    keeper, params = StationKeeper(), declared_params()
    assert keeper.setpoint(TARGET.lat_deg, TARGET.lon_deg, nav_at(3.0, 0.0, math.pi), params) != DRIFT
    assert keeper.setpoint(TARGET.lat_deg, TARGET.lon_deg, nav_at(1.5, 0.0, math.pi), params) != DRIFT
    keeper.reset()
    assert keeper.setpoint(TARGET.lat_deg, TARGET.lon_deg, nav_at(1.5, 0.0, math.pi), params) == DRIFT


def test_station_keeping_across_the_antimeridian_heads_the_short_way():
    """Target on 180 deg at 16.8 S, the boat 3 m west of it (at 179.99997 E): head east (+90 deg)
    at (3 - 1) * 0.5 = 1 m/s, not 40 000 km west."""
    fiji = GeoPoint(-16.8, 180.0)
    setpoint = keep(nav_at(0.0, -3.0, math.pi / 2, target=fiji), target=fiji)
    assert setpoint.heading_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert setpoint.speed_m_s == pytest.approx(1.0, rel=1e-6)
