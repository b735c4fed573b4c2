"""``mavboat run --config`` on ptys, end to end: the reference board with the SITL physics behind it, a GPS
feeder, MAVProxy over a 57.6 kbaud pty radio; a mission across the 180th meridian south of the equator,
the GPS and the IO board unplugged and plugged back, RTK corrections from a ground station.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pyrtcm import RTCMMessage

from mavboat.mavlink import DIALECT, mavlink, mavutil
from sitl.scenario import StartPose
from tests.e2e.boat import MavProxy, free_udp_port, north_east_m
from tests.hardware.rig import Radio, SimRig

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

LAT = -16.7800
START_LON = 179.99985
WAYPOINTS = ((LAT, -179.99975), (LAT - 0.00025, 179.99990))
"""East across the meridian (42 m), then back west of it and south (about 40 m)."""
ARRIVED_M = 6.0


def waypoints_file(folder: Path) -> Path:
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{LAT:.7f}\t{START_LON:.7f}\t0\t1"]
    for seq, (lat, lon) in enumerate(WAYPOINTS, start=1):
        lines.append(f"{seq}\t0\t3\t16\t0\t3\t0\t0\t{lat:.7f}\t{lon:.7f}\t0\t1")
    path = folder / "fiji.waypoints"
    path.write_text("\n".join(lines) + "\n")
    return path


def distance_m(truth, point: tuple[float, float]) -> float:
    north, east = north_east_m(truth.lat_deg, truth.lon_deg, *point)
    return math.hypot(north, east)


def wait_until(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def rtcm_frame(length: int, seed: int) -> bytes:
    return RTCMMessage(payload=b"\x3e\xd0" + bytes((seed * 7 + i) % 256 for i in range(length - 2))).serialize()


@pytest.mark.parametrize("protocol", ["nmea", "ubx"])
def test_a_mission_on_ptys_with_unplugging_and_rtk(tmp_path: Path, protocol: str) -> None:
    rig = SimRig(tmp_path, StartPose(LAT, START_LON, 0.0, math.pi / 2), protocol)
    ground_port, gcs_port = free_udp_port(), free_udp_port()
    radio = Radio(tmp_path, ground_port)
    config = tmp_path / "boat.toml"
    config.write_text(
        f'[gps]\nport = "{rig.gps_pty.path}"\nbaud = 38400\nprotocol = "{protocol}"\nlatency_s = 0.1\n'
        f'[io]\nport = "{rig.io_pty.path}"\nbaud = 115200\n'
        f'[[link]]\nurl = "serial:{radio.pty.path}:57600"\n'
        f'[[link]]\nurl = "udpin:127.0.0.1:{gcs_port}"\n')
    rig.start()
    radio.start()
    boat = proxy = None
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{gcs_port}", source_system=254, source_component=190,
                                     dialect=DIALECT)
    started = time.monotonic()
    try:
        boat = subprocess.Popen(
            [sys.executable, "-m", "mavboat", "run", f"--config={config}", f"--state-dir={tmp_path / 'state'}",
             f"--log-dir={tmp_path / 'logs'}"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=open(tmp_path / "boat.stderr", "w"))
        proxy = MavProxy(ground_port, tmp_path)
        proxy.expect(r"Detected vehicle 1:1", timeout_s=30.0)
        proxy.expect(r"Received (\d+) parameters", timeout_s=40.0)
        proxy.send(f"wp load {waypoints_file(tmp_path)}")
        proxy.expect(r"Sent all 3 waypoints", timeout_s=20.0)
        deadline = time.monotonic() + 40.0
        while True:
            proxy.send("arm throttle")
            try:
                proxy.expect(r"\bARMED\b", timeout_s=3.0)
                break
            except AssertionError:
                if time.monotonic() > deadline:
                    raise
        proxy.send("mode auto")
        proxy.expect(r"Mode AUTO")
        wait_until(lambda: distance_m(rig.latest_truth(), WAYPOINTS[0]) < ARRIVED_M, 60.0, "the first waypoint")
        crossed = rig.latest_truth()
        assert crossed.lon_deg < 0.0, "east of the 180th meridian"
        first_reached_s = time.monotonic() - started
        carried_at_first = radio.carried_bytes

        # The GPS pulled out: announced, the GPS failsafe holds; plugged back, the mission goes on.
        rig.unplug(rig.gps_pty)
        proxy.expect(r"GPS port lost", timeout_s=5.0)
        proxy.expect(r"Mode HOLD", timeout_s=5.0)
        rig.plug(rig.gps_pty)
        proxy.expect(r"GPS port back", timeout_s=5.0)
        time.sleep(1.0)
        proxy.send("mode auto")
        proxy.expect(r"Mode AUTO")

        # The IO board pulled out: announced, motor stopped, the boat still speaks; plugged back, it is up.
        rig.unplug(rig.io_pty)
        proxy.expect(r"IO board lost: motor stopped", timeout_s=5.0)
        proxy.expect(r"Mode HOLD", timeout_s=5.0)
        assert rig.board.safe
        rig.plug(rig.io_pty)
        proxy.expect(r"IO board up", timeout_s=5.0)
        proxy.send("mode auto")
        proxy.expect(r"Mode AUTO")


        wait_until(lambda: distance_m(rig.latest_truth(), WAYPOINTS[1]) < ARRIVED_M, 90.0, "the second waypoint")
        assert rig.latest_truth().lon_deg > 0.0, "back west of the 180th meridian"
        mission_s = time.monotonic() - started
        sailing_rate = (radio.carried_bytes - carried_at_first) / (mission_s - first_reached_s)
        assert sailing_rate < 0.8 * radio.bytes_s, "the radio never saturated: the streams fit its byte rate"

        # RTK corrections from a ground station: in order, byte for byte, on the GPS port; the RTK fix reported.
        gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        long_frame, short_frame = rtcm_frame(400, 1), rtcm_frame(60, 2)
        chunks = [long_frame[i:i + 180] for i in range(0, len(long_frame), 180)]
        for index, chunk in enumerate(chunks):
            flags = 1 | (index << 1) | (3 << 3)
            gcs.mav.gps_rtcm_data_send(flags, len(chunk), chunk.ljust(180, b"\0"))
            gcs.mav.gps_rtcm_data_send(flags, len(chunk), chunk.ljust(180, b"\0"))  # each sent twice
        gcs.mav.gps_rtcm_data_send(0, len(short_frame), short_frame.ljust(180, b"\0"))
        wait_until(lambda: bytes(rig.to_gps).endswith(long_frame + short_frame), 5.0, "the RTCM on the GPS port")
        rig.rtk_fix_type = mavlink.GPS_FIX_TYPE_RTK_FIXED
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            msg = gcs.recv_match(type="GPS_RAW_INT", blocking=True, timeout=1.0)
            if msg is not None and msg.fix_type == mavlink.GPS_FIX_TYPE_RTK_FIXED:
                break
        else:
            raise AssertionError("GPS_RAW_INT never reported RTK fixed")

        print(f"\n{protocol}: first waypoint at {first_reached_s:.1f} s, second at {mission_s:.1f} s; "
              f"radio carried {radio.carried_bytes} bytes ({sailing_rate:.0f} B/s sailing), peak buffer {radio.peak_fill} B")
    finally:
        if proxy is not None:
            proxy.close()
        if boat is not None and boat.poll() is None:
            boat.send_signal(signal.SIGTERM)
            try:
                boat.wait(5.0)
            except subprocess.TimeoutExpired:
                boat.kill()
                boat.wait()
        gcs.close()
        radio.close()
        rig.close()
        stderr = (tmp_path / "boat.stderr").read_text() if (tmp_path / "boat.stderr").exists() else ""
        print(stderr[-3000:])
