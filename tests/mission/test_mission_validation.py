"""Every refusal kind, with the MAV_MISSION_RESULT the mission server will send."""

import dataclasses
import math

import pytest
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
    loiter_time_item,
    loiter_unlimited_item,
    rally_item,
    return_to_launch_item,
    set_home_item,
    set_servo_item,
    waypoint_item,
)
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionType
from mission.lake_vicchio import HOME, POINT_A as A, POINT_B as B, POINT_C as C, lake_vicchio_mission
from mission.validation import MAX_DO_JUMPS, MAX_ITEMS, MissionError, validate_item, validate_mission



def mission_of(*items: MissionItem) -> Mission:
    return Mission.numbered([home_item(HOME), *items])


def refusal(mission: Mission) -> MissionError:
    with pytest.raises(MissionError) as caught:
        validate_mission(mission)
    return caught.value


def test_the_shipped_example_and_every_supported_command_are_accepted() -> None:
    validate_mission(lake_vicchio_mission())
    validate_mission(
        mission_of(
            change_speed_item(1.5),
            waypoint_item(A, hold_time_s=3.0, acceptance_radius_m=math.nan),
            set_servo_item(9, 1900),
            condition_delay_item(2.0),
            set_home_item(None),
            set_home_item(B),
            loiter_time_item(B, 30.0),
            do_jump_item(2, -1),
            loiter_unlimited_item(C),
            return_to_launch_item(),
        )
    )
    validate_mission(Mission.empty())
    validate_mission(Mission.numbered([home_item(GeoPoint(0.0, 0.0))]))


BAD_ITEMS = [
    pytest.param(
        MissionItem(seq=0, frame=3, command=mavlink.MAV_CMD_NAV_TAKEOFF, x=439364450, y=114656440),
        mavlink.MAV_MISSION_UNSUPPORTED,
        "NAV_TAKEOFF (22) unsupported",
        id="command-a-boat-does-not-run",
    ),
    pytest.param(
        MissionItem(
            seq=0, frame=0, command=cmd.FENCE_CIRCLE_INCLUSION, param1=50.0, x=439364450, y=114656440
        ),
        mavlink.MAV_MISSION_UNSUPPORTED,
        "command 5003 unsupported",
        id="fence-command-in-a-mission",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), x=910000000),
        mavlink.MAV_MISSION_INVALID_PARAM5_X,
        "latitude 91.0000000 out of range",
        id="latitude-out-of-range",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), y=-1800000001),
        mavlink.MAV_MISSION_INVALID_PARAM6_Y,
        "longitude -180.0000001 out of range",
        id="longitude-out-of-range",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), x=0, y=0),
        mavlink.MAV_MISSION_INVALID_PARAM5_X,
        "lat/lon 0,0 (no position)",
        id="waypoint-without-position",
    ),
    pytest.param(
        waypoint_item(A, hold_time_s=math.nan),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "hold time (param1) is nan",
        id="nan-hold-time",
    ),
    pytest.param(
        waypoint_item(A, hold_time_s=-1.0),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "hold time (param1) -1 < 0",
        id="negative-hold-time",
    ),
    pytest.param(
        waypoint_item(A, acceptance_radius_m=-2.0),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "acceptance radius (param2) -2 < 0",
        id="negative-acceptance-radius",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), frame=mavlink.MAV_FRAME_LOCAL_NED),
        mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
        "frame LOCAL_NED unsupported",
        id="waypoint-in-a-local-frame",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), x=1.5),
        mavlink.MAV_MISSION_INVALID_PARAM5_X,
        "x 1.5 is not an int32",
        id="latitude-not-an-integer",
    ),
    pytest.param(
        dataclasses.replace(waypoint_item(A), z=math.inf),
        mavlink.MAV_MISSION_INVALID_PARAM7,
        "altitude (z) is inf",
        id="infinite-altitude",
    ),
    pytest.param(
        loiter_time_item(A, math.nan),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "loiter time (param1) is nan",
        id="nan-loiter-time",
    ),
    pytest.param(
        dataclasses.replace(return_to_launch_item(), frame=mavlink.MAV_FRAME_BODY_FRD),
        mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
        "frame BODY_FRD unsupported",
        id="rtl-in-a-body-frame",
    ),
    pytest.param(
        do_jump_item(1, -2),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "repeat count (param2) -2 invalid",
        id="jump-repeat-below-forever",
    ),
    pytest.param(
        dataclasses.replace(do_jump_item(1, 2), param1=1.5),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "jump target (param1) 1.5 invalid",
        id="jump-target-not-whole",
    ),
    pytest.param(
        change_speed_item(-3.0),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "speed (param2) -3 m/s invalid",
        id="negative-speed",
    ),
    pytest.param(
        change_speed_item(math.nan),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "speed (param2) is nan",
        id="nan-speed",
    ),
    pytest.param(
        change_speed_item(75.0),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "speed (param2) 75 m/s invalid",
        id="speed-beyond-any-boat",
    ),
    pytest.param(
        set_servo_item(0, 1500),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "servo number (param1) 0 invalid",
        id="servo-zero",
    ),
    pytest.param(
        set_servo_item(9, 3000),
        mavlink.MAV_MISSION_INVALID_PARAM2,
        "PWM (param2) 3000 invalid",
        id="servo-pwm-out-of-range",
    ),
    pytest.param(
        dataclasses.replace(set_home_item(None), param1=2.0),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "use current (param1) 2 invalid",
        id="set-home-use-current-not-boolean",
    ),
    pytest.param(
        dataclasses.replace(set_home_item(A), x=0, y=0),
        mavlink.MAV_MISSION_INVALID_PARAM5_X,
        "lat/lon 0,0 (no position)",
        id="set-home-without-position",
    ),
    pytest.param(
        dataclasses.replace(set_home_item(A), frame=mavlink.MAV_FRAME_MISSION),
        mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
        "frame MISSION unsupported",
        id="set-home-position-in-mission-frame",
    ),
    pytest.param(
        condition_delay_item(-1.0),
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "delay (param1) -1 < 0",
        id="negative-delay",
    ),
]


@pytest.mark.parametrize(("item", "result", "reason"), BAD_ITEMS)
def test_each_bad_item_is_refused_with_its_result(item: MissionItem, result: int, reason: str) -> None:
    mission = mission_of(waypoint_item(B), item, return_to_launch_item())
    error = refusal(mission)
    assert error.result == result
    assert error.seq == 2
    assert error.message == f"item 2: {reason}"
    assert len(error.message) <= 50
    assert error.detail.startswith("item 2 (")
    with pytest.raises(MissionError):
        validate_item(mission.items[2])


def test_home_must_be_a_waypoint_with_a_position_in_range() -> None:
    jump_home = Mission.numbered([do_jump_item(1, 1), waypoint_item(A)])
    error = refusal(jump_home)
    assert (error.result, error.seq, error.message) == (
        mavlink.MAV_MISSION_UNSUPPORTED,
        0,
        "item 0: home must be NAV_WAYPOINT, not DO_JUMP",
    )
    far_home = Mission.numbered([dataclasses.replace(home_item(HOME), y=1900000000), waypoint_item(A)])
    assert refusal(far_home).result == mavlink.MAV_MISSION_INVALID_PARAM6_Y


def test_home_accepts_any_waypoint_parameters_and_no_position() -> None:
    odd_home = dataclasses.replace(home_item(GeoPoint(0.0, 0.0)), param1=math.nan, param4=-7.0)
    validate_mission(Mission.numbered([odd_home, waypoint_item(A)]))


@pytest.mark.parametrize(
    ("target", "reason"),
    [
        (9, "item 2: DO_JUMP to missing item 9"),
        (0, "item 2: jump target (param1) 0 invalid"),
        (2, "item 2: DO_JUMP to itself"),
    ],
)
def test_do_jump_must_target_an_existing_item_other_than_home_and_itself(target: int, reason: str) -> None:
    error = refusal(mission_of(waypoint_item(A), do_jump_item(target, 1), waypoint_item(B)))
    assert (error.result, error.seq, error.message) == (mavlink.MAV_MISSION_INVALID_PARAM1, 2, reason)


def test_a_jump_loop_without_a_nav_item_is_refused() -> None:
    # 1 A, 2 servo, 3 DO_JUMP(2, forever): the boat would spin through 2-3 without moving.
    error = refusal(mission_of(waypoint_item(A), set_servo_item(9, 1500), do_jump_item(2, -1)))
    assert (error.result, error.seq, error.message) == (
        mavlink.MAV_MISSION_INVALID_PARAM1,
        3,
        "item 3: jump loop has no nav item",
    )


def test_a_loop_of_forward_and_backward_jumps_around_nav_items_is_refused() -> None:
    # 2 jumps over the waypoints to 5, and 5 jumps back to 2 forever: no NAV ever runs.
    mission = mission_of(
        waypoint_item(A), do_jump_item(5, 3), waypoint_item(B), waypoint_item(C), do_jump_item(2, -1)
    )
    error = refusal(mission)
    assert error.result == mavlink.MAV_MISSION_INVALID_PARAM1
    assert error.message.endswith("jump loop has no nav item")


def test_nested_and_forward_jumps_with_nav_items_are_accepted() -> None:
    validate_mission(
        mission_of(
            waypoint_item(A),
            waypoint_item(B),
            do_jump_item(2, 1),
            do_jump_item(6, 1),
            waypoint_item(C),
            do_jump_item(1, 2),
        )
    )


def test_a_mission_of_do_items_only_is_refused() -> None:
    error = refusal(mission_of(set_servo_item(9, 1500), change_speed_item(2.0)))
    assert (error.result, error.seq, error.message) == (
        mavlink.MAV_MISSION_ERROR,
        None,
        "mission has no nav item after home",
    )


def test_too_many_items_is_no_space() -> None:
    mission = mission_of(*[waypoint_item(A) for _ in range(MAX_ITEMS)])
    error = refusal(mission)
    assert error.result == mavlink.MAV_MISSION_NO_SPACE
    assert error.message == f"only {MAX_ITEMS} items are supported"
    validate_mission(mission_of(*[waypoint_item(A) for _ in range(MAX_ITEMS - 1)]))


def test_too_many_do_jumps_is_no_space() -> None:
    jumps = [do_jump_item(1, 1) for _ in range(MAX_DO_JUMPS + 1)]
    error = refusal(mission_of(waypoint_item(A), *jumps))
    assert error.result == mavlink.MAV_MISSION_NO_SPACE
    assert error.seq == 2 + MAX_DO_JUMPS


def fence(*items: MissionItem) -> Mission:
    return Mission.numbered(items, MissionType.FENCE)


def test_a_fence_of_polygons_circles_and_a_return_point_is_accepted() -> None:
    validate_mission(
        fence(
            *fence_polygon_items([A, B, C]),
            *fence_polygon_items([HOME, A, B, C], inclusion=False),
            fence_circle_item(HOME, 80.0),
            fence_circle_item(B, 5.0, inclusion=False),
            fence_return_item(HOME),
        )
    )


def test_a_polygon_that_stops_short_of_its_vertex_count_is_refused() -> None:
    short = fence(*fence_polygon_items([A, B, C, HOME])[:3], fence_circle_item(HOME, 80.0))
    error = refusal(short)
    assert (error.result, error.seq, error.message) == (
        mavlink.MAV_MISSION_INVALID_PARAM1,
        0,
        "item 0: polygon has 3 of 4 vertices",
    )
    truncated = fence(*fence_polygon_items([A, B, C, HOME])[:2])
    assert refusal(truncated).message == "item 0: polygon has 2 of 4 vertices"


def test_polygons_need_three_vertices_and_an_area() -> None:
    two = fence(*fence_polygon_items([A, B]))
    assert refusal(two).message == "item 0: vertex count (param1) 2 invalid"
    collinear = fence(
        *fence_polygon_items([GeoPoint(43.9, 11.4), GeoPoint(43.91, 11.41), GeoPoint(43.92, 11.42)])
    )
    assert refusal(collinear).message == "item 0: polygon encloses no area"


def test_fence_circle_radius_and_single_return_point() -> None:
    error = refusal(fence(fence_circle_item(A, 0.0)))
    assert (error.result, error.message) == (
        mavlink.MAV_MISSION_INVALID_PARAM1,
        "item 0: radius (param1) 0 m <= 0",
    )
    error = refusal(fence(fence_return_item(A), fence_return_item(B)))
    assert (error.result, error.seq) == (mavlink.MAV_MISSION_INVALID, 1)


def test_rally_points_must_be_global_and_rally_only() -> None:
    validate_mission(Mission.numbered([rally_item(A), rally_item(B)], MissionType.RALLY))
    local = Mission.numbered(
        [dataclasses.replace(rally_item(A), frame=mavlink.MAV_FRAME_MISSION)], MissionType.RALLY
    )
    assert refusal(local).result == mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    waypoint = Mission.numbered([waypoint_item(A)], MissionType.RALLY)
    assert refusal(waypoint).message == "item 0: NAV_WAYPOINT (16) unsupported"
