"""The shipped Lake Vicchio example, and loading a file of either format."""

from pathlib import Path

import pytest

from mission import lake_vicchio
from mission.errors import MissionFileError
from mission.files import load_mission_file
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionSet, MissionType
from mission.lake_vicchio import EXAMPLES_DIRECTORY, PLAN_FILE_NAME, WPL_FILE_NAME, lake_vicchio_mission
from mission.plan import write_plan
from mission.wpl import write_wpl

SHIPPED_WPL = EXAMPLES_DIRECTORY / WPL_FILE_NAME
SHIPPED_PLAN = EXAMPLES_DIRECTORY / PLAN_FILE_NAME


def test_the_example_is_the_seed_mission() -> None:
    mission = lake_vicchio_mission()
    seed_points = [
        GeoPoint(43.936445, 11.465400),
        GeoPoint(43.936445, 11.465644),
        GeoPoint(43.936275, 11.465941),
        GeoPoint(43.936105, 11.465644),
        GeoPoint(43.936275, 11.465347),
    ]
    assert [item.position for item in mission.items[:5]] == seed_points
    assert [(item.param1, item.param2) for item in mission.items[1:5]] == [(5.0, 2.0)] * 4
    jump = mission.items[5]
    assert (jump.command, jump.param1, jump.param2) == (177, 1.0, 4.0)  # 5 cycles
    assert mission.items[6].command == 20 and len(mission) == 7


def test_the_shipped_files_are_what_the_writers_produce() -> None:
    assert SHIPPED_WPL.read_text(encoding="utf-8") == lake_vicchio.lake_vicchio_wpl()
    assert SHIPPED_PLAN.read_text(encoding="utf-8") == lake_vicchio.lake_vicchio_plan()


def test_the_shipped_files_load_as_the_example(tmp_path: Path) -> None:
    from_wpl = load_mission_file(SHIPPED_WPL)
    from_plan = load_mission_file(SHIPPED_PLAN)
    assert from_wpl.mission == lake_vicchio_mission() == from_plan.mission
    assert from_wpl.fence is None and from_wpl.rally is None
    assert from_plan.fence == Mission.empty(MissionType.FENCE) and from_plan.rally == Mission.empty(
        MissionType.RALLY
    )


def test_write_examples_regenerates_identical_files(tmp_path: Path) -> None:
    wpl_path, plan_path = lake_vicchio.write_examples(tmp_path)
    assert wpl_path.read_bytes() == SHIPPED_WPL.read_bytes()
    assert plan_path.read_bytes() == SHIPPED_PLAN.read_bytes()
    assert lake_vicchio.main([str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / WPL_FILE_NAME).read_bytes() == SHIPPED_WPL.read_bytes()


def test_the_content_decides_the_format_before_the_extension(tmp_path: Path) -> None:
    plan_as_text = tmp_path / "mission.txt"
    plan_as_text.write_text(write_plan(MissionSet(lake_vicchio_mission())))
    assert load_mission_file(plan_as_text).mission == lake_vicchio_mission()
    wpl_as_plan = tmp_path / "mission.plan"
    wpl_as_plan.write_text(write_wpl(lake_vicchio_mission()))
    assert load_mission_file(wpl_as_plan).mission == lake_vicchio_mission()


def test_the_extension_decides_when_the_content_cannot(tmp_path: Path) -> None:
    broken_plan = tmp_path / "broken.plan"
    broken_plan.write_text("[1, 2")
    with pytest.raises(MissionFileError, match=r"broken\.plan line 1: not valid JSON"):
        load_mission_file(broken_plan)
    broken_wpl = tmp_path / "broken.waypoints"
    broken_wpl.write_text("QGC WPL 120\n")
    with pytest.raises(MissionFileError, match=r"broken\.waypoints line 1: unsupported format version"):
        load_mission_file(broken_wpl)


def test_an_unknown_format_or_missing_file_is_refused(tmp_path: Path) -> None:
    notes = tmp_path / "notes.md"
    notes.write_text("# not a mission\n")
    with pytest.raises(MissionFileError, match="unknown mission format"):
        load_mission_file(notes)
    with pytest.raises(MissionFileError, match="cannot read"):
        load_mission_file(tmp_path / "absent.waypoints")
