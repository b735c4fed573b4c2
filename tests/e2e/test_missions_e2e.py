"""Missions with the real clients: MAVProxy ``wp load``, a whole mission by hand, MAVSDK MissionRaw, a .plan.

The Lake Vicchio mission (home, A-D with 5 s holds and 2 m radius, DO_JUMP back to A for 5
cycles, RTL) is uploaded as a user would; what the boat really does is read from the truth stream.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw import MissionRaw

from mavboat.mavlink import mavlink
from mission.files import load_mission_file
from tests.e2e.boat import ROOT, Boat, GcsClient, MavProxy, MissionWireItem, TruthSample, free_udp_port, north_east_m

pytestmark = pytest.mark.e2e

WAYPOINTS_FILE = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"
PLAN_FILE = ROOT / "mission" / "examples" / "lake_vicchio.plan"
MAVPROXY_SPEEDUP = 10.0
"""MAVProxy's link timeout is wall time, so a fast boat is fine for it (FS_GCS_ENABLE 0 for the boat)."""
WAYPOINTS = (1, 2, 3, 4)
RTL_SEQ = 6
REACH_SLACK_M = 5.0
"""Beyond the item's radius: the boat drifts while holding, and at ~30x a message is ~1 s of sim late."""
HOME_LOITER_M = 8.0
ROVER_AUTO, ROVER_LOITER = 10, 5
JUMP_SEQ = 5
FULL_SPEED_CYCLES = 2
FULL_MISSION_WALL_S = 60.0
"""About 190 s of simulation at --speedup 0 (two cycles and home): the five cycles' 460 s took
12-20 s wall on an idle machine and 35 s on a shared one."""
ARM_RETRY_S = 10.0
_NUMBER = r"-?\d+(?:\.\d+)?"


def lake_vicchio() -> list[MissionWireItem]:
    """The example mission, seq 0 = home, as its file says."""
    return [MissionWireItem.from_item(item) for item in load_mission_file(WAYPOINTS_FILE).mission.items]


def distance_m(item: MissionWireItem, sample: TruthSample) -> float:
    """Horizontal distance from ``item``'s point to the boat in ``sample``."""
    return math.hypot(*north_east_m(item.x * 1e-7, item.y * 1e-7, sample.lat_deg, sample.lon_deg))


def listening_boat(workdir: Path, speedup: float) -> tuple[Boat, GcsClient]:
    """A boat whose ground-station port is a udpin the client sends to, with the client's heartbeat heard."""
    port = free_udp_port()
    boat = Boat(workdir, speedup=speedup, outputs=(f"udpin:127.0.0.1:{port}",))
    client = GcsClient(port)
    boat.truth.wait_for(lambda s: s.time_s >= 1.0, 20.0, "1 s of simulation")
    client.heartbeat()
    return boat, client


def arm_when_ready(client: GcsClient) -> None:
    """Arm, retrying while the boat refuses (GPS fix, estimator settling)."""
    deadline = time.monotonic() + ARM_RETRY_S
    while (result := client.arm()) != mavlink.MAV_RESULT_ACCEPTED:
        assert time.monotonic() < deadline, f"arming refused: result {result}"
        time.sleep(0.2)


@pytest.fixture
def mavproxy_boat(tmp_path: Path) -> Iterator[tuple[Boat, MavProxy]]:
    boat = Boat(tmp_path, speedup=MAVPROXY_SPEEDUP)
    proxy = MavProxy(boat.gcs_port, tmp_path)
    try:
        proxy.expect(r"Detected vehicle 1:1", timeout_s=20.0)
        proxy.expect(r"Received \d+ parameters", timeout_s=20.0)
        yield boat, proxy
    finally:
        proxy.close()
        boat.stop()


def test_mavproxy_loads_lists_and_runs_the_mission(mavproxy_boat: tuple[Boat, MavProxy]) -> None:
    boat, proxy = mavproxy_boat
    items = lake_vicchio()
    proxy.send("param set FS_GCS_ENABLE 0")
    assert proxy.wait_param("FS_GCS_ENABLE", 0) == 0

    proxy.send(f"wp load {WAYPOINTS_FILE}")
    proxy.expect(rf"Loaded 7 waypoints from {WAYPOINTS_FILE}")
    proxy.expect(r"Sent all 7 waypoints")
    proxy.send("wp list")
    proxy.expect(r"Requesting 7 waypoints")
    listed = [proxy.expect(rf"^(\d+) (\d+) ({_NUMBER}) ({_NUMBER}) {_NUMBER} p1=({_NUMBER}) p2=({_NUMBER})")
              for _ in range(len(items))]
    for item, line in zip(items[1:], listed[1:]):  # line 0 is the boat's own home
        assert (int(line.group(1)), int(line.group(2))) == (item.command, item.frame)
        assert float(line.group(3)) == pytest.approx(item.x * 1e-7, abs=1e-7)
        assert float(line.group(4)) == pytest.approx(item.y * 1e-7, abs=1e-7)
        assert (float(line.group(5)), float(line.group(6))) == (item.param1, item.param2)

    proxy.send("arm throttle")
    proxy.expect(r"\bARMED\b")
    proxy.send("mode auto")
    proxy.expect(r"Mode AUTO")
    for seq in (1, 2):
        proxy.expect(rf"\bwaypoint {seq}\b", timeout_s=boat.wall_s(60.0))
    # "waypoint 2" means A was reached; the boat is then on its way to B.
    reached_b = boat.truth.wait_for(lambda s: distance_m(items[2], s) < items[2].param2 + 1.0,
                                    boat.wall_s(60.0), "the boat at B")
    visited_a = [s for s in boat.truth.between(0.0, reached_b.time_s) if distance_m(items[1], s) < items[1].param2 + 1.0]
    assert visited_a, "the boat never came near A before B"
    assert visited_a[0].time_s < reached_b.time_s


def test_whole_mission_at_full_speed_reaches_every_point(tmp_path: Path) -> None:
    """The example mission with its DO_JUMP cut to FULL_SPEED_CYCLES cycles (every cycle of the
    file is sailed in process by tests/mavboat/test_mission_sail.py), then home."""
    boat, client = listening_boat(tmp_path, speedup=0.0)
    items = lake_vicchio()
    assert items[JUMP_SEQ].command == mavlink.MAV_CMD_DO_JUMP
    items[JUMP_SEQ] = dataclasses.replace(items[JUMP_SEQ], param2=float(FULL_SPEED_CYCLES - 1))
    reached: list[int] = []
    try:
        assert client.set_param("FS_GCS_ENABLE", 0) == 0  # no ground-station heartbeats at this pace
        assert client.upload_mission(items) == mavlink.MAV_MISSION_ACCEPTED
        arm_when_ready(client)
        assert client.set_mode(ROVER_AUTO) == mavlink.MAV_RESULT_ACCEPTED
        deadline = time.monotonic() + FULL_MISSION_WALL_S
        while RTL_SEQ not in reached:
            msg = client.wait_for("MISSION_ITEM_REACHED", deadline - time.monotonic(), "every MISSION_ITEM_REACHED")
            now = boat.truth.latest()
            target = items[0] if msg.seq == RTL_SEQ else items[msg.seq]
            radius_m = items[msg.seq].param2 or float(client.read_param("WP_RADIUS").param_value)
            assert distance_m(target, now) < radius_m + REACH_SLACK_M, (msg.seq, len(reached), now)
            reached.append(msg.seq)
        assert reached == list(WAYPOINTS) * FULL_SPEED_CYCLES + [RTL_SEQ]
        heartbeat = client.wait_for("HEARTBEAT", 5.0, "a LOITER heartbeat", lambda m: m.custom_mode == ROVER_LOITER)
        assert heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        settled = boat.truth.wait_sim_s(10.0, 10.0)
        assert distance_m(items[0], settled) < HOME_LOITER_M
    finally:
        client.close()
        boat.stop()


def test_plan_file_upload_downloads_back_unchanged(tmp_path: Path) -> None:
    boat, client = listening_boat(tmp_path, speedup=1.0)
    plan = [MissionWireItem.from_item(item) for item in load_mission_file(PLAN_FILE).mission.items]
    try:
        assert client.upload_mission(plan) == mavlink.MAV_MISSION_ACCEPTED
        downloaded = client.download_mission()
    finally:
        client.close()
        boat.stop()
    assert len(downloaded) == len(plan)
    assert downloaded[1:] == plan[1:]
    assert downloaded[0].command == mavlink.MAV_CMD_NAV_WAYPOINT
    start = boat.truth.between(0.0, math.inf)[0]
    assert distance_m(downloaded[0], start) < 8.0  # the boat's home, where it started, not the plan's


def raw_items(items: list[MissionWireItem]) -> list[RawItem]:
    """The items as MAVSDK MissionRaw items, seq 0 = home and current."""
    return [RawItem(seq, item.frame, item.command, int(seq == 0), int(item.autocontinue), item.param1, item.param2,
                    item.param3, item.param4, item.x, item.y, item.z, 0) for seq, item in enumerate(items)]


def same_frame(a: int, b: int) -> bool:
    """Frames equal up to the _INT twins (0/5, 3/6, 10/11)."""
    twins = {5: 0, 6: 3, 11: 10}
    return twins.get(a, a) == twins.get(b, b)


def test_mavsdk_mission_raw_round_trip_start_progress_and_clear(tmp_path: Path) -> None:
    boat = Boat(tmp_path, speedup=4.0)
    configuration = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    sdk = Mavsdk(configuration)
    items = lake_vicchio()
    try:
        assert sdk.add_any_connection(f"udpin://127.0.0.1:{boat.sdk_port}") == ConnectionResult.SUCCESS
        system = sdk.first_autopilot(15.0)
        assert system is not None, "MAVSDK found no autopilot"
        mission_raw, action = MissionRaw(system), Action(system)
        mission_raw.upload_mission(raw_items(items))
        downloaded = mission_raw.download_mission()
        assert len(downloaded) == len(items)
        for sent, got in zip(items[1:], downloaded[1:]):
            assert got.command == sent.command and same_frame(got.frame, sent.frame)
            assert (got.x, got.y) == (sent.x, sent.y)
            assert (got.param1, got.param2, got.param3, got.param4) == (sent.param1, sent.param2, sent.param3,
                                                                      sent.param4)

        deadline = time.monotonic() + ARM_RETRY_S
        while True:
            try:
                action.arm()
                break
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        mission_raw.start_mission()
        deadline = time.monotonic() + boat.wall_s(60.0)
        while (progress := mission_raw.mission_progress()).current < 2:
            assert time.monotonic() < deadline, f"mission progress stuck at {progress.current}/{progress.total}"
            time.sleep(0.2)
        assert progress.total == len(items)
        assert distance_m(items[1], boat.truth.latest()) < 20.0  # left A behind only just

        mission_raw.clear_mission()
        assert len(mission_raw.download_mission()) <= 1  # only home (or MAVSDK's one clearing item) is left
    finally:
        sdk.destroy()
        configuration.destroy()
        boat.stop()


def test_sigkill_mid_upload_keeps_the_last_complete_mission(tmp_path: Path) -> None:
    """Kill the vehicle with SIGKILL half-way through an upload: on restart the old mission is there."""
    complete = lake_vicchio()
    boat, client = listening_boat(tmp_path, speedup=2.0)
    try:
        assert client.upload_mission(complete) == mavlink.MAV_MISSION_ACCEPTED
        longer = complete + [dataclasses.replace(complete[1], param1=30.0)] * 4
        client.conn.mav.mission_count_send(1, 1, len(longer), mavlink.MAV_MISSION_TYPE_MISSION)
        for _ in range(5):  # send the first five items of the new one, then kill
            request = client.wait_for(["MISSION_REQUEST_INT"], 5.0, "a mission request", client.is_addressed)
            item = longer[request.seq]
            client.conn.mav.mission_item_int_send(
                1, 1, request.seq, item.frame, item.command, 0, 1, item.param1, item.param2, item.param3,
                item.param4, item.x, item.y, item.z, mavlink.MAV_MISSION_TYPE_MISSION)
    finally:
        boat.stop(signal.SIGKILL)  # the vehicle alone: its simulator dies with it
        client.conn.close()
    again, client = listening_boat(tmp_path, speedup=2.0)
    try:
        back = client.download_mission()
        assert len(back) == len(complete)
        assert [(i.command, i.x, i.y, i.param1) for i in back[1:]] == [(i.command, i.x, i.y, i.param1) for i in complete[1:]]
    finally:
        again.stop()
        client.conn.close()
