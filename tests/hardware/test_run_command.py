"""``mavboat run --config`` on ptys, the quick checks: each first-contact error named, the GPS and the radio
unplugged and plugged back, RTCM to the GPS port, and a clean stop that leaves the board's outputs safe."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from pyrtcm import RTCMMessage

from mavboat.mavlink import DIALECT, mavlink, mavutil
from sitl.scenario import StartPose
from tests.e2e.boat import free_udp_port
from tests.hardware.ptys import Pty
from tests.hardware.rig import SimRig

SYDNEY = StartPose(-33.85, 151.21, 0.0, 0.0)


def write_config(folder: Path, gps: Path, io: Path, links: tuple[str, ...] = ()) -> Path:
    text = f'[gps]\nport = "{gps}"\nbaud = 38400\nprotocol = "nmea"\n[io]\nport = "{io}"\nbaud = 115200\n'
    text += "".join(f'[[link]]\nurl = "{url}"\n' for url in links)
    path = folder / "boat.toml"
    path.write_text(text)
    return path


def run(folder: Path, config: Path, timeout_s: float = 20.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mavboat", "run", f"--config={config}",
                           f"--state-dir={folder / 'state'}"], capture_output=True, text=True, timeout=timeout_s,
                          stdin=subprocess.DEVNULL)


def test_a_missing_port_is_named(tmp_path: Path) -> None:
    config = write_config(tmp_path, tmp_path / "gps", tmp_path / "io")
    result = run(tmp_path, config)
    assert result.returncode == 2
    assert f"{config}: gps.port: {tmp_path / 'gps'}: no such device" in result.stderr


def test_a_port_that_is_no_serial_device_is_named(tmp_path: Path) -> None:
    not_a_tty = tmp_path / "gps"
    not_a_tty.write_text("")
    io = Pty(tmp_path / "io")
    try:
        config = write_config(tmp_path, not_a_tty, io.path)
        result = run(tmp_path, config)
    finally:
        io.close()
    assert result.returncode == 2
    assert f"{config}: gps.port: {not_a_tty}: cannot open:" in result.stderr


def test_a_silent_gps_is_a_wrong_baud_and_a_silent_board_has_no_heartbeat(tmp_path: Path) -> None:
    gps, io = Pty(tmp_path / "gps"), Pty(tmp_path / "io")
    try:
        config = write_config(tmp_path, gps.path, io.path)
        result = run(tmp_path, config)
        assert result.returncode == 2
        assert f"{config}: gps.baud: no valid NMEA sentence from {gps.path} in 3 s at 38400 baud" in result.stderr
    finally:
        gps.close()
        io.close()
    rig = SimRig(tmp_path, SYDNEY)
    rig.board.step = lambda now: None  # a board that never speaks
    rig.start()
    try:
        result = run(tmp_path, write_config(tmp_path, rig.gps_pty.path, rig.io_pty.path))
        assert result.returncode == 2
        assert f"io.port: no HEARTBEAT from the IO board on {rig.io_pty.path} in 3 s at 115200 baud" in result.stderr
    finally:
        rig.close()


def statustexts(gcs, until: str, timeout_s: float) -> list[str]:
    texts: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = gcs.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if msg is not None:
            texts.append(msg.text)
            if msg.text == until:
                return texts
    raise AssertionError(f"never heard {until!r}; heard {texts}")


def heartbeat_from(pty: Pty, timeout_s: float) -> bool:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if any(m.get_type() == "HEARTBEAT" for m in parser.parse_buffer(pty.read()) or []):
            return True
        time.sleep(0.05)
    return False


def test_unplugged_and_back_rtcm_and_a_safe_stop(tmp_path: Path) -> None:
    rig = SimRig(tmp_path, SYDNEY)
    radio = Pty(tmp_path / "radio")
    port = free_udp_port()
    config = write_config(tmp_path, rig.gps_pty.path, rig.io_pty.path,
                          (f"udpin:127.0.0.1:{port}", f"serial:{radio.path}:57600"))
    rig.start()
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=254, source_component=190,
                                     dialect=DIALECT)
    boat = subprocess.Popen([sys.executable, "-m", "mavboat", "run", f"--config={config}",
                             f"--state-dir={tmp_path / 'state'}"], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20.0
        while gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5) is None:
            gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            assert time.monotonic() < deadline and boat.poll() is None, "the boat never spoke"
        rig.unplug(rig.gps_pty)
        statustexts(gcs, "GPS port lost", 5.0)
        rig.plug(rig.gps_pty)
        statustexts(gcs, "GPS port back", 5.0)
        assert heartbeat_from(radio, 3.0)
        radio.unplug()
        statustexts(gcs, "Serial link 1 lost", 5.0)
        radio.plug()
        statustexts(gcs, "Serial link 1 back", 5.0)
        assert heartbeat_from(radio, 3.0), "the radio speaks again"
        frame = RTCMMessage(payload=b"\x3e\xd0" + bytes(range(100))).serialize()
        gcs.mav.gps_rtcm_data_send(0, len(frame), frame.ljust(180, b"\0"))
        deadline = time.monotonic() + 5.0
        while not bytes(rig.to_gps).endswith(frame):
            assert time.monotonic() < deadline, "the RTCM never reached the GPS port"
            time.sleep(0.05)
        rig.hardware.command = (0.3, 0.3)  # whatever the board drove last
        boat.send_signal(signal.SIGTERM)
        assert boat.wait(10.0) == 0
        time.sleep(0.1)
        assert rig.hardware.command == (0.0, 0.0), "rudder centred and motor stopped on the way out"
    finally:
        if boat.poll() is None:
            boat.kill()
            boat.wait()
        gcs.close()
        radio.close()
        rig.close()
