"""Station keeping's set points against worked answers (test_station.py covers its states).

Returning (from beyond LOIT_RADIUS = 2 m) the keeper heads for the spot at

    speed = max(0.4, min(WP_SPEED, LOIT_SPEED_GAIN * d) * (1 - 0.5 * min(|heading error|, 90 deg) / 90 deg)),

with LOIT_SPEED_GAIN = 0.5 /s. Holding with the hold heading psi_h, the spot ahead a and to
starboard c (in psi_h's frame), it asks for psi_h + atan(c / NAV_LOS_DIST) (3 m) at
min(WP_SPEED, LOIT_SPEED_GAIN * a), and psi_h turns towards that heading by 1 - exp(-dt / 8 s).
Positions are raw (NAV_XTE_TC = 0).
"""

import math

import pytest

from mission.geodesy import GeoPoint, LocalFrame
from mavboat.navigation.station import StationKeeper
from tests.mavboat.test_station import params
from mavboat.state import NavState

TARGET = GeoPoint(43.936445, 11.465400)


def nav_at(north_m: float, east_m: float, yaw_rad: float, target: GeoPoint = TARGET, time_s: float = 0.0) -> NavState:
    """The boat ``north_m``, ``east_m`` from the target, heading ``yaw_rad``."""
    point = LocalFrame(target.lat_deg, target.lon_deg).to_latlon(north_m, east_m)
    return NavState(time_s, point.lat_deg, point.lon_deg, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, yaw_rad, (0.0, 0.0, 0.0),
                    True, True)


def keep(nav: NavState, target: GeoPoint = TARGET, p=None, keeper=None):
    return (keeper or StationKeeper()).setpoint(target.lat_deg, target.lon_deg, nav, p or params())


def test_the_return_speed_is_the_gain_times_the_distance():
    """3 m north, bow to the spot (south): 0.5 * 3 = 1.5 m/s, heading 180 deg."""
    setpoint = keep(nav_at(3.0, 0.0, math.pi))
    assert setpoint.speed_m_s == pytest.approx(1.5, rel=1e-6)
    assert abs(setpoint.heading_rad) == pytest.approx(math.pi, abs=1e-6)


def test_the_return_speed_halves_when_the_bow_points_away_but_keeps_enough_to_turn():
    """3 m north: bow north (180 deg off) or east (90 deg off): 0.75 m/s; bow south-east (45 deg
    off): 1.5 * 0.75; with LOIT_SPEED_GAIN 0.1 and the bow away: 0.15, raised to 0.4 m/s."""
    assert keep(nav_at(3.0, 0.0, 0.0)).speed_m_s == pytest.approx(0.75, rel=1e-6)
    assert keep(nav_at(3.0, 0.0, math.pi / 2)).speed_m_s == pytest.approx(0.75, rel=1e-6)
    assert keep(nav_at(3.0, 0.0, 3 * math.pi / 4)).speed_m_s == pytest.approx(1.125, rel=1e-6)
    assert keep(nav_at(3.0, 0.0, 0.0), p=params(LOIT_SPEED_GAIN=0.1)).speed_m_s == pytest.approx(0.4, rel=1e-6)


def test_the_return_heading_is_the_bearing_to_the_spot():
    """3 m east: head west (-90 deg); 3 m south-west: head north-east (45 deg)."""
    assert keep(nav_at(0.0, 3.0, 0.0)).heading_rad == pytest.approx(-math.pi / 2, abs=1e-6)
    d = 3.0 / math.sqrt(2.0)
    assert keep(nav_at(-d, -d, 0.0)).heading_rad == pytest.approx(math.pi / 4, abs=1e-6)


def test_the_return_speed_is_capped_by_wp_speed():
    """LOIT_SPEED_GAIN = 1 /s at 3 m: 3 m/s, capped by WP_SPEED = 1.67 m/s; WP_SPEED 1.2 m/s: 1.2."""
    assert keep(nav_at(3.0, 0.0, math.pi), p=params(LOIT_SPEED_GAIN=1.0)).speed_m_s == pytest.approx(1.67, rel=1e-6)
    p = params(LOIT_SPEED_GAIN=1.0, WP_SPEED=1.2)
    assert keep(nav_at(3.0, 0.0, math.pi), p=p).speed_m_s == pytest.approx(1.2, rel=1e-6)


def test_holding_the_speed_is_the_gain_times_the_distance_ahead_negative_when_astern():
    """Bow (and hold heading) north: the spot 1 m ahead (boat 1 m south): 0.5 m/s; 0.4 m astern: -0.2."""
    keeper = StationKeeper()
    assert keep(nav_at(-1.0, 0.0, 0.0), keeper=keeper).speed_m_s == pytest.approx(0.5, rel=1e-6)
    assert keep(nav_at(0.4, 0.0, 0.0), keeper=keeper).speed_m_s == pytest.approx(-0.2, rel=1e-6)


def test_holding_a_spot_to_starboard_turns_the_bow_by_the_line_of_sight_angle():
    """Hold heading north, the spot 1 m east of the boat: psi_d = atan(1 / 3) = 18.4 deg."""
    keeper = StationKeeper()
    keep(nav_at(0.0, 0.0, 0.0), keeper=keeper)
    out = keep(nav_at(0.0, -1.0, 0.0), keeper=keeper)
    assert out.heading_rad == pytest.approx(math.atan(1.0 / 3.0), abs=1e-9)


def test_the_hold_heading_turns_into_a_cross_current_with_loit_hold_tc():
    """The spot held 1 m to starboard for 1 s: psi_h moves (1 - exp(-1 / 8)) of atan(1 / 3)."""
    keeper = StationKeeper()
    keep(nav_at(0.0, -1.0, 0.0, time_s=0.0), keeper=keeper)
    keep(nav_at(0.0, -1.0, 0.0, time_s=0.5), keeper=keeper)
    angle = math.atan(1.0 / 3.0)
    first = angle * (1.0 - math.exp(-0.5 / 8.0))
    assert keeper.hold_heading_rad == pytest.approx(first, rel=1e-9)


def test_station_keeping_across_the_antimeridian_heads_the_short_way():
    """Spot on 180 deg at 16.8 S, the boat 3 m west of it: head east (+90 deg) at 0.5 * 3 = 1.5 m/s,
    not 40 000 km west."""
    fiji = GeoPoint(-16.8, 180.0)
    setpoint = keep(nav_at(0.0, -3.0, math.pi / 2, target=fiji), target=fiji)
    assert setpoint.heading_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert setpoint.speed_m_s == pytest.approx(1.5, rel=1e-6)
