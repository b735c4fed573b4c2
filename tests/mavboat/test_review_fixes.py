"""Behaviour a review asked for: safe without a position, no wind-up while disarmed, run-time speed changes."""

import math

from mission.files import load_mission_file
from mavboat.hal.sitl import battery_from_status
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from sitl.scenario import parse_scenario
from tests.closed_loop import ClosedLoop
from tests.mavboat.harness import Bench
from tests.mavboat.test_mission_sail import EXAMPLE


def test_rtl_without_a_position_drifts_even_with_the_gps_failsafe_off(tmp_path):
    loop = ClosedLoop(tmp_path, scenario=parse_scenario({"gps": {"lost_from_s": 25.0}}), params={"FS_GPS_ENABLE": 0})
    try:
        loop.wait_ready()
        loop.arm()
        loop.vehicle.pilot._manual, loop.vehicle.pilot._manual_time_s = (0.0, 0.8), loop.sim.time_s
        loop.run(10.0)
        assert loop.vehicle.set_mode(ModeNumber.RTL, "test") is None
        loop.run(25.0 - loop.sim.time_s + 3.0)
        assert loop.vehicle.mode.number == ModeNumber.RTL  # no failsafe took it out
        assert loop.vehicle.actuators.throttle == 0.0 and loop.vehicle.actuators.rudder == 0.0
    finally:
        loop.close()


def test_controllers_do_not_wind_up_while_disarmed(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        loop.wait_ready()
        assert loop.vehicle.set_mode(ModeNumber.GUIDED, "test") is None  # QGC's start-mission path
        target = loop.vehicle.nav
        loop.vehicle.guided_go_to(target.lat_deg + 0.0003, target.lon_deg + 0.00002, None)
        loop.run(20.0)
        assert loop.vehicle.heading_controller._pid._integral == 0.0
        assert loop.vehicle.speed_controller._pid._integral == 0.0
    finally:
        loop.close()


def test_change_speed_in_auto_changes_the_leg_and_not_the_saved_parameters(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        loop.vehicle.mission_service.replace(load_mission_file(EXAMPLE).mission)
        loop.wait_ready()
        loop.arm()
        loop.vehicle.set_mode(ModeNumber.AUTO, "test")
        loop.run(2.0)
        assert loop.vehicle.change_speed(0.8) is None
        loop.run(1.0)
        assert loop.vehicle.missions.last.leg.speed_m_s == 0.8
        assert loop.vehicle.params["WP_SPEED"] == loop.vehicle.params.spec("WP_SPEED").coerce(1.67)
    finally:
        loop.close()


def test_an_unknown_battery_voltage_is_not_zero_volts():
    msg = mavlink.MAVLink_battery_status_message(0, 0, 0, 32767, [65535] * 10, 120, 50, -1, 80)
    state = battery_from_status(msg, 1.0)
    assert math.isnan(state.voltage_v) and state.remaining == 0.8


def test_arm_without_param1_is_denied_not_a_disarm(tmp_path):
    bench = Bench(tmp_path)
    try:
        bench.run(2.0)
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, math.nan)
        assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED
        assert bench.vehicle.armed
    finally:
        bench.close()
