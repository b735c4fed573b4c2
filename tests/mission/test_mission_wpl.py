"""QGC WPL 110: round trips, files as other tools write them, errors that name the line."""

import math
import random
from pathlib import Path

import pytest
from pymavlink import mavwp
from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.builders import (
    change_speed_item,
    condition_delay_item,
    do_jump_item,
    fence_circle_item,
    fence_polygon_items,
    fence_return_item,
    home_item,
    rally_item,
    return_to_launch_item,
    set_home_item,
    set_servo_item,
    waypoint_item,
)
from mission.errors import MissionError, MissionFileError
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionType
from mission.lake_vicchio import HOME, POINT_A as A, POINT_B as B, lake_vicchio_mission
from mission.wpl import parse_wpl, read_wpl, write_wpl



def test_the_seed_mission_round_trips() -> None:
    mission = lake_vicchio_mission()
    assert parse_wpl(write_wpl(mission)).mission == mission


def test_every_command_and_nan_parameters_round_trip() -> None:
    mission = Mission.numbered(
        [
            home_item(HOME, alt_m=112.5),
            change_speed_item(1.39),
            waypoint_item(A, hold_time_s=2.5, acceptance_radius_m=math.nan),
            set_servo_item(9, 1900),
            condition_delay_item(0.75),
            set_home_item(None),
            set_home_item(B, alt_m=3.25),
            waypoint_item(B),
            do_jump_item(2, -1),
            return_to_launch_item(),
        ]
    )
    text = write_wpl(mission)
    assert "nan" in text
    assert parse_wpl(text).mission == mission


def test_fence_and_rally_lists_round_trip_and_are_recognised() -> None:
    fence = Mission.numbered(
        [
            *fence_polygon_items([HOME, A, B]),
            fence_circle_item(A, 42.5, inclusion=False),
            fence_return_item(HOME),
        ],
        MissionType.FENCE,
    )
    rally = Mission.numbered([rally_item(A, 5.0), rally_item(B)], MissionType.RALLY)
    assert parse_wpl(write_wpl(fence)).fence == fence
    assert parse_wpl(write_wpl(rally)).rally == rally
    assert parse_wpl(write_wpl(Mission.empty())).mission == Mission.empty()


def test_written_lines_are_twelve_tab_separated_fields_with_a_header() -> None:
    lines = write_wpl(lake_vicchio_mission()).splitlines()
    assert lines[0] == "QGC WPL 110"
    assert lines[1] == "0\t1\t0\t16\t0\t0\t0\t0\t43.9364450\t11.4654000\t0\t1"
    assert lines[6] == "5\t0\t2\t177\t1\t4\t0\t0\t0\t0\t0\t1"
    assert all(len(line.split("\t")) == 12 for line in lines[1:])


def test_coordinates_keep_every_1e7_degree() -> None:
    generator = random.Random(20240611)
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
    mission = Mission.numbered([home_item(HOME), *points])
    read_back = parse_wpl(write_wpl(mission), validate=False).mission
    assert read_back is not None
    assert [(item.x, item.y) for item in read_back.items] == [(item.x, item.y) for item in mission.items]
    assert "\t-0.0000001\t" in write_wpl(
        Mission.numbered([home_item(HOME), waypoint_item(GeoPoint(-1e-7, 10.0))])
    )


def test_the_mavlink_documentation_example_loads() -> None:
    # https://mavlink.io/en/file_formats/ ("QGC WPL <VERSION>" example, tab separated).
    text = (
        "QGC WPL 110\n"
        "0\t1\t0\t16\t0.149999999999999994\t0\t0\t0\t8.54800000000000004\t47.3759999999999977\t550\t1\n"
        "1\t0\t0\t16\t0.149999999999999994\t0\t0\t0\t8.54800000000000004\t47.3759999999999977\t550\t1\n"
        "2\t0\t0\t16\t0.149999999999999994\t0\t0\t0\t8.54800000000000004\t47.3759999999999977\t550\t1\n"
    )
    mission = parse_wpl(text).mission
    assert mission is not None and len(mission) == 3
    second = mission.items[1]
    assert (second.frame, second.command, second.x, second.y, second.z) == (0, 16, 85480000, 473760000, 550.0)
    assert second.param1 == pytest.approx(0.15)


def test_a_mavproxy_style_file_with_comments_spaces_and_crlf_loads() -> None:
    # MAVProxy's "wp save" writes %f fields; Mission Planner ends lines with CRLF and writes
    # its home row with command 0; hand edits use spaces.
    text = (
        "QGC WPL 110\r\n"
        "# saved by hand\r\n"
        "0\t1\t0\t0\t0.000000\t0.000000\t0.000000\t0.000000\t-35.363262\t149.165237\t584.090000\t1\r\n"
        "\r\n"
        "1 0 3 16 5.000000 2.000000 0.000000 0.000000 -35.362938 149.165085 0.000000 1\r\n"
        "2\t0\t3\t178\t1.000000\t1.500000\t-1.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1\r\n"
        "3\t0\t3\t177\t1.000000\t-1.000000\t0.000000\t0.000000\t0.000000\t0.000000\t0.000000\t1\r\n"
    )
    mission = parse_wpl(text).mission
    assert mission is not None
    assert [item.command for item in mission.items] == [
        cmd.NAV_WAYPOINT,
        cmd.NAV_WAYPOINT,
        cmd.DO_CHANGE_SPEED,
        cmd.DO_JUMP,
    ]
    assert (mission.items[0].x, mission.items[0].y) == (-353632620, 1491652370)
    assert mission.items[1].param1 == 5.0 and mission.items[3].param2 == -1.0


def test_a_mavproxy_fence_file_is_read_as_a_fence() -> None:
    text = (
        "QGC WPL 110\n"
        "0\t0\t0\t5001\t3.0\t0\t0\t0\t43.9360\t11.4650\t0\t1\n"
        "1\t0\t0\t5001\t3.0\t0\t0\t0\t43.9370\t11.4650\t0\t1\n"
        "2\t0\t0\t5001\t3.0\t0\t0\t0\t43.9365\t11.4665\t0\t1\n"
        "3\t0\t0\t5003\t25.0\t0\t0\t0\t43.9364\t11.4655\t0\t1\n"
    )
    loaded = parse_wpl(text)
    assert loaded.mission is None and loaded.rally is None
    assert loaded.fence is not None and [item.command for item in loaded.fence.items] == [
        5001,
        5001,
        5001,
        5003,
    ]


def test_pymavlink_reads_what_we_write_and_we_read_what_it_writes(tmp_path: Path) -> None:
    ours = tmp_path / "ours.waypoints"
    ours.write_text(write_wpl(lake_vicchio_mission()))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(ours)) == 7
    for item, theirs in zip(lake_vicchio_mission().items, loader.wpoints, strict=True):
        assert (theirs.seq, theirs.frame, theirs.command) == (item.seq, item.frame, item.command)
        assert theirs.x == pytest.approx(item.lat_deg, abs=1e-9) and theirs.y == pytest.approx(
            item.lon_deg, abs=1e-9
        )
        assert (theirs.param1, theirs.param2) == (item.param1, item.param2)
    theirs_path = tmp_path / "theirs.waypoints"
    loader.save(str(theirs_path))
    mission = read_wpl(theirs_path).mission
    assert mission is not None
    assert [(item.command, item.param1, item.param2) for item in mission.items] == [
        (item.command, item.param1, item.param2) for item in lake_vicchio_mission().items
    ]
    # pymavlink writes 6 decimals: positions agree to its 1e-6 degree.
    for item, original in zip(mission.items, lake_vicchio_mission().items, strict=True):
        assert abs(item.x - original.x) <= 10 and abs(item.y - original.y) <= 10


def test_read_wpl_takes_a_path_or_text(tmp_path: Path) -> None:
    path = tmp_path / "m.waypoints"
    path.write_text(write_wpl(lake_vicchio_mission()))
    assert read_wpl(path).mission == lake_vicchio_mission()
    assert read_wpl(str(path)).mission == lake_vicchio_mission()
    assert read_wpl(write_wpl(lake_vicchio_mission())).mission == lake_vicchio_mission()


def error_for(text: str) -> MissionFileError:
    with pytest.raises(MissionFileError) as caught:
        parse_wpl(text, "trip.waypoints")
    return caught.value


GOOD_HOME = "0\t1\t0\t16\t0\t0\t0\t0\t43.9364450\t11.4654000\t0\t1\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "trip.waypoints: empty file; expected 'QGC WPL 110'"),
        (
            "QGC WPL 100\n",
            "trip.waypoints line 1: unsupported format version 'QGC WPL 100'; only 'QGC WPL 110' is read",
        ),
        ("\n\nwaypoints\n", "trip.waypoints line 3: first line 'waypoints' is not 'QGC WPL 110'"),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16\t0\t0\t0\t43.93\t11.46\t0\t1\n",
            "trip.waypoints line 3: 11 fields, expected 12 (INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 "
            "PARAM3 PARAM4 LAT/X LON/Y ALT/Z AUTOCONTINUE)",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16\tfive\t0\t0\t0\t43.93\t11.46\t0\t1\n",
            "trip.waypoints line 3: PARAM1 'five' is not a number",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16.0\t0\t0\t0\t0\t43.93\t11.46\t0\t1\n",
            "trip.waypoints line 3: COMMAND '16.0' is not an integer",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "2\t0\t3\t16\t0\t0\t0\t0\t43.93\t11.46\t0\t1\n",
            "trip.waypoints line 3: INDEX 2 out of order, expected 1",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16\t0\t0\t0\t0\t43.93\t11.46\t0\t2\n",
            "trip.waypoints line 3: AUTOCONTINUE 2 is not 0 or 1",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16\t0\t0\t0\t0\tnan\t11.46\t0\t1\n",
            "trip.waypoints line 3: LAT/X 'nan' is not a finite number",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t3\t16\t0\t0\t0\t0\t43.93\t999.0\t0\t1\n",
            "trip.waypoints line 3: LON/Y '999.0' does not fit MAVLink's int32",
        ),
        (
            "QGC WPL 110\n" + GOOD_HOME + "1\t0\t2\t177\t1\t2\t0\t0\t0.5\t0\t0\t1\n",
            "trip.waypoints line 3: LAT/X '0.5' must be a whole number in frame 2",
        ),
    ],
)
def test_bad_lines_are_named(text: str, message: str) -> None:
    assert str(error_for(text)) == message


def test_a_refused_item_is_reported_against_its_line_with_the_mission_result() -> None:
    text = (
        "QGC WPL 110\n"
        "# comment lines count too\n" + GOOD_HOME + "1\t0\t3\t16\t0\t0\t0\t0\t43.9364450\t11.4656440\t0\t1\n"
        "2\t0\t2\t177\t9\t4\t0\t0\t0\t0\t0\t1\n"
    )
    error = error_for(text)
    assert error.location == "line 5"
    assert str(error).startswith("trip.waypoints line 5: item 2 (DO_JUMP): jump target 9 does not exist")
    assert isinstance(error.__cause__, MissionError)
    assert error.__cause__.result == mavlink.MAV_MISSION_INVALID_PARAM1
    assert parse_wpl(text, validate=False).mission is not None


def test_a_file_that_cannot_be_read_is_named(tmp_path: Path) -> None:
    with pytest.raises(MissionFileError, match=r"missing\.waypoints: cannot read"):
        read_wpl(tmp_path / "missing.waypoints")
