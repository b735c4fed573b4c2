"""``mavboat sitl`` as a process: it stops cleanly, refuses bad options in one line, survives garbage.

The boat runs at speed-up 2; every process a test starts is stopped in ``finally``.
Garbage goes to a ``udpin`` ground-station port, from a socket of its own, beside a real client.
"""

from __future__ import annotations

import math
import random
import signal
import socket
import subprocess
import time
from collections.abc import Iterable
from pathlib import Path

import pytest

from mavboat.mavlink import mavlink
from tests.e2e import fuzz
from tests.e2e.boat import Boat, GcsClient, free_udp_port, is_alive, run_mavboat

pytestmark = pytest.mark.e2e

SPEEDUP = 2.0
FUZZ_SEED = 20240611
SEND_PAUSE_EVERY = 50
"""Datagrams between short pauses, so the vehicle's socket buffer is not simply overrun."""
RECOVERY_TIMEOUT_S = 10.0
"""Wall time a client gets to see a HEARTBEAT, SYS_STATUS and its COMMAND_ACK after the garbage."""
COMMANDS_UNDER_FUZZ = (
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_CMD_GET_HOME_POSITION,
    mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAV_CMD_MISSION_START, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    mavlink.MAV_CMD_DO_REPOSITION, mavlink.MAV_CMD_DO_CHANGE_SPEED, mavlink.MAV_CMD_DO_SET_SERVO,
    mavlink.MAV_CMD_DO_AUX_FUNCTION, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
)
"""Commands the boat answers, fed absurd parameters. DO_SET_HOME and SET_MESSAGE_INTERVAL are left
to tests of their own below: each has a known vehicle fault that would end this one early."""


# ---------------------------------------------------------------------------- helpers
def one_error_line(result: subprocess.CompletedProcess) -> str:
    """Check the CLI contract for a bad option (status 2, one line, no traceback); return the line."""
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("mavboat: error: "), lines[0]
    assert result.stdout == ""
    return lines[0]


def sitl_args(tmp_path: Path, *extra: str) -> list[str]:
    """``sitl`` with a private state dir and a loopback output, then ``extra``."""
    return ["sitl", "--state-dir", str(tmp_path / "state"), "--out", f"udpout:127.0.0.1:{free_udp_port()}", *extra]


def cmdline(pid: int) -> str:
    """The command line of process ``pid``, space-separated."""
    with open(f"/proc/{pid}/cmdline", "rb") as handle:
        return handle.read().replace(b"\0", b" ").decode()


def listening_boat(tmp_path: Path) -> tuple[Boat, int]:
    """A boat whose only ground-station port is ``udpin:127.0.0.1:PORT``, running; (boat, PORT)."""
    port = free_udp_port()
    boat = Boat(tmp_path, speedup=SPEEDUP, outputs=(f"udpin:127.0.0.1:{port}",))
    boat.truth.wait_for(lambda s: s.time_s >= 1.0, 20.0, "1 s of simulation")
    return boat, port


def send_all(port: int, datagrams: Iterable[bytes]) -> int:
    """Send every datagram to 127.0.0.1:``port`` from a socket of its own; return how many."""
    count = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for data in datagrams:
            sock.sendto(data, ("127.0.0.1", port))
            count += 1
            if count % SEND_PAUSE_EVERY == 0:
                time.sleep(0.005)
    return count


def answers(client: GcsClient) -> dict[str, mavlink.MAVLink_message]:
    """Behave as a ground station (heartbeat, stream request, GET_HOME_POSITION every 0.5 s) until
    the boat has sent a HEARTBEAT, a SYS_STATUS and the COMMAND_ACK; return those it did send."""
    seen: dict[str, mavlink.MAVLink_message] = {}
    next_send = 0.0
    deadline = time.monotonic() + RECOVERY_TIMEOUT_S
    while time.monotonic() < deadline and len(seen) < 3:
        if time.monotonic() >= next_send:
            next_send = time.monotonic() + 0.5
            client.heartbeat()
            # Random frames may carry a legitimate "stop all streams"; a ground station restarts them.
            client.conn.mav.request_data_stream_send(1, 1, mavlink.MAV_DATA_STREAM_ALL, 4, 1)
            client.command_long(mavlink.MAV_CMD_GET_HOME_POSITION)
        msg = client.receive(0.1)
        if msg is None or (msg.get_srcSystem(), msg.get_srcComponent()) != (1, 1):
            continue
        kind = msg.get_type()
        if kind in ("HEARTBEAT", "SYS_STATUS"):
            seen[kind] = msg
        elif kind == "COMMAND_ACK" and msg.command == mavlink.MAV_CMD_GET_HOME_POSITION and client.is_addressed(msg):
            seen[kind] = msg
    return seen


def parameter_values(client: GcsClient, timeout_s: float = 10.0) -> dict[str, float]:
    """PARAM_REQUEST_LIST, asked again after each 1 s of silence, until every PARAM_VALUE is in."""
    values: dict[str, float] = {}
    expected = None
    deadline = time.monotonic() + timeout_s
    client.conn.mav.param_request_list_send(1, 1)
    while time.monotonic() < deadline and (expected is None or len(values) < expected):
        msg = client.conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
        if msg is None:
            client.conn.mav.param_request_list_send(1, 1)
            continue
        expected = msg.param_count
        values[msg.param_id] = msg.param_value
    assert expected is not None and len(values) == expected, f"{len(values)} of {expected} parameters"
    return values


# ---------------------------------------------------------------------------- bad options
@pytest.mark.parametrize(
    ("option", "value", "named"),
    [
        ("--home", "95,0,0,0", "latitude 95"),
        ("--home", "abc", "--home 'abc'"),
        ("--speedup", "-1", "--speedup -1"),
        ("--scenario", "missing.toml", "missing.toml"),
        ("--out", "bogus:url", "bogus:url"),
    ],
)
def test_bad_option_is_one_line_and_status_2(tmp_path: Path, option: str, value: str, named: str) -> None:
    line = one_error_line(run_mavboat(sitl_args(tmp_path, option, value), cwd=tmp_path))
    assert named in line


def test_a_bad_truth_url_is_one_line_and_leaves_no_run_folder(tmp_path: Path) -> None:
    line = one_error_line(run_mavboat(sitl_args(tmp_path, "--truth", "udpout:127.0.0.1:notaport"), cwd=tmp_path))
    assert "--truth udpout:127.0.0.1:notaport" in line
    logs = tmp_path / "state" / "logs"
    assert not logs.exists() or not any(logs.iterdir())


def test_scenario_with_unknown_key_names_file_and_key(tmp_path: Path) -> None:
    scenario = tmp_path / "typo.toml"
    scenario.write_text("[current]\nspeed_m_s = 0.2\nsped_m_s = 0.3\n")
    line = one_error_line(run_mavboat(sitl_args(tmp_path, "--scenario", str(scenario)), cwd=tmp_path))
    assert "typo.toml" in line and "sped_m_s" in line and "unknown" in line


def test_scenario_with_negative_current_speed_names_key_and_value(tmp_path: Path) -> None:
    scenario = tmp_path / "reverse.toml"
    scenario.write_text("[current]\nspeed_m_s = -0.5\ntoward_deg = 90.0\n")
    line = one_error_line(run_mavboat(sitl_args(tmp_path, "--scenario", str(scenario)), cwd=tmp_path))
    assert "reverse.toml" in line and "speed_m_s" in line and "-0.5" in line


def test_out_port_already_bound_is_named(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as holder:
        holder.bind(("127.0.0.1", 0))
        port = holder.getsockname()[1]
        result = run_mavboat(["sitl", "--state-dir", str(tmp_path / "state"), "--out", f"udpin:127.0.0.1:{port}"],
                             cwd=tmp_path)
    line = one_error_line(result)
    assert f"udpin:127.0.0.1:{port}" in line and "in use" in line


# ---------------------------------------------------------------------------- signals
@pytest.mark.parametrize(
    ("sig", "whole_group", "expected_status"),
    [
        (signal.SIGTERM, False, 0),  # a service manager stopping the parent
        (signal.SIGINT, True, 0),  # Ctrl-C in the terminal: the whole foreground group
        (signal.SIGKILL, False, -signal.SIGKILL),  # the parent dies hard; the simulator must not outlive it
    ],
    ids=["SIGTERM", "SIGINT-group", "SIGKILL"],
)
def test_signal_stops_vehicle_and_simulator(tmp_path: Path, sig: signal.Signals, whole_group: bool,
                                            expected_status: int) -> None:
    boat = Boat(tmp_path, speedup=SPEEDUP)
    children: list[int] = []
    try:
        # Truth moves only in lockstep, so 1 s of it means both processes are running.
        boat.truth.wait_for(lambda s: s.time_s >= 1.0, 20.0, "1 s of simulation")
        children = boat.children()
        assert len(children) == 1 and " -m sitl " in cmdline(children[0])
    finally:
        status = boat.stop(sig, whole_group=whole_group)
    assert status == expected_status
    assert boat.leftover == [] and not any(is_alive(pid) for pid in children)
    if sig != signal.SIGKILL:
        assert "Traceback" not in boat.stderr_text()


# ---------------------------------------------------------------------------- garbage on the link
def test_random_bytes_and_broken_frames_are_survived(tmp_path: Path) -> None:
    boat, port = listening_boat(tmp_path)
    client = GcsClient(port)
    try:
        client.heartbeat()
        rng = random.Random(FUZZ_SEED)
        sent = send_all(port, fuzz.noise(rng, 1500))
        sent += send_all(port, fuzz.broken_frames(rng, 1500))
        sent += send_all(port, fuzz.random_payload_frames(rng, 2))
        assert sent > 3500
        seen = answers(client)
        assert boat.proc.poll() is None, boat.stderr_text()[-2000:]
        assert set(seen) == {"HEARTBEAT", "SYS_STATUS", "COMMAND_ACK"}, sorted(seen)
        assert seen["HEARTBEAT"].type == mavlink.MAV_TYPE_SURFACE_BOAT
        assert seen["COMMAND_ACK"].result == mavlink.MAV_RESULT_ACCEPTED
        assert seen["SYS_STATUS"].errors_comm > 0  # the garbage arrived and was counted
    finally:
        client.close()
        exit_status = boat.stop()
    assert exit_status == 0
    assert "Traceback" not in boat.stderr_text()


def test_absurd_values_in_well_formed_messages_are_survived(tmp_path: Path) -> None:
    boat, port = listening_boat(tmp_path)
    client = GcsClient(port)
    try:
        client.heartbeat()
        names = tuple(sorted(parameter_values(client)))
        assert len(names) > 10
        send_all(port, fuzz.hostile_messages(random.Random(FUZZ_SEED), COMMANDS_UNDER_FUZZ, names))
        seen = answers(client)
        assert boat.proc.poll() is None, boat.stderr_text()[-2000:]
        assert {"HEARTBEAT", "COMMAND_ACK"} <= set(seen), sorted(seen)
        values = parameter_values(client)  # every NaN, infinite or huge PARAM_SET was refused
        assert sorted(values) == list(names)
        assert all(math.isfinite(value) for value in values.values()), values
    finally:
        client.close()
        exit_status = boat.stop()
    assert exit_status == 0


def test_home_with_impossible_altitude_is_refused_and_the_boat_lives(tmp_path: Path) -> None:
    boat, port = listening_boat(tmp_path)
    client = GcsClient(port)
    try:
        client.heartbeat()
        client.command_long(mavlink.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 43.9365, 11.4655, math.inf)
        ack = client.ack_for(mavlink.MAV_CMD_DO_SET_HOME)
        time.sleep(1.0)  # 2 s of simulation: telemetry has been built many times since
        assert boat.proc.poll() is None, boat.stderr_text()[-2000:]
        assert ack is not None and ack.result == mavlink.MAV_RESULT_DENIED
    finally:
        client.close()
        boat.stop()


def test_infinite_command_parameters_are_denied(tmp_path: Path) -> None:
    boat, port = listening_boat(tmp_path)
    client = GcsClient(port)
    cases = (
        (mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, (math.inf, 1e6)),
        (mavlink.MAV_CMD_REQUEST_MESSAGE, (math.inf,)),
        (mavlink.MAV_CMD_DO_REPOSITION, (-1.0, math.inf)),
        (mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, (math.inf,)),
    )
    results: dict[int, int | None] = {}
    try:
        client.heartbeat()
        for command, params in cases:
            client.command_long(command, *params)
            ack = client.ack_for(command)
            results[command] = None if ack is None else ack.result
    finally:
        client.close()
        boat.stop()
    refused = (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_UNSUPPORTED)
    assert all(result in refused for result in results.values()), results
    assert "Traceback" not in boat.stderr_text()


def test_a_client_cannot_switch_heartbeats_off(tmp_path: Path) -> None:
    boat, port = listening_boat(tmp_path)
    watcher = GcsClient(port)
    other = GcsClient(port, sysid=254)
    try:
        watcher.heartbeat()
        other.heartbeat()
        assert watcher.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=5.0) is not None
        other.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_HEARTBEAT, -1)
        assert other.ack_for(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL) is not None
        request_s = boat.truth.latest().time_s
        end = time.monotonic() + 2.5  # 5 s of simulation at speed-up 2: 4 heartbeats due after the first 1 s
        beats = 0
        while time.monotonic() < end:
            msg = watcher.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if msg is not None and boat.truth.latest().time_s > request_s + 1.0:
                beats += 1
        assert beats >= 3
    finally:
        watcher.close()
        other.close()
        boat.stop()
