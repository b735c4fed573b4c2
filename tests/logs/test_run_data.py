"""Runs read from logs that are not mavboat's own: a tlog of another autopilot, a narrow state log."""

import math

import numpy as np
import pytest

from mission.geodesy import LocalFrame
from mavboat.logs.run_data import load_run, run_from_tlog
from mavboat.logs.segments import SegmentedFile
from mavboat.logs.state_log import ColumnSpec, StateLogWriter
from mavboat.logs.tlog import LINK_GROUND_STATION, TlogWriter
from mavboat.mavlink import mavlink
from mavboat.metrics import compute_metrics
from mavboat.plot import plot_run

HOME = (43.936445, 11.465400)


def foreign_tlog(directory):
    """Ten seconds of an ArduPilot-like boat heading east at 2 m/s, as a ground station logs it:
    HEARTBEAT, ATTITUDE, GLOBAL_POSITION_INT, SERVO_OUTPUT_RAW and SYS_STATUS at 5 Hz, nothing else."""
    clock = {"t": 0.0}
    files = SegmentedFile(directory, "flight", ".tlog")
    writer = TlogWriter(files, lambda: 1_700_000_000.0 + clock["t"])
    packer = mavlink.MAVLink(None, 1, 1)
    frame = LocalFrame(*HOME)
    gcs_beat = mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
    gcs_beat.pack(mavlink.MAVLink(None, 255, 190))
    writer.record(gcs_beat, LINK_GROUND_STATION)
    for step in range(50):
        clock["t"] = 0.2 * step
        point = frame.to_latlon(0.0, 2.0 * clock["t"])
        for msg in (
            mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                              mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 0, 4, 3),
            mavlink.MAVLink_attitude_message(int(clock["t"] * 1000), 0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0),
            mavlink.MAVLink_global_position_int_message(int(clock["t"] * 1000), round(point.lat_deg * 1e7),
                                                        round(point.lon_deg * 1e7), 0, 0, 0, 200, 0, 9000),
            mavlink.MAVLink_servo_output_raw_message(0, 0, 1600, 0, 1750, *([0] * 13)),
            mavlink.MAVLink_sys_status_message(0, 0, 0, 0, 24000, 150, 80, 0, 0, 0, 0, 0, 0, 0),
        ):
            msg.pack(packer)
            writer.record(msg, LINK_GROUND_STATION)
    writer.close()
    return files.path


def test_a_tlog_of_another_autopilot_gives_what_it_holds(tmp_path):
    run = run_from_tlog([foreign_tlog(tmp_path)], "foreign")
    assert run.problems == () and not run.has_truth and run.legs == ()
    assert run.duration_s == pytest.approx(9.8)
    assert np.allclose(run.heading_estimated.values, math.pi / 2)
    assert np.allclose(run.rudder.values, 0.2) and np.allclose(run.throttle.values, 0.5)  # 1600 us, 1750 us
    assert np.allclose(run.voltage.values, 24.0) and np.allclose(run.current.values, 1.5)
    metrics = compute_metrics(run)
    assert metrics.position_source == "estimate"
    assert metrics.distance_m == pytest.approx(2.0 * 9.8, abs=0.02)  # positions rounded to 1e-7 deg
    assert metrics.energy_j == pytest.approx(24.0 * 1.5 * 9.8)
    assert math.isnan(metrics.cross_track_rms_m) and metrics.waypoint_visits == ()
    figures = plot_run(run, tmp_path / "plots").figures
    assert set(figures) == {"heading", "track", "actuators", "battery"}
    assert "cross-track error RMS                    n/a" in (tmp_path / "plots" / "summary.txt").read_text()


def test_a_state_log_with_only_some_columns_loads_what_it_has(tmp_path):
    columns = (ColumnSpec("time_s", "<f8", "s", ""), ColumnSpec("est_yaw_rad", "<f4", "rad", ""),
               ColumnSpec("batt_voltage_v", "<f4", "V", ""))
    writer = StateLogWriter(tmp_path, columns, {})
    for step in range(100):
        writer.append((10.0 + 0.02 * step, 0.5, 25.0))
    writer.close()
    run = load_run(tmp_path)
    assert run.source == "state log" and run.duration_s == pytest.approx(2.0)
    assert run.heading_estimated.time_s[0] == 0.0 and np.allclose(run.heading_estimated.values, 0.5)
    assert run.voltage is not None and run.current is None and run.track_estimated is None and run.legs == ()
    assert compute_metrics(run).energy_j == 0.0


def test_a_tlog_of_scaled_imu_and_gps_replays_to_the_heading_it_implies(tmp_path):
    """A level boat heading east, seen through SCALED_IMU (20 Hz) and GPS_RAW_INT (5 Hz) only: the
    replayed heading is east plus the declination of the World Magnetic Model there."""
    from datetime import datetime, timezone

    from estimators.declination import decimal_year, declination_rad
    from mavboat.replay import replay_log

    start_unix_s = 1_750_000_000.0
    clock = {"t": 0.0}
    folder = tmp_path / "foreign"
    folder.mkdir()
    files = SegmentedFile(folder, "flight", ".tlog")
    writer = TlogWriter(files, lambda: start_unix_s + clock["t"])
    packer = mavlink.MAVLink(None, 1, 1)
    north_mg, down_mg = 230, 400  # the horizontal field points north, magnetic heading 90 deg: it is on port
    for step in range(400):
        clock["t"] = 0.05 * step
        messages = [mavlink.MAVLink_scaled_imu_message(int(clock["t"] * 1000), 0, 0, -1000, 0, 0, 0, 0, -north_mg,
                                                       down_mg)]
        if step % 4 == 0:
            messages.append(mavlink.MAVLink_gps_raw_int_message(int(clock["t"] * 1e6), 3, 439364450, 114654000, 0,
                                                                 80, 100, 0, 0, 12))
        for msg in messages:
            msg.pack(packer)
            writer.record(msg, LINK_GROUND_STATION)
    writer.close()
    result = replay_log(folder, tmp_path / "replay")
    assert result.sensor_source == "SCALED_IMU" and result.imu_samples == 400 and result.gps_fixes == 100
    declination = declination_rad(HOME[0], HOME[1], 0.0,
                                  decimal_year(datetime.fromtimestamp(start_unix_s, timezone.utc)))
    final_heading = result.replayed.heading_estimated.values[-1]
    assert final_heading == pytest.approx(math.pi / 2 + declination, abs=math.radians(0.5))
