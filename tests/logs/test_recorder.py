"""The recording side: state rows off a vehicle, the simulator's log, the progress bar, the launcher's part."""

import io
import math

import pytest

from mavboat.launcher import LaunchError, SitlOptions, _start_recording
from mavboat.clock import SimClock
from mavboat.logs.progress import ProgressBar
from mavboat.logs.state_columns import STATE_COLUMNS, state_row
from mavboat.logs.truth import euler_from_quaternion
from mavboat.closed_loop import ClosedLoop

NAMES = [c.name for c in STATE_COLUMNS]


def test_column_names_are_unique_and_every_row_has_one_value_each(tmp_path):
    assert len(set(NAMES)) == len(NAMES)
    loop = ClosedLoop(tmp_path)
    try:
        fresh = dict(zip(NAMES, state_row(loop.vehicle, 0.0), strict=True))
        assert math.isnan(fresh["est_yaw_rad"]) and fresh["leg_seq"] == -1 and math.isnan(fresh["batt_voltage_v"])
        loop.run(3.0)
        vehicle = loop.vehicle
        now = vehicle.clock.now_s()
        row = dict(zip(NAMES, state_row(vehicle, now), strict=True))
    finally:
        loop.close()
    assert row["time_s"] == now and row["mode"] == vehicle.state.mode.number
    assert row["est_yaw_rad"] == vehicle.state.nav.yaw_rad and row["est_lat_deg"] == vehicle.state.nav.lat_deg
    assert row["est_yaw_var_rad2"] == float(vehicle.algorithms.estimator.attitude.angle_variances_rad2[2])
    assert row["batt_voltage_v"] == vehicle.state.battery.voltage_v and row["home_lat_deg"] == vehicle.state.home.lat_deg
    assert not any(name.startswith("truth_") for name in NAMES)  # the vehicle never sees the truth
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
