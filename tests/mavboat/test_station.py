"""Station keeping: drift inside the radius, return beyond it, with hysteresis at the edge."""

import math

from mission.geodesy import LocalFrame
from mavboat.navigation.station import DRIFT, StationKeeper
from mavboat.params import ParamRegistry
from mavboat.navigation import station
from mavboat.mission_runner import PARAMS as MISSION_PARAMS
from mavboat.state import NavState

TARGET = (43.936445, 11.465400)


def nav_at(north_m, east_m, yaw_rad=0.0):
    point = LocalFrame(*TARGET).to_latlon(north_m, east_m)
    return NavState(0.0, point.lat_deg, point.lon_deg, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, yaw_rad, (0.0, 0.0, 0.0), True, True)


def params():
    return ParamRegistry((*station.PARAMS, *MISSION_PARAMS))


def test_drifts_inside_returns_beyond_and_keeps_returning_until_half_the_radius():
    keeper, p = StationKeeper(), params()
    radius = p["LOIT_RADIUS"]
    assert keeper.setpoint(*TARGET, nav_at(0.9 * radius, 0.0), p) == DRIFT
    back = keeper.setpoint(*TARGET, nav_at(1.2 * radius, 0.0, yaw_rad=math.pi), p)
    assert back.heading_rad is not None and abs(abs(back.heading_rad) - math.pi) < 1e-6  # due south, home
    assert back.speed_m_s > 0
    # GPS noise puts it back just inside the radius: it keeps coming, it does not toggle
    assert keeper.setpoint(*TARGET, nav_at(0.9 * radius, 0.0, yaw_rad=math.pi), p) != DRIFT
    assert keeper.setpoint(*TARGET, nav_at(0.4 * radius, 0.0, yaw_rad=math.pi), p) == DRIFT
    assert keeper.setpoint(*TARGET, nav_at(0.9 * radius, 0.0, yaw_rad=math.pi), p) == DRIFT


def test_return_speed_grows_with_distance_and_is_capped():
    keeper, p = StationKeeper(), params()
    near = keeper.setpoint(*TARGET, nav_at(3.0, 0.0, yaw_rad=math.pi), p).speed_m_s
    far = keeper.setpoint(*TARGET, nav_at(100.0, 0.0, yaw_rad=math.pi), p).speed_m_s
    assert 0 < near < far == p["WP_SPEED"]
