"""Mission files at every place: negative and antimeridian coordinates through QGC WPL 110 and
``.plan`` and back, to the 1e-7 degree MAVLink carries."""

from __future__ import annotations

import pytest

from mission.builders import fence_circle_item, fence_polygon_items, fence_return_item, rally_item
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionSet, MissionType
from mission.plan import parse_plan, write_plan
from mission.wpl import parse_wpl, write_wpl
from tests.places.places import PLACES, TAVEUNI, TITICACA, offset, square_about

MERIDIAN = GeoPoint(TAVEUNI.lat_deg, 180.0)


def _coordinates(mission: Mission) -> list[tuple[int, int]]:
    return [(item.x, item.y) for item in mission.items]


@pytest.mark.parametrize("place", PLACES, ids=[place.name for place in PLACES])
def test_a_place_s_mission_reads_back_from_wpl_and_plan_unchanged(place):
    mission = place.mission()
    from_wpl = parse_wpl(write_wpl(mission)).mission
    from_plan = parse_plan(write_plan(MissionSet(mission))).mission
    assert from_wpl.items == mission.items
    assert _coordinates(from_plan) == _coordinates(mission)
    assert [item.command for item in from_plan.items] == [item.command for item in mission.items]


def test_wpl_writes_southern_and_western_degrees_with_their_sign():
    text = write_wpl(TITICACA.mission())
    home_line = text.splitlines()[1].split("\t")
    assert home_line[8:10] == ["-15.8000000", "-69.4000000"]
    assert parse_wpl(text.replace("-69.4000000", "-69.4000001")).mission.items[0].y == -694000001


def test_a_fence_and_rally_points_across_the_meridian_read_back_from_plan():
    fence = Mission.numbered(
        [*fence_polygon_items(square_about(MERIDIAN, 15.0)), fence_circle_item(offset(MERIDIAN, 0.0, 5.0), 12.0),
         fence_return_item(offset(MERIDIAN, 0.0, -5.0))], MissionType.FENCE)
    rally = Mission.numbered([rally_item(GeoPoint(MERIDIAN.lat_deg, -180.0)), rally_item(offset(MERIDIAN, 3.0, 3.0))],
                             MissionType.RALLY)
    missions = parse_plan(write_plan(MissionSet(TAVEUNI.mission(), fence, rally)))
    assert _coordinates(missions.fence) == _coordinates(fence)
    assert _coordinates(missions.rally) == _coordinates(rally)
    assert {item.y > 0 for item in missions.fence.items} == {True, False}  # both sides kept
