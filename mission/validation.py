"""Whether a mission item or a whole mission is acceptable, with a precise reason when not.

Every refusal is a ``MissionError`` carrying the MAV_MISSION_RESULT the mission server puts
in MISSION_ACK, the seq at fault and a reason short enough for a STATUSTEXT. Rules follow
ArduPilot Rover where it has one (DO_JUMP to 0 refused, at most 100 DO_JUMPs, home in item
0) and MAVLink common.xml for parameter meanings.
"""

import math
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.commands import CommandKind, command_kind, command_name
from mission.errors import MissionError
from mission.frames import MISSION_FRAME, frame_name, is_global_frame
from mission.geodesy import LocalFrame
from mission.items import DEG_E7_PER_DEG, Mission, MissionItem, MissionType

__all__ = [
    "MAX_DO_JUMPS",
    "MAX_ITEMS",
    "MAX_SPEED_M_S",
    "MissionError",
    "validate_item",
    "validate_mission",
]

MAX_ITEMS: int = 700
"""Most items accepted per mission type (answered with MAV_MISSION_NO_SPACE above it)."""
MAX_DO_JUMPS: int = 100
"""Most DO_JUMP items in one mission (ArduPilot's limit on boards with room for it)."""
MAX_SPEED_M_S: float = 50.0
"""Highest DO_CHANGE_SPEED accepted: far above any small boat, so only typos are refused."""
SERVO_CHANNEL_MAX: int = 32
"""Highest servo output number (ArduPilot SERVO1..SERVO32)."""
SERVO_PWM_RANGE_US: tuple[int, int] = (500, 2500)
"""Accepted DO_SET_SERVO pulse widths in microseconds: hobby servos and ESCs use 1000-2000."""

STATUSTEXT_REASON_LENGTH: int = 50
"""Longest short reason wanted: a STATUSTEXT carries 50 characters in one message."""

_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1
_MAX_SEQ = 65535
_LAT_LIMIT_E7 = 90 * DEG_E7_PER_DEG
_LON_LIMIT_E7 = 180 * DEG_E7_PER_DEG
_PARAM_RESULTS = (
    mavlink.MAV_MISSION_INVALID_PARAM1,
    mavlink.MAV_MISSION_INVALID_PARAM2,
    mavlink.MAV_MISSION_INVALID_PARAM3,
    mavlink.MAV_MISSION_INVALID_PARAM4,
)


def _refuse(result: int, item: MissionItem, reason: str, detail: str | None = None) -> MissionError:
    """A MissionError for ``item`` whose message starts with the item number."""
    message = f"item {item.seq}: {reason}"
    full = f"item {item.seq} ({command_name(item.command)}): {detail or reason}"
    return MissionError(result, item.seq, message, full)


def _param(item: MissionItem, index: int) -> float:
    return item.params[index - 1]


def _require_number(item: MissionItem, index: int, name: str) -> float:
    """param<index> as a float, refusing NaN and infinities (the command needs a number)."""
    value = _param(item, index)
    if not math.isfinite(value):
        raise _refuse(
            _PARAM_RESULTS[index - 1],
            item,
            f"{name} (param{index}) is {value}",
            f"param{index} ({name}) must be a finite number, got {value!r}",
        )
    return value


def _require_at_least(item: MissionItem, index: int, name: str, minimum: float) -> float:
    value = _require_number(item, index, name)
    if value < minimum:
        raise _refuse(
            _PARAM_RESULTS[index - 1],
            item,
            f"{name} (param{index}) {value:g} < {minimum:g}",
            f"param{index} ({name}) must be at least {minimum:g}, got {value!r}",
        )
    return value


def _require_integer(item: MissionItem, index: int, name: str, low: int, high: int) -> int:
    value = _require_number(item, index, name)
    if value != int(value) or not low <= value <= high:
        raise _refuse(
            _PARAM_RESULTS[index - 1],
            item,
            f"{name} (param{index}) {value:g} invalid",
            f"param{index} ({name}) must be a whole number in [{low}, {high}], got {value!r}",
        )
    return int(value)


def _check_position(item: MissionItem, allow_no_position: bool = False) -> None:
    """x/y must be a real latitude/longitude off the poles; 0, 0 only when ``allow_no_position``."""
    if not is_global_frame(item.frame):
        raise _refuse(
            mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
            item,
            f"frame {frame_name(item.frame)} unsupported",
            f"a position needs a global frame (GLOBAL, GLOBAL_RELATIVE_ALT, GLOBAL_TERRAIN_ALT or "
            f"their _INT twins), got frame {item.frame}",
        )
    if not -_LAT_LIMIT_E7 <= item.x <= _LAT_LIMIT_E7:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM5_X,
            item,
            f"latitude {item.lat_deg:.7f} out of range",
            f"latitude must lie in [-90, 90] degrees, got {item.lat_deg:.7f} (x = {item.x})",
        )
    if abs(item.x) == _LAT_LIMIT_E7:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM5_X,
            item,
            f"latitude {item.lat_deg:.0f} is a pole",
            f"latitude {item.lat_deg:.7f} is a pole, where east (and so a heading or a leg) is undefined",
        )
    if not -_LON_LIMIT_E7 <= item.y <= _LON_LIMIT_E7:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM6_Y,
            item,
            f"longitude {item.lon_deg:.7f} out of range",
            f"longitude must lie in [-180, 180] degrees, got {item.lon_deg:.7f} (y = {item.y})",
        )
    if item.x == 0 and item.y == 0 and not allow_no_position:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM5_X,
            item,
            "lat/lon 0,0 (no position)",
            "latitude and longitude are both 0, which ground stations use for 'no position'",
        )


def _check_home(item: MissionItem) -> None:
    if item.command != cmd.NAV_WAYPOINT:
        raise _refuse(
            mavlink.MAV_MISSION_UNSUPPORTED,
            item,
            f"home must be NAV_WAYPOINT, not {command_name(item.command)}",
            f"item 0 of a mission is home and must be NAV_WAYPOINT (16), got {item.command}",
        )
    _check_position(item, allow_no_position=True)


def _check_nav_waypoint(item: MissionItem) -> None:
    _require_at_least(item, 1, "hold time", 0.0)
    if not math.isnan(item.param2):
        _require_at_least(item, 2, "acceptance radius", 0.0)
    _check_position(item)


def _check_loiter_time(item: MissionItem) -> None:
    _require_at_least(item, 1, "loiter time", 0.0)
    _check_position(item)


def _check_loiter_unlim(item: MissionItem) -> None:
    _check_position(item)


def _check_return_to_launch(item: MissionItem) -> None:
    _check_not_position_frame(item)


def _check_not_position_frame(item: MissionItem) -> None:
    """DO and CONDITION items: MISSION frame, or a global frame as Mission Planner writes."""
    if item.frame != MISSION_FRAME and not is_global_frame(item.frame):
        raise _refuse(
            mavlink.MAV_MISSION_UNSUPPORTED_FRAME,
            item,
            f"frame {frame_name(item.frame)} unsupported",
            f"expected frame MISSION (2) or a global frame, got frame {item.frame}",
        )


def _check_do_jump(item: MissionItem) -> None:
    _check_not_position_frame(item)
    _require_integer(item, 1, "jump target", 1, _MAX_SEQ)
    _require_integer(item, 2, "repeat count", -1, _MAX_SEQ)


def _check_change_speed(item: MissionItem) -> None:
    _check_not_position_frame(item)
    speed = _require_number(item, 2, "speed")
    if speed not in (-1.0, -2.0) and not 0.0 <= speed <= MAX_SPEED_M_S:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM2,
            item,
            f"speed (param2) {speed:g} m/s invalid",
            f"param2 (speed) must be -1 (no change), -2 (default) or 0..{MAX_SPEED_M_S:g} m/s, got {speed!r}",
        )


def _check_set_home(item: MissionItem) -> None:
    use_current = _require_integer(item, 1, "use current", 0, 1)
    if use_current == 1:
        _check_not_position_frame(item)
    else:
        _check_position(item)


def _check_set_servo(item: MissionItem) -> None:
    _check_not_position_frame(item)
    _require_integer(item, 1, "servo number", 1, SERVO_CHANNEL_MAX)
    _require_integer(item, 2, "PWM", *SERVO_PWM_RANGE_US)


def _check_condition_delay(item: MissionItem) -> None:
    _check_not_position_frame(item)
    _require_at_least(item, 1, "delay", 0.0)


def _check_polygon_vertex(item: MissionItem) -> None:
    _require_integer(item, 1, "vertex count", 3, MAX_ITEMS)
    _check_position(item)


def _check_fence_circle(item: MissionItem) -> None:
    radius = _require_number(item, 1, "radius")
    if radius <= 0.0:
        raise _refuse(
            mavlink.MAV_MISSION_INVALID_PARAM1,
            item,
            f"radius (param1) {radius:g} m <= 0",
            f"param1 (radius) must be positive metres, got {radius!r}",
        )
    _check_position(item)


_ITEM_CHECKS: dict[int, Callable[[MissionItem], None]] = {
    cmd.NAV_WAYPOINT: _check_nav_waypoint,
    cmd.NAV_LOITER_UNLIM: _check_loiter_unlim,
    cmd.NAV_LOITER_TIME: _check_loiter_time,
    cmd.NAV_RETURN_TO_LAUNCH: _check_return_to_launch,
    cmd.DO_JUMP: _check_do_jump,
    cmd.DO_CHANGE_SPEED: _check_change_speed,
    cmd.DO_SET_HOME: _check_set_home,
    cmd.DO_SET_SERVO: _check_set_servo,
    cmd.CONDITION_DELAY: _check_condition_delay,
    cmd.FENCE_POLYGON_INCLUSION: _check_polygon_vertex,
    cmd.FENCE_POLYGON_EXCLUSION: _check_polygon_vertex,
    cmd.FENCE_CIRCLE_INCLUSION: _check_fence_circle,
    cmd.FENCE_CIRCLE_EXCLUSION: _check_fence_circle,
    cmd.FENCE_RETURN_POINT: _check_position,
    cmd.RALLY_POINT: _check_position,
}


def _check_encoding(item: MissionItem) -> None:
    """Field types and ranges MISSION_ITEM_INT can carry."""
    if isinstance(item.seq, bool) or not isinstance(item.seq, int) or not 0 <= item.seq <= _MAX_SEQ:
        raise MissionError(mavlink.MAV_MISSION_INVALID_SEQUENCE, None, f"seq {item.seq!r} invalid")
    for name, result in (
        ("x", mavlink.MAV_MISSION_INVALID_PARAM5_X),
        ("y", mavlink.MAV_MISSION_INVALID_PARAM6_Y),
    ):
        value = getattr(item, name)
        if isinstance(value, bool) or not isinstance(value, int) or not _INT32_MIN <= value <= _INT32_MAX:
            raise _refuse(result, item, f"{name} {value!r} is not an int32")
    if math.isinf(item.z):
        raise _refuse(mavlink.MAV_MISSION_INVALID_PARAM7, item, f"altitude (z) is {item.z}")


def validate_item(item: MissionItem) -> None:
    """Check one item on its own: command supported for its mission type, frame, parameters.

    Item 0 of a MISSION is home: any NAV_WAYPOINT with a latitude/longitude in range is
    accepted (0, 0 means "no home given" and is replaced by the vehicle).

    Raises
    ------
    MissionError
        MAV_MISSION_UNSUPPORTED for a command a boat does not run (named in the message),
        MAV_MISSION_UNSUPPORTED_FRAME, MAV_MISSION_INVALID_PARAM1..4 for a bad or NaN
        parameter, MAV_MISSION_INVALID_PARAM5_X / PARAM6_Y for a latitude / longitude out of
        range (or at a pole), MAV_MISSION_INVALID_PARAM7 for an infinite altitude.
    """
    _check_encoding(item)
    if item.mission_type == MissionType.MISSION and item.seq == 0:
        _check_home(item)
        return
    if command_kind(item.mission_type, item.command) is None:
        named = f"{command_name(item.command)} ({item.command}) unsupported"
        fits = len(f"item {item.seq}: {named}") <= STATUSTEXT_REASON_LENGTH
        raise _refuse(
            mavlink.MAV_MISSION_UNSUPPORTED,
            item,
            named if fits else f"command {item.command} unsupported",
            f"command {item.command} is not supported in a boat {item.mission_type.name} list",
        )
    _ITEM_CHECKS[item.command](item)


def _successors(mission: Mission, seq: int) -> tuple[int, ...]:
    """Items the sequencer may walk to from the non-NAV item ``seq`` without running a NAV."""
    item = mission.items[seq]
    following = (seq + 1,) if seq + 1 < len(mission.items) else ()
    if item.command != cmd.DO_JUMP:
        return following
    repeat = int(item.param2)
    taken = (int(item.param1),) if repeat != 0 else ()
    return taken + (following if repeat != -1 else ())


def _check_jump_loops(mission: Mission) -> None:
    """Refuse a DO_JUMP cycle that contains no NAV item: the mission could spin forever.

    Depth-first search over the non-NAV items, edges being "walk on" and "jump taken".
    """
    is_nav = [command_kind(MissionType.MISSION, item.command) == CommandKind.NAV for item in mission.items]
    state = [0] * len(mission.items)  # 0 unseen, 1 on the current path, 2 finished
    for root in range(1, len(mission.items)):
        if is_nav[root] or state[root]:
            continue
        stack = [(root, iter(_successors(mission, root)))]
        state[root] = 1
        while stack:
            node, successors = stack[-1]
            following = next(successors, None)
            if following is None:
                state[node] = 2
                stack.pop()
            elif not is_nav[following]:
                if state[following] == 1:
                    path = [seq for seq, _ in stack]
                    cycle = path[path.index(following) :]
                    jump = next(seq for seq in cycle if mission.items[seq].command == cmd.DO_JUMP)
                    raise _refuse(
                        mavlink.MAV_MISSION_INVALID_PARAM1,
                        mission.items[jump],
                        "jump loop has no nav item",
                        f"items {cycle} can loop through DO_JUMP without any NAV command",
                    )
                if state[following] == 0:
                    state[following] = 1
                    stack.append((following, iter(_successors(mission, following))))


def _check_jumps(mission: Mission) -> None:
    jumps = [item for item in mission.items if item.command == cmd.DO_JUMP]
    if len(jumps) > MAX_DO_JUMPS:
        raise _refuse(
            mavlink.MAV_MISSION_NO_SPACE,
            jumps[MAX_DO_JUMPS],
            f"more than {MAX_DO_JUMPS} DO_JUMPs",
            f"{len(jumps)} DO_JUMP items; at most {MAX_DO_JUMPS} are supported",
        )
    for jump in jumps:
        target = int(jump.param1)
        if target == jump.seq:
            raise _refuse(mavlink.MAV_MISSION_INVALID_PARAM1, jump, "DO_JUMP to itself")
        if target >= len(mission.items):
            raise _refuse(
                mavlink.MAV_MISSION_INVALID_PARAM1,
                jump,
                f"DO_JUMP to missing item {target}",
                f"jump target {target} does not exist; the mission has items 0..{len(mission.items) - 1}",
            )
    _check_jump_loops(mission)


def _check_mission_list(mission: Mission) -> None:
    if len(mission.items) <= 1:
        return
    if not any(
        command_kind(MissionType.MISSION, item.command) == CommandKind.NAV for item in mission.items[1:]
    ):
        raise MissionError(
            mavlink.MAV_MISSION_ERROR,
            None,
            "mission has no nav item after home",
            "a mission with items after home needs at least one NAV command (waypoint, loiter, RTL)",
        )
    _check_jumps(mission)


def _polygon_area_m2(vertices: list[MissionItem]) -> float:
    """Signed area of a polygon of global items, by the shoelace formula in a local plane."""
    frame = LocalFrame(vertices[0].lat_deg, vertices[0].lon_deg)
    points = [frame.to_ne(vertex.lat_deg, vertex.lon_deg) for vertex in vertices]
    twice_area = sum(
        north_a * east_b - north_b * east_a
        for (north_a, east_a), (north_b, east_b) in zip(points, points[1:] + points[:1], strict=True)
    )
    return twice_area / 2.0


def _check_fence_list(mission: Mission) -> None:
    items = mission.items
    index = 0
    return_points = 0
    while index < len(items):
        item = items[index]
        if item.command == cmd.FENCE_RETURN_POINT:
            return_points += 1
            if return_points > 1:
                raise _refuse(mavlink.MAV_MISSION_INVALID, item, "more than one fence return point")
        if item.command not in cmd.FENCE_POLYGON_COMMANDS:
            index += 1
            continue
        count = int(item.param1)
        group = items[index : index + count]
        for position, vertex in enumerate(group):
            if vertex.command != item.command or int(vertex.param1) != count:
                raise _refuse(
                    mavlink.MAV_MISSION_INVALID_PARAM1,
                    item,
                    f"polygon has {position} of {count} vertices",
                    f"polygon starting at item {item.seq} declares {count} vertices but item "
                    f"{vertex.seq} does not continue it",
                )
        if len(group) < count:
            raise _refuse(
                mavlink.MAV_MISSION_INVALID_PARAM1,
                item,
                f"polygon has {len(group)} of {count} vertices",
                f"polygon from item {item.seq} declares {count} vertices; the list ends after {len(group)}",
            )
        if abs(_polygon_area_m2(list(group))) < 1e-6:
            raise _refuse(
                mavlink.MAV_MISSION_INVALID_PARAM1,
                item,
                "polygon encloses no area",
                f"the {count} vertices from item {item.seq} are collinear or repeated",
            )
        index += count


def validate_mission(mission: Mission) -> None:
    """Check a whole list: every item, then the rules that need the whole list.

    MISSION: at most ``MAX_ITEMS`` items; at least one NAV item after home when there is
    anything after home; every DO_JUMP targets an existing item other than 0 and itself; at
    most ``MAX_DO_JUMPS`` DO_JUMPs; no DO_JUMP cycle without a NAV item. FENCE: polygons are
    runs of exactly param1 vertices of one kind (param1 >= 3) enclosing an area; at most one
    return point. RALLY: every point global (checked per item).

    Raises
    ------
    MissionError
        The first fault found, with its MAV_MISSION_RESULT.
    """
    if len(mission.items) > MAX_ITEMS:
        raise MissionError(
            mavlink.MAV_MISSION_NO_SPACE,
            MAX_ITEMS,
            f"only {MAX_ITEMS} items are supported",
            f"the {mission.mission_type.name} list has {len(mission.items)} items; at most {MAX_ITEMS} fit",
        )
    for item in mission.items:
        validate_item(item)
    if mission.mission_type == MissionType.MISSION:
        _check_mission_list(mission)
    elif mission.mission_type == MissionType.FENCE:
        _check_fence_list(mission)
