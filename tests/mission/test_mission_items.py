"""The frozen mission model: encoding of degrees, equality with NaN, numbering, home, sets."""

import dataclasses
import math
from decimal import Decimal

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mission.builders import do_jump_item, home_item, rally_item, waypoint_item
from mission.errors import MissionError
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionSet, MissionType, degrees_to_e7, e7_to_degrees


def test_mission_type_values_are_mavlinks() -> None:
    assert MissionType.MISSION == mavlink.MAV_MISSION_TYPE_MISSION == 0
    assert MissionType.FENCE == mavlink.MAV_MISSION_TYPE_FENCE == 1
    assert MissionType.RALLY == mavlink.MAV_MISSION_TYPE_RALLY == 2


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("43.9364450", 439364450),
        (43.936445, 439364450),
        (Decimal("-35.3632621"), -353632621),
        ("11.46540004", 114654000),
        ("0.00000005", 0),  # exactly half a unit: ties to even
        ("0.00000015", 2),
        (-179.9999999, -1799999999),
        (0.1, 1000000),
    ],
)
def test_degrees_to_e7_is_exact_for_decimal_text(value: object, expected: int) -> None:
    assert degrees_to_e7(value) == expected


@pytest.mark.parametrize("value", [math.nan, math.inf, "nan", "-inf"])
def test_degrees_to_e7_refuses_non_finite_values(value: object) -> None:
    with pytest.raises(ValueError, match="not a finite number"):
        degrees_to_e7(value)


def test_e7_to_degrees_is_the_nearest_double() -> None:
    assert e7_to_degrees(439364450) == 43.936445
    assert e7_to_degrees(-1) == -1e-7


def test_items_with_nan_parameters_compare_equal() -> None:
    first = MissionItem(seq=1, frame=3, command=16, param3=math.nan, param4=float("nan"), z=math.nan)
    second = MissionItem(seq=1, frame=3, command=16, param3=float("nan"), param4=math.nan, z=float("nan"))
    assert first == second
    assert hash(first) == hash(second)
    assert first != dataclasses.replace(second, param4=0.0)


def test_item_floats_are_converted_and_the_item_is_frozen() -> None:
    item = MissionItem(seq=0, frame=3, command=16, param1=5, z=2)
    assert isinstance(item.param1, float) and item.param1 == 5.0
    assert isinstance(item.z, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        item.param1 = 3.0  # type: ignore[misc]


def test_item_position_helpers_decode_degrees_e7() -> None:
    item = waypoint_item(GeoPoint(43.936275, 11.465941))
    assert item.x == 439362750 and item.y == 114659410
    assert item.lat_deg == 43.936275 and item.lon_deg == 11.465941
    assert item.position == GeoPoint(43.936275, 11.465941)
    assert item.is_global


def test_mission_refuses_items_out_of_sequence() -> None:
    items = (home_item(GeoPoint(1.0, 2.0)), dataclasses.replace(waypoint_item(GeoPoint(1.0, 2.1)), seq=2))
    with pytest.raises(MissionError) as caught:
        Mission(items)
    assert caught.value.result == mavlink.MAV_MISSION_INVALID_SEQUENCE
    assert caught.value.seq == 2


def test_mission_refuses_items_of_another_type() -> None:
    items = (home_item(GeoPoint(1.0, 2.0)), dataclasses.replace(rally_item(GeoPoint(1.0, 2.1)), seq=1))
    with pytest.raises(MissionError) as caught:
        Mission(items)
    assert caught.value.result == mavlink.MAV_MISSION_INVALID
    assert "RALLY" in caught.value.message


def test_numbered_renumbers_and_sets_the_type() -> None:
    mission = Mission.numbered(
        [home_item(GeoPoint(1.0, 2.0)), waypoint_item(GeoPoint(1.0, 2.1)), do_jump_item(1, 2)]
    )
    assert [item.seq for item in mission.items] == [0, 1, 2]
    assert all(item.mission_type == MissionType.MISSION for item in mission.items)
    assert len(mission) == 3


def test_home_is_item_zero_and_zero_zero_means_no_home() -> None:
    mission = Mission.numbered([home_item(GeoPoint(43.5, 11.25)), waypoint_item(GeoPoint(43.5, 11.26))])
    assert mission.home == mission.items[0]
    assert mission.home_position == GeoPoint(43.5, 11.25)
    no_home = mission.with_home(home_item(GeoPoint(0.0, 0.0)))
    assert no_home.home_position is None
    assert no_home.items[1] == mission.items[1]
    assert Mission.empty().home is None
    assert Mission.empty(MissionType.RALLY).home is None


def test_with_home_inserts_into_an_empty_mission_and_refuses_other_types() -> None:
    mission = Mission.empty().with_home(dataclasses.replace(home_item(GeoPoint(5.0, 6.0)), seq=7))
    assert len(mission) == 1 and mission.home is not None and mission.home.seq == 0
    with pytest.raises(ValueError, match="no home"):
        Mission.empty(MissionType.FENCE).with_home(home_item(GeoPoint(5.0, 6.0)))


def test_mission_set_holds_each_list_under_its_type() -> None:
    mission = Mission.numbered([home_item(GeoPoint(1.0, 2.0))])
    rally = Mission.numbered([rally_item(GeoPoint(1.0, 2.0))], MissionType.RALLY)
    missions = MissionSet.of(rally, mission)
    assert missions.mission == mission and missions.rally == rally and missions.fence is None
    assert missions.get(MissionType.RALLY) == rally
    assert missions.present() == (mission, rally)
    with pytest.raises(ValueError, match="two MISSION"):
        MissionSet.of(mission, mission)
    with pytest.raises(ValueError, match="holds a RALLY"):
        MissionSet(mission=rally)
