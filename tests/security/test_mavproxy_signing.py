"""MAVProxy's ``signing`` module against ``mavboat sitl``: set the key, then drive and upload signed.

A second, unsigned ground station on the boat's other port is refused throughout; after a
restart the boat has its key still and MAVProxy with ``signing key`` gets its parameters.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from mavboat.mavlink import DIALECT, mavlink, mavutil
from mavboat.signing_key import key_from_passphrase, key_path, load_key
from tests.e2e.boat import ROOT, Boat, MavProxy

pytestmark = pytest.mark.e2e

PASSPHRASE = "mavboat-e2e-signing"
WAYPOINTS_FILE = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"


@pytest.fixture(scope="module")
def signed_session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Boat, MavProxy, Path]]:
    workdir: Path = tmp_path_factory.mktemp("signing")
    boat = Boat(workdir, speedup=3.0)
    proxy = None
    try:
        proxy = MavProxy(boat.gcs_port, workdir)
        proxy.expect(r"Detected vehicle 1:1")
        proxy.expect(r"Received (\d+) parameters")
        proxy.send(f"signing setup {PASSPHRASE}")
        proxy.expect(r"signing key set")
        yield boat, proxy, workdir
    finally:
        if proxy is not None:
            proxy.close()
        boat.stop()


def intruder_ack(port: int, command: int, *params: float) -> mavlink.MAVLink_message | None:
    """An unsigned ground station on the boat's second port sends ``command``; the COMMAND_ACK it gets, if any."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=254, source_component=190,
                                      dialect=DIALECT)
    try:
        conn.recv_match(type="HEARTBEAT", blocking=True, timeout=5.0)  # learn where the boat is
        values = list(params) + [0.0] * (7 - len(params))
        for _ in range(3):
            conn.mav.command_long_send(1, 1, command, 0, *values)
            ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
            if ack is not None:
                return ack
        return None
    finally:
        conn.close()


def test_signing_setup_stores_the_mavproxy_key_owner_only(signed_session) -> None:
    _, _, workdir = signed_session
    state = workdir / "state"
    assert load_key(state).key == key_from_passphrase(PASSPHRASE)
    assert stat.S_IMODE(os.stat(key_path(state)).st_mode) == 0o600


def test_unsigned_ground_station_cannot_change_the_mode(signed_session) -> None:
    boat, proxy, _ = signed_session
    assert intruder_ack(boat.sdk_port, mavlink.MAV_CMD_DO_SET_MODE, 1, 4) is None
    proxy.send("status HEARTBEAT")
    assert proxy.expect(r"custom_mode : (\d+)", timeout_s=5.0).group(1) == "0"  # still MANUAL


def test_mavproxy_with_the_key_drives_and_uploads_a_mission(signed_session) -> None:
    _, proxy, _ = signed_session
    proxy.send("mode hold")
    proxy.expect(r"HOLD>|Mode HOLD")
    proxy.send(f"wp load {WAYPOINTS_FILE}")
    proxy.expect(r"Sent all 7 waypoints")
    proxy.send("wp list")
    proxy.expect(r"Requesting 7 waypoints")
    proxy.send("long DO_SEND_BANNER")
    proxy.expect(r"refused unsigned [1-9]")


@pytest.mark.slow
def test_after_a_restart_the_key_holds_and_mavproxy_signing_key_gets_parameters(signed_session) -> None:
    boat, proxy, workdir = signed_session
    proxy.close()
    boat.stop()
    restarted = Boat(workdir, speedup=3.0)
    again = MavProxy(restarted.gcs_port, workdir)
    try:
        again.send(f"signing key {PASSPHRASE}")
        again.expect(r"Detected vehicle 1:1")
        again.expect(r"Received (\d+) parameters", timeout_s=30.0)
        assert intruder_ack(restarted.sdk_port, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) is None
    finally:
        again.close()
        restarted.stop()
