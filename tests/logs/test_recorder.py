"""The recording side: state rows off a vehicle, the truth stream, the progress bar, the launcher's part."""

import io
import math
import socket
import time

import pytest

from mavboat.launcher import LaunchError, SitlOptions, _start_recording
from mavboat.clock import SimClock
from mavboat.logs.progress import ProgressBar
from mavboat.logs.segments import SegmentedFile
from mavboat.logs.state_columns import STATE_COLUMNS, state_row
from mavboat.logs.tlog import LINK_TRUTH, TlogWriter
from mavboat.logs.tlog_reader import iter_tlog
from mavboat.logs.truth import TruthReceiver, euler_from_quaternion
from mavboat.mavlink import mavlink
from tests.closed_loop import ClosedLoop
from tests.logs.recorded_run import truth_sample

NAMES = [c.name for c in STATE_COLUMNS]


def test_column_names_are_unique_and_every_row_has_one_value_each(tmp_path):
    assert len(set(NAMES)) == len(NAMES)
    loop = ClosedLoop(tmp_path)
    try:
        fresh = dict(zip(NAMES, state_row(loop.vehicle, 0.0, None), strict=True))
        assert math.isnan(fresh["est_yaw_rad"]) and fresh["leg_seq"] == -1 and math.isnan(fresh["truth_time_s"])
        loop.run(3.0)
        vehicle = loop.vehicle
        now = vehicle.clock.now_s()
        row = dict(zip(NAMES, state_row(vehicle, now, truth_sample(loop)), strict=True))
    finally:
        loop.close()
    assert row["time_s"] == now and row["mode"] == vehicle.mode.number
    assert row["est_yaw_rad"] == vehicle.nav.yaw_rad and row["est_lat_deg"] == vehicle.nav.lat_deg
    assert row["est_yaw_var_rad2"] == float(vehicle.estimator.attitude.angle_variances_rad2[2])
    assert row["batt_voltage_v"] == vehicle.battery.voltage_v and row["home_lat_deg"] == vehicle.home.lat_deg
    assert row["truth_yaw_rad"] == loop.sim.truth().yaw_rad
    integer_columns = [c.name for c in STATE_COLUMNS if c.dtype in ("|u1", "<i2")]
    assert all(math.isfinite(row[name]) for name in integer_columns)


def test_euler_angles_from_a_quaternion_of_known_rotation():
    roll, pitch, yaw = 0.1, -0.2, 2.8
    half = [a / 2 for a in (roll, pitch, yaw)]
    cr, sr = math.cos(half[0]), math.sin(half[0])
    cp, sp = math.cos(half[1]), math.sin(half[1])
    cy, sy = math.cos(half[2]), math.sin(half[2])
    quaternion = (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                  cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)  # ZYX composition
    assert euler_from_quaternion(*quaternion) == pytest.approx((roll, pitch, yaw))


def test_the_truth_stream_is_decoded_logged_and_relayed(tmp_path):
    relay_target = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    relay_target.bind(("127.0.0.1", 0))
    relay_target.settimeout(2.0)
    files = SegmentedFile(tmp_path, "telemetry", ".tlog")
    tlog = TlogWriter(files, lambda: 1_750_000_000.0)
    receiver = TruthReceiver(tlog, f"udpout:127.0.0.1:{relay_target.getsockname()[1]}")
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        msg = mavlink.MAVLink_hil_state_quaternion_message(
            2_500_000, [math.cos(0.5), 0.0, 0.0, math.sin(0.5)], 0.0, 0.0, 0.2, 439364450, 114654000, 0,
            30, -40, 0, 55, 55, 0, 0, -1000)
        datagram = bytes(msg.pack(mavlink.MAVLink(None, 1, 25)))
        sender.sendto(datagram, ("127.0.0.1", receiver.port))
        deadline = time.monotonic() + 2.0
        while receiver.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        truth = receiver.latest
        assert truth.time_s == 2.5 and truth.yaw_rad == pytest.approx(1.0)
        assert (truth.vel_north_m_s, truth.vel_east_m_s, truth.water_speed_m_s) == (0.3, -0.4, 0.55)
        assert relay_target.recv(65535) == datagram
    finally:
        receiver.close()
        sender.close()
        relay_target.close()
        tlog.close()
    (record,) = list(iter_tlog(files.path))
    assert record.link == LINK_TRUTH and record.msg.get_type() == "HIL_STATE_QUATERNION"


def _truth_datagram(time_usec: int) -> bytes:
    msg = mavlink.MAVLink_hil_state_quaternion_message(
        time_usec, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 439364450, 114654000, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    return bytes(msg.pack(mavlink.MAVLink(None, 1, 25)))


def test_with_the_vehicle_time_one_truth_datagram_is_read_per_frame_unless_truth_lags():
    vehicle_time = {"s": 1.0}
    receiver = TruthReceiver(None, vehicle_time_s=lambda: vehicle_time["s"])
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for time_s in (0.96, 1.0):
            sender.sendto(_truth_datagram(int(time_s * 1e6)), ("127.0.0.1", receiver.port))
        time.sleep(0.05)
        assert receiver.poll().time_s == 0.96  # up to date: the next frame's datagram waits for the next frame
        assert receiver.poll().time_s == 1.0
        vehicle_time["s"] = 5.0
        for time_s in (1.04, 1.08, 4.96):  # a backlog: truth 4 s behind the vehicle
            sender.sendto(_truth_datagram(int(time_s * 1e6)), ("127.0.0.1", receiver.port))
        time.sleep(0.05)
        assert receiver.poll().time_s == 4.96  # read on until caught up
    finally:
        receiver.close()
        sender.close()


def test_the_progress_bar_draws_on_long_logs_only():
    stream = io.StringIO()
    bar = ProgressBar("reading", stream=stream, force=True, min_total_bytes=100, min_interval_s=0.0)
    bar(0, 50)
    assert stream.getvalue() == ""
    bar(250, 1000)
    bar(1000, 1000)
    bar.finish()
    drawn = stream.getvalue()
    assert drawn.startswith("\rreading [##########------") and " 25.0% of 0.0 MB" in drawn
    assert drawn.endswith("100.0% of 0.0 MB\n")
    assert ProgressBar("x", stream=io.StringIO()).__dict__["_enabled"] is False  # not a terminal


def test_an_unwritable_log_dir_stops_the_launch_with_its_name(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    options = SitlOptions(home=None, speedup=0.0, scenario=None, outputs=(), truth=None, state_dir=tmp_path,
                          sysid=1, log_dir=blocker / "logs")
    with pytest.raises(LaunchError, match=f"--log-dir {blocker / 'logs'}: cannot write the run logs"):
        _start_recording(options, SimClock())


def test_a_bad_truth_url_stops_the_launch_with_its_name(tmp_path):
    options = SitlOptions(home=None, speedup=0.0, scenario=None, outputs=(), truth="udpout:127.0.0.1:notaport",
                          state_dir=tmp_path, sysid=1)
    with pytest.raises(LaunchError, match="--truth udpout:127.0.0.1:notaport"):
        _start_recording(options, SimClock())
    assert not (tmp_path / "logs").exists()  # a launch that fails leaves no run folder behind
