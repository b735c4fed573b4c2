"""Ground-station link loss with a real client: MAVProxy runs the mission, then dies.

The boat's side is read by a passive listener on its second output port; times are
simulation seconds from the truth stream (the boat's failsafe clock is simulation time).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from mavboat.mavlink import DIALECT, mavlink, mavutil
from tests.e2e.boat import ROOT, Boat, MavProxy, TruthSample, north_east_m

pytestmark = pytest.mark.e2e

SPEEDUP = 2.0
TRIALS = 3
WAYPOINTS_FILE = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"
HOME_LAT_DEG, HOME_LON_DEG = 43.936445, 11.465400
"""Home as the mission file and the boat's default start give it."""
OUT_FROM_HOME_M = 8.0
"""How far from home the boat is when the link dies (A is about 20 m east)."""
FS_GCS_TIMEOUT_S = 5.0
HEARTBEAT_PERIOD_WALL_S = 1.0
"""MAVProxy's heartbeat period: the last one came up to this long (wall) before the kill."""
FS_CHECK_SLACK_S = 0.3
"""The failsafe check runs at 10 Hz; plus the listener's delay."""
HOMEWARD_S = 6.0
"""Simulated time for the boat to turn for home and make 2 m on it (the speed set point ramps at
SPEED_ACCEL, 0.5 m/s^2, so the first seconds after a turn are slow)."""
ROVER_AUTO, ROVER_RTL = 10, 11


class Listener:
    """A passive pymavlink endpoint where the boat sends (udpin), read when asked."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect=DIALECT)

    def wait_rtl(self, timeout_s: float, truth) -> tuple[TruthSample, list[str]]:
        """The truth when the boat's HEARTBEAT first says RTL, and the STATUSTEXTs heard until then."""
        texts: list[str] = []
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type=["HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=remaining)
            if msg is None or msg.get_srcSystem() != 1:
                continue
            if msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
            elif msg.custom_mode == ROVER_RTL:
                return truth.latest(), texts
        raise AssertionError(f"no RTL heartbeat within {timeout_s:.0f} s; statustext: {texts}")

    def drain_statustext(self, timeout_s: float) -> list[str]:
        """STATUSTEXTs that arrive within ``timeout_s``."""
        texts = []
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type="STATUSTEXT", blocking=True, timeout=remaining)
            if msg is not None:
                texts.append(msg.text)
        return texts

    def drain(self) -> int | None:
        """Read everything already received; the mode in the last HEARTBEAT among it (None if none)."""
        mode = None
        while (msg := self.conn.recv_msg()) is not None:
            if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1:
                mode = msg.custom_mode
        return mode

    def close(self) -> None:
        """Release the port."""
        self.conn.close()


def home_distance_m(sample: TruthSample) -> float:
    """How far ``sample`` is from home."""
    return math.hypot(*north_east_m(HOME_LAT_DEG, HOME_LON_DEG, sample.lat_deg, sample.lon_deg))


@pytest.fixture
def boat(tmp_path: Path) -> Iterator[Boat]:
    boat = Boat(tmp_path, speedup=SPEEDUP)
    try:
        yield boat
    finally:
        boat.stop()


def test_link_loss_turns_the_boat_home_within_the_timeout(boat: Boat, tmp_path: Path) -> None:
    listener = Listener(boat.sdk_port)
    try:
        for trial in range(TRIALS):
            proxy = MavProxy(boat.gcs_port, tmp_path)
            try:
                proxy.expect(r"Detected vehicle 1:1", timeout_s=20.0)
                if trial == 0:
                    proxy.send(f"wp load {WAYPOINTS_FILE}")
                    proxy.expect(r"Sent all 7 waypoints")
                    # the estimator learns the gyro bias in the first still half second: no arming before
                    boat.truth.wait_for(lambda s: s.time_s >= 2.0, boat.wall_s(10.0), "2 s of simulation")
                    proxy.send("arm throttle")
                    proxy.expect(r"\bARMED\b")
                proxy.send("mode auto")
                proxy.expect(r"Mode AUTO")
                boat.truth.wait_for(lambda s: home_distance_m(s) > OUT_FROM_HOME_M, boat.wall_s(30.0),
                                    f"the boat {OUT_FROM_HOME_M} m out")
                assert listener.drain() == ROVER_AUTO
            finally:
                proxy.proc.kill()  # the ground station dies: no goodbye, no more heartbeats
                proxy.proc.wait()
            killed = boat.truth.latest()
            rtl, texts = listener.wait_rtl(boat.wall_s(FS_GCS_TIMEOUT_S + 3.0), boat.truth)
            silence_s = rtl.time_s - killed.time_s
            earliest_s = FS_GCS_TIMEOUT_S - HEARTBEAT_PERIOD_WALL_S * SPEEDUP - FS_CHECK_SLACK_S
            assert earliest_s < silence_s < FS_GCS_TIMEOUT_S + 1.0, (trial, silence_s)
            texts += listener.drain_statustext(0.5)
            assert "GCS Failsafe: RTL" in texts, (trial, texts)

            home_bound = boat.truth.wait_sim_s(HOMEWARD_S, boat.wall_s(HOMEWARD_S))
            track = boat.truth.between(rtl.time_s + 1.0, home_bound.time_s)  # after the turn towards home
            distances = [home_distance_m(s) for s in track]
            assert distances[-1] < distances[0] - 2.0, (trial, distances[0], distances[-1])
    finally:
        listener.close()
