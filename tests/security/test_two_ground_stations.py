"""Two MAVProxys on two links of one ``mavboat sitl``: both watch the boat, either drives it.

Both use MAVProxy's default ids (255/230): the boat tells them apart by their links, answers
each on its own, and keeps one mission transfer to the link that started it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.e2e.boat import ROOT, Boat, MavProxy

pytestmark = [pytest.mark.e2e, pytest.mark.slow]  # two MAVProxys: about 12 s (-m slow)

WAYPOINTS_FILE = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"


@pytest.fixture(scope="module")
def two_stations(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[MavProxy, MavProxy]]:
    workdir: Path = tmp_path_factory.mktemp("two_gcs")
    boat = Boat(workdir, speedup=3.0)
    stations: list[MavProxy] = []
    try:
        for name, port in (("first", boat.gcs_port), ("second", boat.sdk_port)):
            place = workdir / name
            place.mkdir()
            stations.append(MavProxy(port, place))
        for station in stations:
            station.expect(r"Detected vehicle 1:1")
            station.expect(r"Received (\d+) parameters", timeout_s=30.0)
        yield stations[0], stations[1]
    finally:
        for station in stations:
            station.close()
        boat.stop()


def test_one_drives_and_the_other_sees_the_mode_change(two_stations) -> None:
    first, second = two_stations
    first.send("mode hold")
    first.expect(r"Mode HOLD|HOLD>")
    second.expect(r"Mode HOLD|HOLD>")
    second.send("mode manual")
    second.expect(r"Mode MANUAL|MANUAL>")
    first.expect(r"Mode MANUAL|MANUAL>")


def test_one_uploads_a_mission_and_the_other_reads_it_back(two_stations) -> None:
    first, second = two_stations
    first.send(f"wp load {WAYPOINTS_FILE}")
    first.expect(r"Sent all 7 waypoints")
    second.send("wp list")
    second.expect(r"Requesting 7 waypoints")
    second.expect(r"^177 2 .* p1=1\.0 p2=4\.0")  # the DO_JUMP the first one sent: 4 more cycles
    second.expect(r"^20 2 ")  # and the return home at the end
