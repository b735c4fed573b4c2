"""The vehicle's MAVLink face, in process: identity, commands, modes, pilot input, streams, params."""

import math
import os

import pytest

from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from tests.mavboat.harness import Bench


@pytest.fixture
def bench(tmp_path):
    b = Bench(tmp_path)
    yield b
    b.close()


def test_heartbeat_says_surface_boat_ardupilot_dialect_in_manual(bench):
    bench.run(1.0)
    hb = bench.receive("HEARTBEAT")
    assert hb.type == mavlink.MAV_TYPE_SURFACE_BOAT
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == ModeNumber.MANUAL
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.get_header().mlen and bench.gcs.WIRE_PROTOCOL_VERSION == "2.0"


def test_unknown_command_is_answered_unsupported_to_the_requester(bench):
    bench.command(31999)
    ack = bench.receive("COMMAND_ACK")
    assert ack.command == 31999 and ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    assert (ack.target_system, ack.target_component) == (255, 190)


def test_arming_is_refused_with_a_reason_without_gps(tmp_path):
    bench = Bench(tmp_path, gps=False)
    try:
        bench.run(1.0)
        bench.drain()
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        ack = bench.receive("COMMAND_ACK")
        assert ack.result == mavlink.MAV_RESULT_FAILED
        text = bench.receive("STATUSTEXT")
        assert "GPS" in text.text
        assert not bench.vehicle.state.armed
    finally:
        bench.close()


def test_arm_then_heartbeat_shows_armed_at_once(bench):
    bench.run(2.0)
    bench.drain()
    bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    hb = bench.receive("HEARTBEAT")  # sent at once, without any more sim time
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_do_set_mode_and_set_mode_message_switch_modes(bench):
    bench.run(1.0)
    bench.drain()
    bench.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ModeNumber.HOLD)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    assert bench.receive("HEARTBEAT").custom_mode == ModeNumber.HOLD
    bench.send(mavlink.MAVLink_set_mode_message(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, ModeNumber.MANUAL))
    ack = bench.receive("COMMAND_ACK")
    assert ack.command == mavlink.MAVLINK_MSG_ID_SET_MODE and ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert bench.vehicle.state.mode.number == ModeNumber.MANUAL
    bench.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 99)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED


def test_nan_params_mean_not_given(bench):
    bench.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ModeNumber.HOLD, math.nan, math.nan, math.nan, math.nan, math.nan)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED


def test_manual_control_drives_outputs_only_when_armed(bench):
    bench.run(2.0)
    bench.send(mavlink.MAVLink_manual_control_message(1, 0, 500, 600, 0, 0))
    bench.run(0.1)
    assert bench.vehicle.state.actuators.throttle == 0.0  # disarmed: safe
    bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    bench.send(mavlink.MAVLink_manual_control_message(1, 0, -500, 600, 0, 0))
    bench.run(0.1)
    assert bench.vehicle.state.actuators.rudder == pytest.approx(-0.5)
    assert bench.vehicle.state.actuators.throttle == pytest.approx(0.6)
    command, armed = bench.backend.written[-1]
    assert armed and command.throttle == pytest.approx(0.6)
    bench.command(mavlink.MAV_CMD_DO_SET_MODE, 1, ModeNumber.HOLD)
    bench.run(0.1)
    assert (bench.vehicle.state.actuators.rudder, bench.vehicle.state.actuators.throttle) == (0.0, 0.0)


def test_stick_input_expires_after_rc_override_time(bench):
    bench.run(2.0)
    bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    bench.send(mavlink.MAVLink_manual_control_message(1, 0, 0, 800, 0, 0))
    bench.run(2.9)
    assert bench.vehicle.state.actuators.throttle == pytest.approx(0.8)
    bench.run(0.3)
    assert bench.vehicle.state.actuators.throttle == 0.0


def test_rc_override_reads_channels_like_rover(bench):
    bench.run(2.0)
    bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    bench.send(mavlink.MAVLink_rc_channels_override_message(1, 1, 2000, 65535, 1750, 65535, 65535, 65535, 65535, 65535))
    bench.run(0.1)
    assert bench.vehicle.state.actuators.rudder == pytest.approx(1.0)
    assert bench.vehicle.state.actuators.throttle == pytest.approx(0.5)
    bench.send(mavlink.MAVLink_rc_channels_override_message(1, 1, 1500, 65535, 1200, 65535, 65535, 65535, 65535, 65535))
    bench.run(0.1)
    assert bench.vehicle.state.actuators.throttle == 0.0  # lower half of a centre stick: a forward-only ESC stops


def test_rc_receiver_drives_manual(tmp_path):
    bench = Bench(tmp_path, rc=True)
    try:
        bench.run(2.0)
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        bench.rc_channels[0] = 1250
        bench.rc_channels[2] = 1900
        bench.run(0.3)
        assert bench.vehicle.state.actuators.rudder == pytest.approx(-0.5)
        assert bench.vehicle.state.actuators.throttle == pytest.approx(0.8)
    finally:
        bench.close()


def test_set_message_interval_and_disable(bench):
    bench.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 50_000)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    bench.drain()
    bench.run(2.0)
    count = sum(1 for m in bench.drain() if m.get_type() == "ATTITUDE")
    assert 38 <= count <= 42  # 20 Hz for 2 s
    bench.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, -1)
    bench.drain()
    bench.run(1.0)
    assert not [m for m in bench.drain() if m.get_type() == "ATTITUDE"]


def test_request_data_stream_sets_group_rates(bench):
    bench.send(mavlink.MAVLink_request_data_stream_message(1, 1, mavlink.MAV_DATA_STREAM_POSITION, 10, 1))
    bench.drain()
    bench.run(2.0)
    count = sum(1 for m in bench.drain() if m.get_type() == "GLOBAL_POSITION_INT")
    assert 18 <= count <= 22


def test_autopilot_version_advertises_mission_int_and_c_cast(bench):
    bench.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    version = bench.receive("AUTOPILOT_VERSION")
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED


def test_home_set_at_first_fix_and_sent_on_request(bench):
    bench.run(1.0)
    bench.drain()
    bench.command(mavlink.MAV_CMD_GET_HOME_POSITION)
    home = bench.receive("HOME_POSITION")
    assert home.latitude == round(43.936445 * 1e7)


def test_sys_status_reports_healthy_sensors_and_battery(bench):
    bench.run(2.0)
    status = bench.receive("SYS_STATUS")
    needed = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
              | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
    assert status.onboard_control_sensors_present & needed == needed
    bench.run(1.0)
    status = bench.receive("SYS_STATUS")
    assert status.onboard_control_sensors_health & needed == needed
    assert status.voltage_battery == 24000


def test_param_list_read_set_and_refusal(bench):
    bench.send(mavlink.MAVLink_param_request_list_message(1, 1))
    bench.run(0.5)
    values = [m for m in bench.drain() if m.get_type() == "PARAM_VALUE"]
    names = {v.param_id for v in values}
    assert len(names) == len(bench.vehicle.params) == values[0].param_count
    assert sorted(v.param_index for v in values) == list(range(len(values)))
    bench.send(mavlink.MAVLink_param_set_message(1, 1, b"RC_OVERRIDE_TIME", 5.0, mavlink.MAV_PARAM_TYPE_REAL32))
    echo = bench.receive("PARAM_VALUE")
    assert echo.param_id == "RC_OVERRIDE_TIME" and echo.param_value == 5.0
    # MAVProxy sends INT params typed REAL32: decoded with the stored type
    bench.send(mavlink.MAVLink_param_set_message(1, 1, b"SYSID_MYGCS", 250.0, mavlink.MAV_PARAM_TYPE_REAL32))
    echo = bench.receive("PARAM_VALUE")
    assert echo.param_value == 250.0 and echo.param_type == mavlink.MAV_PARAM_TYPE_INT16
    bench.send(mavlink.MAVLink_param_set_message(1, 1, b"RC_OVERRIDE_TIME", 500.0, mavlink.MAV_PARAM_TYPE_REAL32))
    echo = bench.receive("PARAM_VALUE")
    assert echo.param_value == 5.0
    assert "out of range" in bench.receive("STATUSTEXT").text
    bench.send(mavlink.MAVLink_param_request_read_message(1, 1, b"", bench.vehicle.params.index_of("SYSID_MYGCS")))
    assert bench.receive("PARAM_VALUE").param_id == "SYSID_MYGCS"


def test_parameters_survive_a_restart(tmp_path):
    bench = Bench(tmp_path)
    bench.send(mavlink.MAVLink_param_set_message(1, 1, b"RC_OVERRIDE_TIME", 7.0, mavlink.MAV_PARAM_TYPE_REAL32))
    bench.close()
    again = Bench(tmp_path)
    try:
        assert again.vehicle.params["RC_OVERRIDE_TIME"] == 7.0
    finally:
        again.close()


def test_ftp_is_refused_at_once(bench):
    payload = [0] * 251
    payload[3] = 4  # OpenFileRO
    bench.send(mavlink.MAVLink_file_transfer_protocol_message(0, 1, 1, payload))
    reply = bench.receive("FILE_TRANSFER_PROTOCOL")
    assert reply.payload[3] == 129 and reply.payload[5] == 4


def test_garbage_on_the_link_is_survived(bench):
    sock = bench.gcs.port
    rng = __import__("random").Random(7)
    for _ in range(300):
        sock.sendto(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))), bench.gcs.destination_addr)
    # valid MAVLink 2 frames with corrupted payload bytes
    for _ in range(100):
        frame = bytearray(mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(bench.gcs.mav))
        frame[rng.randrange(len(frame))] ^= 0xFF
        sock.sendto(bytes(frame), bench.gcs.destination_addr)
    bench.pump()
    bench.run(0.2)
    bench.command(31999)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_UNSUPPORTED
    assert bench.router.endpoints[0].stats.bad > 0


@pytest.mark.parametrize("lat_deg", [90.0, -90.0])
def test_a_home_or_a_target_at_a_pole_is_denied_and_the_boat_keeps_its_home(bench, lat_deg):
    bench.run(1.0)
    home = bench.vehicle.state.home
    bench.command(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat_deg, 10.0, 0)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED
    bench.command(mavlink.MAV_CMD_DO_REPOSITION, -1, mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, 0, lat_deg, 10.0, 0)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED
    bench.run(0.5)
    assert bench.vehicle.state.home == home
