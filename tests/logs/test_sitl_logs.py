"""``mavboat sitl`` records its run: a folder under --log-dir with the vehicle's tlog (ground-station
traffic) and state log, and the simulator's log (HIL traffic and truth), all in simulated time from
one instant; the user's --truth gets the stream; ``mavboat plot`` on the log dir draws the run with
its truth. Everything on 127.0.0.1."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mission import lake_vicchio
from mission.builders import cycle_mission
from mavboat.cli import main
from mavboat.logs.run_data import load_run
from mavboat.logs.run_folder import find_run_files, run_folders
from mavboat.logs.tlog import LINK_GROUND_STATION, LINK_SENT
from sitl.tlog import LINK_HIL, LINK_TRUTH, LINK_VEHICLE
from mavboat.logs.tlog_reader import iter_tlog
from mavboat.mavlink import DIALECT, mavlink, mavutil
from mavboat.metrics import compute_metrics

pytestmark = pytest.mark.e2e
ROOT = Path(__file__).resolve().parents[2]
WALL_LIMIT_S = 90.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def fly_one_cycle(gcs) -> None:
    """As a ground station would: no GCS failsafe (sim time races at speed-up 0), upload, arm, AUTO, wait."""
    mav = gcs.mav
    assert gcs.wait_heartbeat(timeout=30) is not None
    mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    mav.param_set_send(1, 1, b"FS_GCS_ENABLE", 0, mavlink.MAV_PARAM_TYPE_INT8)
    assert gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=5) is not None
    mission = cycle_mission(lake_vicchio.HOME, (lake_vicchio.POINT_A, lake_vicchio.POINT_B, lake_vicchio.POINT_C,
                                                lake_vicchio.POINT_D), 1, 5.0, 2.0)
    mav.mission_count_send(1, 1, len(mission.items), 0)
    while True:
        request = gcs.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True,
                                 timeout=5)
        assert request is not None
        if request.get_type() == "MISSION_ACK":
            assert request.type == mavlink.MAV_MISSION_ACCEPTED
            break
        item = mission.items[request.seq]
        mav.mission_item_int_send(1, 1, item.seq, item.frame, item.command, 0, 1, item.param1, item.param2,
                                  item.param3, item.param4, item.x, item.y, item.z, 0)
    deadline = time.monotonic() + 30
    while True:
        assert time.monotonic() < deadline, "the boat never armed"
        mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=1)
        if ack is not None and ack.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and ack.result == 0:
            break
        time.sleep(0.3)
    mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 10,
                          0, 0, 0, 0, 0)
    seen_auto = False
    deadline = time.monotonic() + WALL_LIMIT_S
    while time.monotonic() < deadline:
        beat = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if beat is None or beat.get_srcComponent() != 1:
            continue
        if beat.custom_mode == 10:
            seen_auto = True
        elif seen_auto:
            return
    raise AssertionError("the mission did not end in time")


def test_sitl_records_a_run_that_plots_with_its_truth(tmp_path, capsys):
    truth_listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    truth_listener.bind(("127.0.0.1", 0))  # held from here on, so the ground-station port cannot be the same
    truth_listener.setblocking(False)
    truth_port = truth_listener.getsockname()[1]
    gcs_port = free_udp_port()
    while gcs_port == truth_port:
        gcs_port = free_udp_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255, source_component=190,
                                     dialect=DIALECT)
    stderr = open(tmp_path / "sitl.stderr", "wb")
    proc = subprocess.Popen(
        [sys.executable, "-m", "mavboat", "sitl", "--speedup", "0", "--out", f"udpout:127.0.0.1:{gcs_port}",
         "--truth", f"udpout:127.0.0.1:{truth_port}", "--state-dir", str(tmp_path / "state"),
         "--log-dir", str(tmp_path / "logs")],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr, cwd=ROOT, start_new_session=True)
    wall_start = time.monotonic()
    try:
        try:
            fly_one_cycle(gcs)
        except AssertionError as failure:
            raise AssertionError(f"{failure}; mavboat sitl said: {(tmp_path / 'sitl.stderr').read_text()}") from None
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        stderr.close()
        gcs.close()
    wall_s = time.monotonic() - wall_start
    relayed = []
    while True:
        try:
            relayed.append(truth_listener.recv(65535))
        except BlockingIOError:
            break
    truth_listener.close()

    assert proc.returncode == 0, (tmp_path / "sitl.stderr").read_text()
    assert not (tmp_path / "state" / "logs").exists()
    (folder,) = run_folders(tmp_path / "logs")
    assert f"logs in {folder}" in (tmp_path / "sitl.stderr").read_text()
    files = find_run_files(tmp_path / "logs")
    assert files.folder == folder and (folder / "run.json").is_file()

    anchor_unix_s = json.loads((folder / "run.json").read_text())["tlog_anchor_unix_s"]
    records = list(iter_tlog(files.tlogs[0]))
    kinds = {(r.link, r.msg.get_type()) for r in records}
    assert {(LINK_SENT, "ATTITUDE"), (LINK_GROUND_STATION, "MISSION_ITEM_INT"), (LINK_GROUND_STATION, "HEARTBEAT")
            } <= kinds
    assert not {kind for _, kind in kinds} & {"HIL_SENSOR", "HIL_ACTUATOR_CONTROLS", "HIL_STATE_QUATERNION"}
    attitude = [r for r in records if r.msg.get_type() == "ATTITUDE"]
    assert all(abs(r.unix_time_s - anchor_unix_s - r.msg.time_boot_ms * 1e-3) < 0.03 for r in attitude)

    (simulator_log,) = files.simulator_logs
    world = list(iter_tlog(simulator_log))
    assert {(LINK_HIL, "HIL_SENSOR"), (LINK_VEHICLE, "HIL_ACTUATOR_CONTROLS"), (LINK_TRUTH, "HIL_STATE_QUATERNION")
            } <= {(r.link, r.msg.get_type()) for r in world}
    stamped = [r for r in world if r.msg.get_type() in ("HIL_SENSOR", "HIL_STATE_QUATERNION")]
    assert all(abs(r.unix_time_s - anchor_unix_s - r.msg.time_usec * 1e-6) < 1e-5 for r in stamped)  # one clock
    sensor_usec = [r.msg.time_usec for r in world if r.msg.get_type() == "HIL_SENSOR"]
    sim_span_s = (sensor_usec[-1] - sensor_usec[0]) * 1e-6
    log_span_s = records[-1].unix_time_s - records[0].unix_time_s
    assert sim_span_s > 90.0 > wall_s  # faster than real time...
    assert log_span_s == pytest.approx(sim_span_s, abs=0.5)  # ...and the tlog's clock is simulated time

    assert any(mavlink.MAVLink(None).parse_buffer(d)[0].get_type() == "HIL_STATE_QUATERNION" for d in relayed[:3])

    run = load_run(folder)
    assert run.has_truth and len(run.track_true) > 2000
    metrics = compute_metrics(run)
    assert [visit.seq for visit in metrics.waypoint_visits] == [1, 2, 3, 4, 5]
    assert main(["plot", str(tmp_path / "logs")]) == 0
    assert {p.name for p in (folder / "plots").iterdir()} >= {"heading.png", "track.png", "speed.png", "summary.html"}
    assert "waypoint misses" in capsys.readouterr().out
