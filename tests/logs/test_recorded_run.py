"""A recorded closed-loop mission: its figures of merit against the truth, its figures, its tlog
alone, its replay, and the command line on it."""

import logging
import math
import shutil
import struct

import numpy as np
import pytest

from estimators.declination import decimal_year, declination_rad
from mission.geodesy import GeoPoint, bearing_rad, distance_m
from mavboat.cli import main
from mavboat.logs.recorder import RunRecorder
from mavboat.logs.run_data import load_run, run_from_tlog
from mavboat.logs.run_folder import find_run_files
from mavboat.logs.tlog_reader import iter_tlog
from mavboat.mavlink import DIALECT, mavutil
from mavboat.metrics import compute_metrics
from mavboat.plot import plot_log, plot_run
from mavboat.replay import replay_log
from sitl.hil import TRUTH_PERIOD_STEPS
from sitl.simulation import DT_S as PHYSICS_STEP_S
from tests.logs.recorded_run import sail_recorded


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """One cycle of the Lake Vicchio diamond, then home: about 110 s of simulated time."""
    return sail_recorded(tmp_path_factory.mktemp("recorded"), cycles=1)


@pytest.fixture(scope="module")
def metrics(recorded):
    return compute_metrics(load_run(recorded.folder))


def independent_cross_track(observed) -> np.ndarray:
    """Cross-track from the truth by geodesics: distance from the origin times the sine of the bearing difference.

    At the instants the simulator logs its truth (after every TRUTH_PERIOD_STEPS physics steps), as the metrics see it.
    """
    values = []
    for time_s, position, leg, following in zip(observed.time_s, observed.position, observed.leg, observed.following):
        if time_s <= 0.0 or round(time_s / PHYSICS_STEP_S) % TRUTH_PERIOD_STEPS:
            continue
        if following and leg is not None:
            track = bearing_rad(leg.origin, leg.target)
            values.append(distance_m(leg.origin, position) * math.sin(bearing_rad(leg.origin, position) - track))
    return np.array(values)


def independent_visits(observed) -> list[tuple[int, float]]:
    """(seq, closest true approach) of every leg the boat left, by geodesic distance.

    At the instants the simulator logs its truth, as the metrics see it (a leg ends while the boat
    still closes on its target, so a sample 20 ms later is centimetres nearer)."""
    visits, current, closest = [], None, math.inf
    for time_s, position, leg in zip(observed.time_s, observed.position, observed.leg):
        if time_s <= 0.0 or round(time_s / PHYSICS_STEP_S) % TRUTH_PERIOD_STEPS:
            continue
        key = None if leg is None else (leg.seq, leg.origin, leg.target)
        if key != current:
            if current is not None:
                visits.append((current[0], closest))
            current, closest = key, math.inf
        if leg is not None:
            closest = min(closest, distance_m(position, leg.target))
    return visits


def test_cross_track_figures_match_the_truth(recorded, metrics):
    expected = independent_cross_track(recorded.observed)
    assert len(expected) > 1500
    assert metrics.position_source == "truth"
    # The logged truth carries positions in 1e-7 degree steps (HIL_STATE_QUATERNION): up to 1.1 cm.
    assert metrics.cross_track_rms_m == pytest.approx(math.sqrt(np.mean(expected ** 2)), abs=0.005)
    assert metrics.cross_track_max_m == pytest.approx(np.max(np.abs(expected)), abs=0.012)


def test_waypoint_visits_and_misses_match_the_truth(recorded, metrics):
    expected = independent_visits(recorded.observed)
    assert [seq for seq, _ in expected] == [1, 2, 3, 4, 5]  # A, B, C, D, then home (the RTL item)
    assert [v.seq for v in metrics.waypoint_visits] == [seq for seq, _ in expected]
    assert [v.closest_m for v in metrics.waypoint_visits] == pytest.approx([d for _, d in expected], abs=0.01)
    assert metrics.waypoint_misses == sum(1 for _, d in expected if d > 2.0)


def test_estimator_energy_and_distance_figures_match_the_truth(recorded, metrics):
    observed = recorded.observed
    logged = [t > 0.0 and not round(t / PHYSICS_STEP_S) % TRUTH_PERIOD_STEPS for t in observed.time_s]
    error = np.array([math.remainder(e - t, 2 * math.pi)
                      for e, t, kept in zip(observed.estimated_yaw_rad, observed.yaw_rad, logged) if kept])
    assert metrics.heading_estimate_error_rms_rad == pytest.approx(math.sqrt(np.nanmean(error ** 2)), rel=1e-4)
    assert metrics.energy_j == pytest.approx(observed.energy_j[-1] - observed.energy_j[0], rel=0.01)
    # as logged: every TRUTH_PERIOD_STEPS steps, in 1e-7 degree steps (the quantisation adds ~0.4 % of length)
    track = [GeoPoint(round(p.lat_deg * 1e7) / 1e7, round(p.lon_deg * 1e7) / 1e7)
             for p, kept in zip(observed.position, logged) if kept]
    distance = sum(distance_m(a, b) for a, b in zip(track, track[1:]))
    assert metrics.distance_m == pytest.approx(distance, rel=1e-3)


def png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_the_seeds_three_figures_and_the_summary_come_from_the_run_folder(recorded, metrics, tmp_path):
    result = plot_log(recorded.folder, tmp_path / "plots")
    assert {"heading", "track", "speed", "actuators", "controller", "battery", "estimator"} <= set(result.figures)
    assert png_size(result.figures["heading"]) == (1000, 650)
    assert png_size(result.figures["track"]) == (1000, 800)
    text = result.summary_text.read_text()
    assert f"cross-track error RMS                    {metrics.cross_track_rms_m:.2f} m" in text
    assert f"waypoint misses                          {metrics.waypoint_misses} of 5" in text
    page = result.summary_html.read_text()
    assert all(f'src="{name}.png"' in page for name in ("heading", "track", "speed"))


def test_the_tlogs_alone_give_the_same_legs_visits_and_truth(recorded, metrics, tmp_path):
    files = find_run_files(recorded.folder)
    vehicle_kinds = {r.msg.get_type() for r in iter_tlog(files.tlogs[0])}
    assert "HIL_SENSOR" not in vehicle_kinds and "HIL_STATE_QUATERNION" not in vehicle_kinds  # a boat's own tlog
    from_tlog = run_from_tlog(files.tlogs + files.simulator_logs, "tlogs alone")
    from_state = load_run(recorded.folder)
    assert from_tlog.has_truth and from_tlog.problems == ()
    assert [leg.seq for leg in from_tlog.legs] == [leg.seq for leg in from_state.legs]
    # targets as the tlog carries them, in 1e-7 degree steps (home is where the estimate put the boat)
    for tlog_leg, state_leg in zip(from_tlog.legs, from_state.legs):
        assert (tlog_leg.target.lat_deg, tlog_leg.target.lon_deg) == pytest.approx(
            (state_leg.target.lat_deg, state_leg.target.lon_deg), abs=0.5e-7)
    assert [w.seq for w in from_tlog.waypoints] == [1, 2, 3, 4]
    tlog_metrics = compute_metrics(from_tlog)
    tlog_closest = [v.closest_m for v in tlog_metrics.waypoint_visits]
    state_closest = [v.closest_m for v in metrics.waypoint_visits]
    assert tlog_closest[:-1] == pytest.approx(state_closest[:-1], abs=0.05)  # truth at 25 Hz instead of 50
    # The return home ends, for the tlog, at the next 1 Hz HEARTBEAT: the boat keeping station at
    # home may come a little nearer in that second, never farther.
    assert state_closest[-1] - 0.5 <= tlog_closest[-1] <= state_closest[-1] + 0.05
    assert tlog_metrics.heading_estimate_error_rms_rad == pytest.approx(
        metrics.heading_estimate_error_rms_rad, rel=0.05)
    # the vehicle's BATTERY_STATUS at its telemetry rate, against the state log's 50 rows a second
    assert tlog_metrics.energy_j == pytest.approx(metrics.energy_j, rel=0.05)
    figures = plot_run(from_tlog, tmp_path / "tlog-plots").figures
    assert {"heading", "track", "speed", "actuators", "battery", "estimator"} <= set(figures)


def test_pymavlink_and_mavexplorers_loader_read_the_whole_tlog(recorded):
    grapher = pytest.importorskip("MAVProxy.modules.lib.grapher")
    files = find_run_files(recorded.folder)
    for log_path in files.tlogs + files.simulator_logs:
        log = mavutil.mavlink_connection(str(log_path), dialect=DIALECT)
        count = 0
        while log.recv_msg() is not None:
            count += 1
        assert count == len(list(iter_tlog(log_path))) > 2000
    (path,) = files.tlogs
    ours = list(iter_tlog(path))
    # as MAVExplorer's loadfile opens it, then its grapher evaluates ATTITUDE.yaw
    explorer = mavutil.mavlink_connection(str(path), notimestamps=False, zero_time_base=False,
                                          progress_callback=lambda percent: None)
    assert [mode for mode, _, _ in explorer.flightmode_list()][:2] == ["MANUAL", "AUTO"]
    graph = grapher.MavGraph()
    graph.add_mav(explorer)
    graph.add_field("ATTITUDE.yaw")
    graph.process([], explorer.flightmode_list())
    yaws = [r.msg.yaw for r in ours if r.msg.get_type() == "ATTITUDE"]
    assert graph.y[0] == pytest.approx(yaws)


def test_replay_reproduces_the_recorded_estimate(recorded, tmp_path):
    result = replay_log(recorded.folder, tmp_path / "replay")
    sensor_times = {r.msg.time_usec for r in iter_tlog(find_run_files(recorded.folder).simulator_logs[0],
                                                        ("HIL_SENSOR",))}
    assert result.sensor_source == "HIL_SENSOR" and result.imu_samples == len(sensor_times)
    assert result.difference_max_rad < 2e-6  # the state log keeps headings in float32
    assert result.replayed_metrics.heading_estimate_error_rms_rad == pytest.approx(
        result.recorded_metrics.heading_estimate_error_rms_rad, rel=0.01)
    replayed = load_run(tmp_path / "replay")
    assert replayed.has_truth and len(replayed.heading_estimated) == result.imu_samples


def test_replay_shows_the_effect_of_a_changed_parameter(recorded, tmp_path):
    """Without the magnetic model every heading loses the declination.

    With the course over ground off in both replays: on straight runs it would pull a heading
    that lacks the declination back toward the course (by design), so the loss would not stay whole.
    The rest changes only through the turn corrections of the attitude filter, which rotate the
    velocity over ground into body axes by the heading: a heading 4 deg off misplaces a turn's
    centripetal acceleration by 7 % of it, under a degree of heading."""
    without_course = {"EST_COG_SPEED": 0.0}
    reference = replay_log(recorded.folder, tmp_path / "reference", without_course)
    result = replay_log(recorded.folder, tmp_path / "replay", {**without_course, "COMPASS_AUTODEC": 0.0})
    difference = np.remainder(load_run(tmp_path / "reference").heading_estimated.values
                              - load_run(tmp_path / "replay").heading_estimated.values + math.pi, 2 * math.pi) - math.pi
    first_fix = next(iter_tlog(find_run_files(recorded.folder).simulator_logs[0], ("HIL_GPS",)))
    gps = first_fix.msg
    from datetime import datetime, timezone

    year = decimal_year(datetime.fromtimestamp(first_fix.unix_time_s, timezone.utc))
    declination = declination_rad(gps.lat * 1e-7, gps.lon * 1e-7, gps.alt * 1e-3, year)
    assert abs(declination) > math.radians(1.0)
    assert reference.imu_samples == result.imu_samples
    assert np.sqrt(np.mean(difference ** 2)) == pytest.approx(abs(declination), abs=1e-3)
    assert np.abs(difference) == pytest.approx(np.full(len(difference), abs(declination)), abs=math.radians(1.0))


def test_replay_of_a_truncated_simulator_log_goes_up_to_the_break_and_says_so(recorded, tmp_path, caplog):
    files = find_run_files(recorded.folder)
    cut = tmp_path / "cut"
    cut.mkdir()
    shutil.copy(files.tlogs[0], cut)
    data = files.simulator_logs[0].read_bytes()
    (cut / files.simulator_logs[0].name).write_bytes(data[:len(data) // 2 + 3])
    with caplog.at_level(logging.WARNING):
        result = replay_log(cut, tmp_path / "replay")
    assert any("truncated at byte" in p and "read" in p for p in result.problems)
    full = replay_log(recorded.folder, tmp_path / "full")
    assert 0.3 * full.imu_samples < result.imu_samples < 0.7 * full.imu_samples


def test_the_command_line_plots_and_replays_a_run(recorded, tmp_path, capsys):
    assert main(["plot", str(recorded.folder), "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "cross-track error RMS" in out and str(tmp_path / "out" / "track.png") in out
    assert main(["replay", str(recorded.folder), "-o", str(tmp_path / "replay"), "--param", "compass_autodec=0"]) == 0
    out = capsys.readouterr().out
    assert "parameter overrides: COMPASS_AUTODEC=0" in out and "replayed - recorded heading" in out


def test_the_command_line_names_a_missing_or_unreplayable_log(recorded, tmp_path, capsys):
    assert main(["plot", str(tmp_path / "nothing")]) == 2
    assert "nothing: no such file or folder" in capsys.readouterr().err
    only_state = tmp_path / "state-only"
    only_state.mkdir()
    shutil.copy(find_run_files(recorded.folder).state_logs[0], only_state)
    assert main(["replay", str(only_state)]) == 2
    assert "replay needs the run's .tlog" in capsys.readouterr().err


def test_a_failing_recorder_logs_once_and_never_raises_into_the_loop(tmp_path, caplog):
    recorder = RunRecorder(tmp_path, lambda: 0.0, {})
    with caplog.at_level(logging.ERROR):
        recorder.record(object(), 0.0)
        recorder.record(object(), 0.02)
    assert caplog.text.count("state log: recording failed") == 1
    recorder.close()
