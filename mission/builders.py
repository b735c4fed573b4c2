"""Constructors for the items mavboat uses, and the seed's "A-B-C-D x N cycles" mission.

Items come out unnumbered (seq 0); ``Mission.numbered`` numbers them. Positions are
``GeoPoint`` degrees, converted here to MAVLink's degrees x 1e7. Frames are the ones QGC
and MAVProxy write: GLOBAL for home, GLOBAL_RELATIVE_ALT for positions, MISSION otherwise.
"""

from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionType, degrees_to_e7

_POSITION_FRAME = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
_MISSION_FRAME = mavlink.MAV_FRAME_MISSION


def _positioned(command: int, position: GeoPoint, **params: float) -> MissionItem:
    return MissionItem(
        seq=0,
        frame=_POSITION_FRAME,
        command=command,
        x=degrees_to_e7(position.lat_deg),
        y=degrees_to_e7(position.lon_deg),
        **params,
    )


def home_item(position: GeoPoint, alt_m: float = 0.0) -> MissionItem:
    """Item 0 of a MISSION: home as a NAV_WAYPOINT in frame GLOBAL (altitude AMSL, metres)."""
    return MissionItem(
        seq=0,
        frame=mavlink.MAV_FRAME_GLOBAL,
        command=cmd.NAV_WAYPOINT,
        current=True,
        x=degrees_to_e7(position.lat_deg),
        y=degrees_to_e7(position.lon_deg),
        z=alt_m,
    )


def waypoint_item(
    position: GeoPoint, hold_time_s: float = 0.0, acceptance_radius_m: float = 0.0
) -> MissionItem:
    """NAV_WAYPOINT: go to ``position``, wait ``hold_time_s``; radius 0 means WP_RADIUS."""
    return _positioned(cmd.NAV_WAYPOINT, position, param1=hold_time_s, param2=acceptance_radius_m)


def loiter_time_item(position: GeoPoint, loiter_time_s: float) -> MissionItem:
    """NAV_LOITER_TIME: go to ``position`` and station-keep for ``loiter_time_s`` seconds."""
    return _positioned(cmd.NAV_LOITER_TIME, position, param1=loiter_time_s)


def loiter_unlimited_item(position: GeoPoint) -> MissionItem:
    """NAV_LOITER_UNLIM: go to ``position`` and station-keep until told otherwise."""
    return _positioned(cmd.NAV_LOITER_UNLIM, position)


def return_to_launch_item() -> MissionItem:
    """NAV_RETURN_TO_LAUNCH: go home."""
    return MissionItem(seq=0, frame=_MISSION_FRAME, command=cmd.NAV_RETURN_TO_LAUNCH)


def do_jump_item(target_seq: int, repeat: int) -> MissionItem:
    """DO_JUMP to ``target_seq``, taken ``repeat`` times (-1 forever): the body runs repeat + 1 times."""
    return MissionItem(
        seq=0, frame=_MISSION_FRAME, command=cmd.DO_JUMP, param1=float(target_seq), param2=float(repeat)
    )


def change_speed_item(speed_m_s: float) -> MissionItem:
    """DO_CHANGE_SPEED to ``speed_m_s`` over ground (param1 = 1, ground speed)."""
    return MissionItem(
        seq=0, frame=_MISSION_FRAME, command=cmd.DO_CHANGE_SPEED, param1=1.0, param2=speed_m_s, param3=-1.0
    )


def set_servo_item(channel: int, pwm_us: int) -> MissionItem:
    """DO_SET_SERVO: servo output ``channel`` (1-based) to ``pwm_us`` microseconds."""
    return MissionItem(
        seq=0, frame=_MISSION_FRAME, command=cmd.DO_SET_SERVO, param1=float(channel), param2=float(pwm_us)
    )


def set_home_item(position: GeoPoint | None, alt_m: float = 0.0) -> MissionItem:
    """DO_SET_HOME at ``position``, or at the boat's position when ``position`` is None."""
    if position is None:
        return MissionItem(seq=0, frame=_MISSION_FRAME, command=cmd.DO_SET_HOME, param1=1.0)
    return MissionItem(
        seq=0,
        frame=mavlink.MAV_FRAME_GLOBAL,
        command=cmd.DO_SET_HOME,
        x=degrees_to_e7(position.lat_deg),
        y=degrees_to_e7(position.lon_deg),
        z=alt_m,
    )


def condition_delay_item(delay_s: float) -> MissionItem:
    """CONDITION_DELAY: hold back the DO items after it for ``delay_s`` seconds."""
    return MissionItem(seq=0, frame=_MISSION_FRAME, command=cmd.CONDITION_DELAY, param1=delay_s)


def cycle_mission(
    home: GeoPoint,
    points: Sequence[GeoPoint],
    cycles: int,
    hold_time_s: float,
    acceptance_radius_m: float,
) -> Mission:
    """The seed's mission: visit ``points`` in order ``cycles`` times, holding at each, then go home.

    Items: 0 home, 1..n the points (NAV_WAYPOINT, param1 hold, param2 radius), then
    DO_JUMP(1, cycles - 1) when cycles > 1, then NAV_RETURN_TO_LAUNCH.

    Raises
    ------
    ValueError
        When there are no points or ``cycles`` < 1.
    """
    if not points:
        raise ValueError("a cycle mission needs at least one point")
    if cycles < 1:
        raise ValueError(f"cycles must be at least 1, got {cycles}")
    items = [home_item(home)]
    items.extend(waypoint_item(point, hold_time_s, acceptance_radius_m) for point in points)
    if cycles > 1:
        items.append(do_jump_item(1, cycles - 1))
    items.append(return_to_launch_item())
    return Mission.numbered(items, MissionType.MISSION)


def fence_polygon_items(vertices: Sequence[GeoPoint], inclusion: bool = True) -> list[MissionItem]:
    """The vertex items of one fence polygon (param1 = vertex count), inclusion or exclusion."""
    command = cmd.FENCE_POLYGON_INCLUSION if inclusion else cmd.FENCE_POLYGON_EXCLUSION
    return [
        MissionItem(
            seq=0,
            frame=mavlink.MAV_FRAME_GLOBAL,
            command=command,
            param1=float(len(vertices)),
            x=degrees_to_e7(vertex.lat_deg),
            y=degrees_to_e7(vertex.lon_deg),
            mission_type=MissionType.FENCE,
        )
        for vertex in vertices
    ]


def fence_circle_item(centre: GeoPoint, radius_m: float, inclusion: bool = True) -> MissionItem:
    """A fence circle of ``radius_m`` metres around ``centre``, inclusion or exclusion."""
    return MissionItem(
        seq=0,
        frame=mavlink.MAV_FRAME_GLOBAL,
        command=cmd.FENCE_CIRCLE_INCLUSION if inclusion else cmd.FENCE_CIRCLE_EXCLUSION,
        param1=radius_m,
        x=degrees_to_e7(centre.lat_deg),
        y=degrees_to_e7(centre.lon_deg),
        mission_type=MissionType.FENCE,
    )


def fence_return_item(position: GeoPoint, alt_m: float = 0.0) -> MissionItem:
    """The fence return point (where a breach sends the boat)."""
    return MissionItem(
        seq=0,
        frame=mavlink.MAV_FRAME_GLOBAL,
        command=cmd.FENCE_RETURN_POINT,
        x=degrees_to_e7(position.lat_deg),
        y=degrees_to_e7(position.lon_deg),
        z=alt_m,
        mission_type=MissionType.FENCE,
    )


def rally_item(position: GeoPoint, alt_m: float = 0.0) -> MissionItem:
    """A rally point (frame GLOBAL_RELATIVE_ALT, as QGC uploads them)."""
    return MissionItem(
        seq=0,
        frame=_POSITION_FRAME,
        command=cmd.RALLY_POINT,
        x=degrees_to_e7(position.lat_deg),
        y=degrees_to_e7(position.lon_deg),
        z=alt_m,
        mission_type=MissionType.RALLY,
    )
