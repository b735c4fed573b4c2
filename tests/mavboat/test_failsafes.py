"""Each failsafe in the closed loop, with its action and its timing from telemetry and truth."""

import math

import pytest

from mission.files import load_mission_file
from mission.geodesy import GeoPoint, distance_m
from mission.items import Mission, MissionItem, MissionType
from mavboat.failsafe import Failsafe
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from sitl.scenario import parse_scenario
from mavboat.closed_loop import ClosedLoop
from tests.mavboat.test_mission_sail import EXAMPLE


def start_mission(loop: ClosedLoop) -> None:
    loop.vehicle.mission_service.replace(load_mission_file(EXAMPLE).mission)
    loop.wait_ready()
    loop.arm()
    assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None


def mode_change_time(loop: ClosedLoop, mode: ModeNumber, limit_s: float) -> float | None:
    start = loop.sim.time_s
    loop.run(limit_s, until=lambda l: l.vehicle.state.mode.number == mode)
    return loop.sim.time_s - start if loop.vehicle.state.mode.number == mode else None


def test_gcs_link_loss_sends_the_boat_home_within_the_timeout_and_does_not_resume(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        start_mission(loop)
        for _ in range(20):  # a ground station heard once a second for 20 s
            loop.gcs_heartbeat()
            loop.run(1.0)
        lost_at = loop.sim.time_s - 1.0  # time of the last heartbeat
        elapsed = mode_change_time(loop, ModeNumber.RTL, 10.0)
        assert elapsed is not None
        timeout = loop.vehicle.params["FS_GCS_TIMEOUT"]
        delay = loop.sim.time_s - lost_at
        assert timeout < delay <= timeout + 1.0
        assert loop.vehicle.failsafes.active
        assert any("GCS Failsafe: RTL" in t for t in loop.texts())
        loop.gcs_heartbeat()  # the link comes back
        loop.run(1.0)
        assert not loop.vehicle.failsafes.active
        assert loop.vehicle.state.mode.number == ModeNumber.RTL  # still going home, not back to the mission
        loop.run(120.0, until=lambda l: l.vehicle.state.mode.arrived)
        truth = loop.sim.truth()
        home = loop.vehicle.state.home
        assert distance_m(GeoPoint(truth.lat_deg, truth.lon_deg), GeoPoint(home.lat_deg, home.lon_deg)) < 5.0
    finally:
        loop.close()


def test_no_link_failsafe_before_any_ground_station_was_heard(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        start_mission(loop)
        loop.run(30.0)
        assert loop.vehicle.state.mode.number == ModeNumber.AUTO
    finally:
        loop.close()


def test_gps_loss_stops_the_motor_within_one_second(tmp_path):
    scenario = parse_scenario({"gps": {"lost_from_s": 30.0}})
    loop = ClosedLoop(tmp_path, scenario=scenario)
    try:
        start_mission(loop)
        loop.run(30.0 - loop.sim.time_s)
        assert loop.vehicle.state.actuators.throttle > 0.1
        loop.run(1.0, until=lambda l: l.vehicle.state.actuators.throttle == 0.0)
        assert loop.vehicle.state.actuators.throttle == 0.0
        assert loop.sim.time_s - 30.0 <= 1.0
        loop.run(0.5)
        assert loop.vehicle.state.mode.number == ModeNumber.HOLD
        assert Failsafe.GPS in loop.vehicle.failsafes.active
        assert any("GPS Failsafe: HOLD" in t for t in loop.texts())
    finally:
        loop.close()


def test_draining_the_battery_brings_the_boat_home_then_holds_at_critical(tmp_path):
    # a small pack, nearly flat: under way it sags below BATT_LOW_VOLT
    scenario = parse_scenario({"battery": {"initial_charge": 0.04, "capacity_mah": 200.0}})
    loop = ClosedLoop(tmp_path, scenario=scenario)
    try:
        start_mission(loop)
        elapsed = mode_change_time(loop, ModeNumber.RTL, 120.0)
        assert elapsed is not None, loop.vehicle.state.battery
        assert Failsafe.BATTERY_LOW in loop.vehicle.failsafes.active
        assert loop.vehicle.state.battery.voltage_v < loop.vehicle.params["BATT_LOW_VOLT"] + 0.5
        assert any("Battery low Failsafe: RTL" in t for t in loop.texts())
        # the pack is now below a critical threshold set just under its voltage: HOLD where it is
        loop.vehicle.params.set("BATT_CRT_VOLT", loop.vehicle.state.battery.voltage_v + 0.2)
        held = mode_change_time(loop, ModeNumber.HOLD, 30.0)
        assert held is not None and Failsafe.BATTERY_CRITICAL in loop.vehicle.failsafes.active
        assert held >= loop.vehicle.params["BATT_LOW_TIMER"]  # a sustained reading, not one sag
    finally:
        loop.close()


def fence_square(half_m: float) -> Mission:
    """A square inclusion fence of side 2 * half_m around the seed's Home."""
    lat0, lon0 = 43.936445, 11.465400
    dlat = half_m / 111_130.0
    dlon = half_m / (111_130.0 * math.cos(math.radians(lat0)))
    corners = [(lat0 + dlat, lon0 - dlon), (lat0 + dlat, lon0 + dlon), (lat0 - dlat, lon0 + dlon), (lat0 - dlat, lon0 - dlon)]
    return Mission(tuple(
        MissionItem(seq=i, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    param1=4, x=round(lat * 1e7), y=round(lon * 1e7), mission_type=MissionType.FENCE)
        for i, (lat, lon) in enumerate(corners)), MissionType.FENCE)


def test_auto_with_a_waypoint_outside_the_fence_is_refused(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        loop.vehicle.mission_service.replace(load_mission_file(EXAMPLE).mission)
        loop.vehicle.mission_service.replace(fence_square(10.0))
        loop.wait_ready()
        loop.arm()
        refusal = loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test")
        assert refusal is not None and "outside the fence" in refusal
    finally:
        loop.close()


def test_fence_breach_sends_the_boat_home(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        start_mission(loop)
        loop.run(3.0)
        loop.vehicle.params.set("FENCE_RADIUS", 12.0)  # the mission's far corner is ~30 m out
        elapsed = mode_change_time(loop, ModeNumber.RTL, 120.0)
        assert elapsed is not None
        assert Failsafe.FENCE in loop.vehicle.failsafes.active
        truth = loop.sim.truth()
        home = loop.vehicle.state.home
        out = distance_m(GeoPoint(truth.lat_deg, truth.lon_deg), GeoPoint(home.lat_deg, home.lon_deg))
        assert 12.0 < out < 12.0 + loop.vehicle.params["FENCE_MARGIN"] + 4.0
        assert any("Fence Failsafe: RTL" in t for t in loop.texts())
    finally:
        loop.close()


def test_weed_in_the_propeller_holds_the_boat(tmp_path):
    # fouled half-way along the second leg, in a steady run (not while accelerating out of a hold)
    scenario = parse_scenario({"propeller": {"fouled_from_s": 30.0, "fouled_thrust": 0.0}})
    loop = ClosedLoop(tmp_path, scenario=scenario)
    try:
        start_mission(loop)
        held = mode_change_time(loop, ModeNumber.HOLD, 60.0)
        assert held is not None and Failsafe.STUCK in loop.vehicle.failsafes.active
        assert loop.sim.time_s > 30.0 + loop.vehicle.params["FS_STUCK_TIME"]
        assert any("Stuck Failsafe: HOLD" in t for t in loop.texts())
    finally:
        loop.close()


def test_rc_loss_in_manual_sends_the_boat_home(tmp_path):
    scenario = parse_scenario({"rc": {"lost_after_s": 15.0}})
    loop = ClosedLoop(tmp_path, scenario=scenario)
    try:
        loop.wait_ready()
        loop.arm()
        assert loop.vehicle.state.mode.number == ModeNumber.MANUAL
        elapsed = mode_change_time(loop, ModeNumber.RTL, 30.0)
        assert elapsed is not None
        assert 15.0 + loop.vehicle.params["FS_TIMEOUT"] < loop.sim.time_s <= 15.0 + loop.vehicle.params["FS_TIMEOUT"] + 1.0
    finally:
        loop.close()
