"""Issue 17's report, end to end: ``mavboat sitl --home -33.7952,150.9983,0,0`` starts, and a ground
station uploads and sails a short mission there, judged by the simulator's truth stream."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from mission.geodesy import GeoPoint, distance_m
from mavboat.mavlink import mavlink
from tests.e2e.boat import Boat, GcsClient, MissionWireItem, TruthSample, free_udp_port
from tests.places.places import ACCEPTANCE_RADIUS_M, SYDNEY

pytestmark = pytest.mark.e2e

ROVER_AUTO, ROVER_LOITER = 10, 5
RTL_SEQ = 4
REACH_SLACK_M = 5.0
"""Beyond the radius: the GPS's error, and a message a little late at full speed."""
MISSION_WALL_S = 60.0
"""About 100 s of simulation at --speedup 0: a few seconds of wall time on an idle machine."""
ARM_RETRY_S = 10.0


def _where(sample: TruthSample) -> GeoPoint:
    return GeoPoint(sample.lat_deg, sample.lon_deg)


def test_a_boat_started_south_of_the_equator_sails_its_mission_there(tmp_path: Path):
    port = free_udp_port()
    boat = Boat(tmp_path, speedup=0.0, outputs=(f"udpin:127.0.0.1:{port}",),
                extra=("--home", "-33.7952,150.9983,0,0"))
    client = GcsClient(port)
    items = [MissionWireItem.from_item(item) for item in SYDNEY.mission().items]
    targets = {seq: SYDNEY.square()[seq - 1] for seq in (1, 2, 3)} | {RTL_SEQ: SYDNEY.home}
    reached: list[int] = []
    try:
        start = boat.truth.wait_for(lambda s: s.time_s >= 1.0, 20.0, "1 s of simulation")
        assert distance_m(_where(start), SYDNEY.home) < 1.0, boat.stderr_text()
        client.heartbeat()
        assert client.set_param("FS_GCS_ENABLE", 0) == 0  # no ground-station heartbeats at this pace
        assert client.upload_mission(items) == mavlink.MAV_MISSION_ACCEPTED
        deadline = time.monotonic() + ARM_RETRY_S
        while (result := client.arm()) != mavlink.MAV_RESULT_ACCEPTED:
            assert time.monotonic() < deadline, f"arming refused: result {result}"
            time.sleep(0.2)
        assert client.set_mode(ROVER_AUTO) == mavlink.MAV_RESULT_ACCEPTED
        deadline = time.monotonic() + MISSION_WALL_S
        while RTL_SEQ not in reached:
            msg = client.wait_for("MISSION_ITEM_REACHED", deadline - time.monotonic(), "every MISSION_ITEM_REACHED")
            now = boat.truth.latest()
            assert distance_m(_where(now), targets[msg.seq]) < ACCEPTANCE_RADIUS_M + REACH_SLACK_M, (msg.seq, now)
            reached.append(msg.seq)
        assert reached == [1, 2, 3, RTL_SEQ]
        client.wait_for("HEARTBEAT", 5.0, "a LOITER heartbeat", lambda m: m.custom_mode == ROVER_LOITER)
    finally:
        client.close()
        status = boat.stop()
    assert status == 0, boat.stderr_text()
    assert not boat.leftover
