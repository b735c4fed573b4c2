"""`python -m sitl` in lockstep against a small fake vehicle on 127.0.0.1."""

import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

import sitl.hil  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
from pymavlink import mavutil

REPO_ROOT = Path(__file__).resolve().parents[2]


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _listen(port: int) -> mavutil.mavfile:
    url = f"udpin:127.0.0.1:{port}"
    return mavutil.mavlink_connection(url, source_system=1, source_component=1, dialect="ardupilotmega")


@contextmanager
def _sitl(*args: str) -> Iterator[subprocess.Popen[bytes]]:
    """The simulator; these tests answer every step unless they ask for frames themselves."""
    if "--frame-steps" not in args:
        args = (*args, "--frame-steps", "1")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO_ROOT), os.environ.get("PYTHONPATH")])))
    process = subprocess.Popen(
        [sys.executable, "-m", "sitl", *args], cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        yield process
    finally:
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        process.stdout.close()  # type: ignore[union-attr]
        process.stderr.close()  # type: ignore[union-attr]


def _next(link: mavutil.mavfile, timeout_s: float = 5.0) -> mavutil.mavlink.MAVLink_message:
    message = link.recv_match(blocking=True, timeout=timeout_s)
    assert message is not None, "the simulator went quiet"
    return message


def _reply(link: mavutil.mavfile, stamp: int, rudder: float = 0.0, throttle: float = 0.0) -> None:
    link.mav.hil_actuator_controls_send(stamp, [0.0, 0.0, rudder, throttle] + [0.0] * 12, 0, 0)


def _sensor(link: mavutil.mavfile) -> mavutil.mavlink.MAVLink_message:
    while True:
        message = _next(link)
        if message.get_type() == "HIL_SENSOR":
            return message


def test_sends_the_message_set_in_order_each_step() -> None:
    port = _free_udp_port()
    vehicle = _listen(port)
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", "--speedup", "0", "--sysid", "7"):
        seen: list[tuple[str, int | None]] = []
        sensors = 0
        while sensors < 21:
            message = _next(vehicle)
            assert (message.get_srcSystem(), message.get_srcComponent()) == (7, 25)
            seen.append((message.get_type(), getattr(message, "time_usec", None)))
            if message.get_type() == "HIL_SENSOR":
                assert message.zacc == pytest.approx(-9.81, abs=0.3)
                assert math.sqrt(message.xmag**2 + message.ymag**2 + message.zmag**2) == pytest.approx(0.475, abs=0.01)
                _reply(vehicle, message.time_usec)
                sensors += 1
            elif message.get_type() == "HIL_GPS":
                assert message.fix_type == 3 and abs(message.lat - 439364450) < 1000 and abs(message.lon - 114654000) < 1000
    expected: list[tuple[str, int | None]] = []
    for step in range(21):
        stamp = step * 10000
        if step % 10 == 0:
            expected.append(("HIL_GPS", stamp))
        if step % 2 == 0:
            expected.append(("HIL_RC_INPUTS_RAW", stamp))
        if step % 10 == 0:
            expected.append(("BATTERY_STATUS", None))
        expected.append(("HIL_SENSOR", stamp))
    assert seen == expected
    vehicle.close()


def test_time_waits_for_the_matching_actuator_controls() -> None:
    port = _free_udp_port()
    vehicle = _listen(port)
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", "--speedup", "0"):
        first = _sensor(vehicle)
        assert first.time_usec == 0
        stamps = []
        deadline = time.monotonic() + 1.3
        while time.monotonic() < deadline:
            message = vehicle.recv_match(type="HIL_SENSOR", blocking=True, timeout=0.1)
            if message is not None:
                stamps.append(message.time_usec)
        assert stamps and set(stamps) == {0}, "time must not advance, and the step is re-sent"
        vehicle.write(b"\xfd\x09\x00\x00\x07garbage-bytes\xfe\x05junk")
        _reply(vehicle, 5000)  # a stale or wrong stamp is ignored
        vehicle.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_SURFACE_BOAT, mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0)
        time.sleep(0.3)
        while (message := vehicle.recv_match(type="HIL_SENSOR", blocking=False)) is not None:
            assert message.time_usec == 0
        _reply(vehicle, 0)
        assert _sensor(vehicle).time_usec == 10000
    vehicle.close()


def test_default_frames_hold_two_steps_in_one_datagram_and_wait_for_the_last() -> None:
    port = _free_udp_port()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.settimeout(5)
    parser = mavutil.mavlink.MAVLink(None)
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", "--speedup", "0", "--frame-steps", "2"):
        frames = []
        for _ in range(3):
            datagram, address = sock.recvfrom(65536)
            messages = parser.parse_buffer(datagram) or []
            stamps = [m.time_usec for m in messages if m.get_type() == "HIL_SENSOR"]
            frames.append(stamps)
            reply = mavutil.mavlink.MAVLink_hil_actuator_controls_message(stamps[-1], [0.0] * 16, 0, 0)
            sock.sendto(reply.pack(mavutil.mavlink.MAVLink(None, 1, 1)), address)
    sock.close()
    assert frames == [[0, 10000], [20000, 30000], [40000, 50000]]


def test_vehicle_may_start_after_the_simulator() -> None:
    port = _free_udp_port()
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", "--speedup", "0"):
        time.sleep(1.0)
        vehicle = _listen(port)
        assert _sensor(vehicle).time_usec == 0
        _reply(vehicle, 0)
        assert _sensor(vehicle).time_usec == 10000
        vehicle.close()


def _yaw(quaternion: list[float]) -> float:
    w, x, y, z = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def test_rudder_command_turns_the_boat_the_right_way_and_truth_follows_the_sim_clock() -> None:
    port, truth_port = _free_udp_port(), _free_udp_port()
    vehicle, truth = _listen(port), _listen(truth_port)
    states = []
    sim_states = 0
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", "--truth", f"udpout:127.0.0.1:{truth_port}", "--speedup", "0"):
        last_stamp = 0
        for step in range(600):
            stamp = _sensor(vehicle).time_usec
            assert stamp == step * 10000
            _reply(vehicle, stamp, rudder=0.6 if step < 300 else -0.6, throttle=0.6)
            last_stamp = stamp
            while (message := truth.recv_match(blocking=False)) is not None:
                if message.get_type() == "HIL_STATE_QUATERNION":
                    states.append(message)
                elif message.get_type() == "SIM_STATE":
                    sim_states += 1
                    assert message.lat_int != 0
    stamps = [state.time_usec for state in states]
    assert stamps == sorted(set(stamps)) and all(stamp % 40000 == 0 for stamp in stamps)
    assert len(states) > 100 and sim_states > 100 and stamps[-1] <= last_stamp + 10000
    turning_right = [state for state in states if state.time_usec <= 3_000_000]
    turning_left = [state for state in states if state.time_usec > 4_500_000]
    assert _yaw(turning_right[-1].attitude_quaternion) > 0.5 and turning_right[-1].yawspeed > 0.2
    assert turning_left[-1].yawspeed < -0.2


def _elapsed_for(steps: int, *args: str) -> float:
    port = _free_udp_port()
    vehicle = _listen(port)
    with _sitl("--connect", f"udpout:127.0.0.1:{port}", *args):
        _reply(vehicle, _sensor(vehicle).time_usec)
        start = time.monotonic()
        for _ in range(steps):
            _reply(vehicle, _sensor(vehicle).time_usec)
        elapsed = time.monotonic() - start
    vehicle.close()
    return elapsed


def test_speedup_paces_sim_time_against_wall_time() -> None:
    assert _elapsed_for(150, "--speedup", "1") >= 0.95 * 1.5
    assert 0.95 * 1.5 / 4 <= _elapsed_for(150, "--speedup", "4") < 1.5
    assert _elapsed_for(150, "--speedup", "0") < 0.75


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGINT])
def test_signals_stop_promptly_with_status_zero(stop: signal.Signals) -> None:
    port = _free_udp_port()
    vehicle = _listen(port)
    with _sitl("--connect", f"udpout:127.0.0.1:{port}") as process:
        _sensor(vehicle)
        process.send_signal(stop)
        start = time.monotonic()
        assert process.wait(timeout=3) == 0
        assert time.monotonic() - start < 1.0
        assert b"Traceback" not in process.stderr.read()  # type: ignore[union-attr]
    vehicle.close()


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--scenario", "BAD"], "[wind] speed_m_s: must be within"),
        (["--home", "43.9,11.4,190"], "--home: expected LAT,LON,ALT,HEADING"),
        (["--home", "95,11.4,190,0"], "--home: [start] lat_deg"),
        (["--speedup", "-1"], "--speedup"),
        (["--sysid", "0"], "--sysid"),
        (["--connect", "tcp:127.0.0.1:5760"], "cannot open link: the HIL link must be udpout:HOST:PORT"),
        (["--truth", "udpout:127.0.0.1:notaport"], "--truth udpout:127.0.0.1:notaport"),
        (["--log", "EXISTING"], "File exists"),
        (["--log-max-mb", "0"], "--log-max-mb"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(tmp_path: Path, args: list[str], fragment: str) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[wind]\nspeed_m_s = -3.0\n")
    existing = tmp_path / "simulator.tlog"
    existing.write_bytes(b"another run's log")
    args = [{"BAD": str(bad), "EXISTING": str(existing)}.get(arg, arg) for arg in args]
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    result = subprocess.run(
        [sys.executable, "-m", "sitl", "--connect", "udpout:127.0.0.1:9", *args],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        timeout=30,
    )
    lines = result.stderr.decode().splitlines()
    assert result.returncode == 2
    assert len(lines) == 1 and lines[0].startswith("sitl: error: ") and fragment in lines[0], lines
    assert existing.read_bytes() == b"another run's log"
