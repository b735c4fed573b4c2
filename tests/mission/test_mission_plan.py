"""QGroundControl .plan: round trips, a plan as QGC writes it, errors that name the item."""

import json
import math
import random
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.builders import (
    condition_delay_item,
    do_jump_item,
    fence_circle_item,
    fence_polygon_items,
    fence_return_item,
    home_item,
    rally_item,
    return_to_launch_item,
    set_servo_item,
    waypoint_item,
)
from mission.errors import MissionError, MissionFileError
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionSet, MissionType
from mission.lake_vicchio import HOME, POINT_A as A, POINT_B as B, POINT_C as C, lake_vicchio_mission
from mission.plan import parse_plan, read_plan, write_plan



def full_set() -> MissionSet:
    mission = Mission.numbered(
        [
            home_item(HOME, alt_m=120.5),
            waypoint_item(A, hold_time_s=5.0, acceptance_radius_m=math.nan),
            set_servo_item(9, 1900),
            condition_delay_item(2.5),
            waypoint_item(B),
            do_jump_item(1, 3),
            return_to_launch_item(),
        ]
    )
    fence = Mission.numbered(
        [
            *fence_polygon_items([HOME, A, B, C]),
            *fence_polygon_items([A, B, C], inclusion=False),
            fence_circle_item(HOME, 150.0),
            fence_circle_item(B, 4.5, inclusion=False),
            fence_return_item(HOME, 2.0),
        ],
        MissionType.FENCE,
    )
    rally = Mission.numbered([rally_item(A, 10.0), rally_item(C, 0.0)], MissionType.RALLY)
    return MissionSet(mission, fence, rally)


def test_mission_fence_and_rally_round_trip() -> None:
    missions = full_set()
    assert parse_plan(write_plan(missions)) == missions


def test_the_seed_mission_round_trips_alone() -> None:
    missions = MissionSet(lake_vicchio_mission())
    assert parse_plan(write_plan(missions)) == missions


def test_the_written_plan_has_qgc_structure() -> None:
    document = json.loads(write_plan(full_set()))
    assert (document["fileType"], document["version"]) == ("Plan", 1)
    mission = document["mission"]
    assert mission["version"] == 2 and mission["firmwareType"] == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert mission["plannedHomePosition"] == [43.936445, 11.4654, 120.5]
    first = mission["items"][0]
    assert first == {
        "autoContinue": True,
        "command": 16,
        "doJumpId": 1,
        "frame": 3,
        "params": [5, None, 0, 0, 43.936445, 11.465644, 0],
        "type": "SimpleItem",
    }
    jump = mission["items"][4]
    assert (jump["command"], jump["params"][:2]) == (cmd.DO_JUMP, [1, 3])
    fence = document["geoFence"]
    assert fence["version"] == 2 and len(fence["polygons"]) == 2 and len(fence["circles"]) == 2
    assert fence["polygons"][1]["inclusion"] is False
    assert fence["circles"][0] == {
        "circle": {"center": [43.936445, 11.4654], "radius": 150.0},
        "inclusion": True,
        "version": 1,
    }
    assert fence["breachReturn"] == [43.936445, 11.4654, 2]
    assert document["rallyPoints"] == {
        "points": [[43.936445, 11.465644, 10], [43.936105, 11.465644, 0]],
        "version": 2,
    }


QGC_PLAN = """{
    "fileType": "Plan",
    "geoFence": {
        "circles": [
            {"circle": {"center": [47.39756763610029, 8.544649762407738], "radius": 319.85},
             "inclusion": true, "version": 1}
        ],
        "polygons": [
            {"inclusion": true, "version": 1,
             "polygon": [[47.39807773798406, 8.543834631785785], [47.39983519888905, 8.550024648373267],
                         [47.39641100087146, 8.54499282423751], [47.395590322265186, 8.539435808992085]]}
        ],
        "version": 2
    },
    "groundStation": "QGroundControl",
    "mission": {
        "cruiseSpeed": 15,
        "firmwareType": 3,
        "globalPlanAltitudeMode": 1,
        "hoverSpeed": 5,
        "items": [
            {"AMSLAltAboveTerrain": null, "Altitude": 50, "AltitudeMode": 1, "autoContinue": true,
             "command": 16, "doJumpId": 10, "frame": 3,
             "params": [0, 0, 0, null, 47.3985099, 8.5451002, 50], "type": "SimpleItem"},
            {"autoContinue": true, "command": 178, "doJumpId": 20, "frame": 2,
             "params": [1, 1.5, -1, 0, 0, 0, 0], "type": "SimpleItem"},
            {"AMSLAltAboveTerrain": null, "Altitude": 50, "AltitudeMode": 1, "autoContinue": true,
             "command": 16, "doJumpId": 30, "frame": 3,
             "params": [3, 0, 0, null, 47.3977419, 8.5465, 50], "type": "SimpleItem"},
            {"autoContinue": true, "command": 177, "doJumpId": 40, "frame": 2,
             "params": [10, 2, 0, 0, 0, 0, 0], "type": "SimpleItem"}
        ],
        "plannedHomePosition": [47.3977419, 8.545594, 487.989],
        "vehicleType": 10,
        "version": 2
    },
    "rallyPoints": {
        "points": [[47.39760401, 8.5509154, 50], [47.39902017, 8.54263274, 50]],
        "version": 2
    },
    "version": 1
}
"""


def test_a_plan_as_qgroundcontrol_writes_it_loads() -> None:
    # Structure and sample values from QGroundControl's "Plan File Format" page, with jump
    # ids that are not the sequence numbers.
    missions = parse_plan(QGC_PLAN)
    mission, fence, rally = missions.mission, missions.fence, missions.rally
    assert mission is not None and fence is not None and rally is not None
    home = mission.items[0]
    assert (home.command, home.frame, home.x, home.y, home.z) == (
        cmd.NAV_WAYPOINT,
        0,
        473977419,
        85455940,
        487.989,
    )
    assert [item.command for item in mission.items] == [16, 16, 178, 16, 177]
    assert mission.items[1].x == 473985099 and math.isnan(mission.items[1].param4)
    jump = mission.items[4]
    assert (jump.param1, jump.param2) == (1.0, 2.0)  # doJumpId 10 is item 1
    assert [item.command for item in fence.items] == [5001] * 4 + [5003]
    assert fence.items[0].param1 == 4.0 and fence.items[4].param1 == 319.85
    assert fence.items[4].x == 473975676
    assert [(item.x, item.y, item.z) for item in rally.items] == [
        (473976040, 85509154, 50.0),
        (473990202, 85426327, 50.0),
    ]


def test_a_plan_without_fence_or_rally_leaves_them_out() -> None:
    document = json.loads(QGC_PLAN)
    del document["geoFence"], document["rallyPoints"]
    missions = parse_plan(json.dumps(document))
    assert missions.mission is not None and missions.fence is None and missions.rally is None


def test_coordinates_keep_every_1e7_degree() -> None:
    generator = random.Random(7)
    points = [
        MissionItem(
            seq=0,
            frame=3,
            command=16,
            x=generator.randint(-900000000, 900000000),
            y=generator.randint(-1800000000, 1800000000),
        )
        for _ in range(300)
    ]
    mission = Mission.numbered([home_item(GeoPoint(-33.8688197, 151.2092955)), *points])
    read_back = parse_plan(write_plan(MissionSet(mission)), validate=False).mission
    assert read_back is not None
    assert [(item.x, item.y) for item in read_back.items] == [(item.x, item.y) for item in mission.items]


def edited(change: str, replacement: str) -> str:
    assert change in QGC_PLAN
    return QGC_PLAN.replace(change, replacement)


def error_for(text: str) -> MissionFileError:
    with pytest.raises(MissionFileError) as caught:
        parse_plan(text, "lake.plan")
    return caught.value


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{ not json", "lake.plan line 1: not valid JSON: Expecting property name enclosed in double quotes"),
        (
            edited('"fileType": "Plan"', '"fileType": "Mission"'),
            "lake.plan fileType: expected 'Plan', got \"Mission\"",
        ),
        (
            edited('    "version": 1\n}', '    "version": 2\n}'),
            "lake.plan top level.version: version 2 not supported (expected 1)",
        ),
        (
            edited(
                '"type": "SimpleItem"},\n            {"autoContinue": true, "command": 178',
                '"type": "ComplexItem", "complexItemType": "survey"},\n'
                '            {"autoContinue": true, "command": 178',
            ),
            "lake.plan mission.items[0]: ComplexItem 'survey' not supported; use simple waypoints",
        ),
        (
            edited("[1, 1.5, -1, 0, 0, 0, 0]", "[1, 1.5, -1, 0, 0, 0]"),
            "lake.plan mission.items[1].params: expected 7 values, got 6",
        ),
        (
            edited("[1, 1.5, -1, 0, 0, 0, 0]", '[1, "fast", -1, 0, 0, 0, 0]'),
            'lake.plan mission.items[1].params[1]: expected a number, got "fast"',
        ),
        (
            edited("[10, 2, 0, 0, 0, 0, 0]", "[11, 2, 0, 0, 0, 0, 0]"),
            "lake.plan mission.items[3].params[0]: DO_JUMP to doJumpId 11, which no item has",
        ),
        (
            edited('"doJumpId": 30', '"doJumpId": 20'),
            "lake.plan mission.items[2].doJumpId: doJumpId 20 already used",
        ),
        (
            edited('"command": 178, "doJumpId": 20, "frame": 2,', '"doJumpId": 20, "frame": 2,'),
            "lake.plan mission.items[1]: missing key 'command'",
        ),
        (
            edited('"autoContinue": true, "command": 177', '"autoContinue": 1, "command": 177'),
            "lake.plan mission.items[3].autoContinue: expected true or false, got 1",
        ),
        (
            edited("[47.3977419, 8.545594, 487.989]", "[47.3977419, 8.545594]"),
            "lake.plan mission.plannedHomePosition: expected 3 values, got 2",
        ),
        (
            edited('"version": 2\n    },\n    "groundStation"', '"version": 1\n    },\n    "groundStation"'),
            "lake.plan geoFence.version: version 1 not supported (expected 2)",
        ),
        (
            edited(
                "8.550024648373267],\n                         [47.39641100087146, 8.54499282423751], "
                "[47.395590322265186, 8.539435808992085]",
                "8.550024648373267]",
            ),
            "lake.plan geoFence.polygons[0].polygon: 2 vertices; a polygon needs at least 3",
        ),
        (
            edited("[47.39902017, 8.54263274, 50]", "[47.39902017, 8.54263274]"),
            "lake.plan rallyPoints.points[1]: expected 3 values, got 2",
        ),
    ],
)
def test_bad_plans_name_the_place(text: str, message: str) -> None:
    assert str(error_for(text)).startswith(message)


def test_a_refused_item_is_reported_against_its_plan_item_with_the_mission_result() -> None:
    error = error_for(
        edited("[0, 0, 0, null, 47.3985099, 8.5451002, 50]", "[0, 0, 0, null, 97.3985099, 8.5451002, 50]")
    )
    assert error.location == "mission.items[0]"
    assert "latitude must lie in [-90, 90] degrees" in str(error)
    assert isinstance(error.__cause__, MissionError)
    assert error.__cause__.result == mavlink.MAV_MISSION_INVALID_PARAM5_X
    fence_error = error_for(edited('"radius": 319.85', '"radius": -1'))
    assert fence_error.location == "geoFence.circles[0]"


def test_read_plan_takes_a_path_or_text(tmp_path: Path) -> None:
    path = tmp_path / "lake.plan"
    path.write_text(write_plan(full_set()))
    assert read_plan(path) == full_set()
    assert read_plan(write_plan(full_set())) == full_set()
    with pytest.raises(MissionFileError, match="cannot read"):
        read_plan(path.with_name("missing.plan"))


def test_writing_needs_a_mission_and_finite_numbers() -> None:
    with pytest.raises(ValueError, match="needs a mission"):
        write_plan(MissionSet(fence=Mission.empty(MissionType.FENCE)))
    infinite = Mission.numbered([home_item(HOME), waypoint_item(A, hold_time_s=math.inf)])
    with pytest.raises(MissionFileError, match="cannot be written"):
        write_plan(MissionSet(infinite))
