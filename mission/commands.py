"""The MAV_CMD values mavboat runs, per mission type, and what kind of command each is.

A boat MISSION runs NAV commands (they move the boat and finish on arrival or after a time),
DO commands (instant actions) and CONDITION commands (they hold back the DO commands after
them), as ArduPilot's AP_Mission does. FENCE and RALLY missions carry geometry only.
Sources: ArduPilot ``Rover/mode_auto.cpp`` and ``AP_Mission.cpp`` (research:
ardupilot-rover.md section 1.3), MAVLink common.xml for parameter meanings.
"""

from enum import Enum

from pymavlink.dialects.v20 import common as mavlink

from mission.mission_type import MissionType


class CommandKind(Enum):
    """How the sequencer treats a command."""

    NAV = "nav"
    """Moves the boat; the mission waits for it to finish."""
    DO = "do"
    """An instant action, run while the NAV command after it is active."""
    CONDITION = "condition"
    """Holds back the DO commands after it until its condition is met."""
    JUMP = "jump"
    """DO_JUMP: changes which item comes next; never "runs" by itself."""
    GEOMETRY = "geometry"
    """A fence vertex, fence circle, fence return point or rally point."""


NAV_WAYPOINT: int = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_UNLIM: int = mavlink.MAV_CMD_NAV_LOITER_UNLIM
NAV_LOITER_TIME: int = mavlink.MAV_CMD_NAV_LOITER_TIME
NAV_RETURN_TO_LAUNCH: int = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
DO_JUMP: int = mavlink.MAV_CMD_DO_JUMP
DO_CHANGE_SPEED: int = mavlink.MAV_CMD_DO_CHANGE_SPEED
DO_SET_HOME: int = mavlink.MAV_CMD_DO_SET_HOME
DO_SET_SERVO: int = mavlink.MAV_CMD_DO_SET_SERVO
CONDITION_DELAY: int = mavlink.MAV_CMD_CONDITION_DELAY
FENCE_RETURN_POINT: int = mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT
FENCE_POLYGON_INCLUSION: int = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
FENCE_POLYGON_EXCLUSION: int = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
FENCE_CIRCLE_INCLUSION: int = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
FENCE_CIRCLE_EXCLUSION: int = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RALLY_POINT: int = mavlink.MAV_CMD_NAV_RALLY_POINT

FENCE_POLYGON_COMMANDS: frozenset[int] = frozenset({FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION})
FENCE_CIRCLE_COMMANDS: frozenset[int] = frozenset({FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION})

_KINDS: dict[MissionType, dict[int, CommandKind]] = {
    MissionType.MISSION: {
        NAV_WAYPOINT: CommandKind.NAV,
        NAV_LOITER_UNLIM: CommandKind.NAV,
        NAV_LOITER_TIME: CommandKind.NAV,
        NAV_RETURN_TO_LAUNCH: CommandKind.NAV,
        DO_JUMP: CommandKind.JUMP,
        DO_CHANGE_SPEED: CommandKind.DO,
        DO_SET_HOME: CommandKind.DO,
        DO_SET_SERVO: CommandKind.DO,
        CONDITION_DELAY: CommandKind.CONDITION,
    },
    MissionType.FENCE: {
        FENCE_RETURN_POINT: CommandKind.GEOMETRY,
        FENCE_POLYGON_INCLUSION: CommandKind.GEOMETRY,
        FENCE_POLYGON_EXCLUSION: CommandKind.GEOMETRY,
        FENCE_CIRCLE_INCLUSION: CommandKind.GEOMETRY,
        FENCE_CIRCLE_EXCLUSION: CommandKind.GEOMETRY,
    },
    MissionType.RALLY: {
        RALLY_POINT: CommandKind.GEOMETRY,
    },
}

POSITIONED_COMMANDS: frozenset[int] = frozenset(
    {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME}
    | set(_KINDS[MissionType.FENCE])
    | set(_KINDS[MissionType.RALLY])
)
"""Commands whose x/y must be a real latitude/longitude (DO_SET_HOME only when param1 = 0)."""


def supported_commands(mission_type: MissionType) -> frozenset[int]:
    """The MAV_CMD values accepted in a mission of ``mission_type``."""
    return frozenset(_KINDS[mission_type])


def command_kind(mission_type: MissionType, command: int) -> CommandKind | None:
    """The kind of ``command`` in a mission of ``mission_type``, or None when it is unsupported."""
    return _KINDS[mission_type].get(command)


def command_name(command: int) -> str:
    """Short name of a MAV_CMD for messages (``NAV_WAYPOINT``), or ``CMD_<n>`` when unknown."""
    entry = mavlink.enums["MAV_CMD"].get(command)
    if entry is None or entry.name.endswith("ENUM_END"):
        return f"CMD_{command}"
    return entry.name.removeprefix("MAV_CMD_")


def infer_mission_type(commands: set[int]) -> MissionType:
    """Guess the mission type of a file from its commands: all fence -> FENCE, all rally -> RALLY.

    Anything else (including an empty set) is a MISSION; a MISSION holding fence commands is
    then refused by validation with the command named.
    """
    for mission_type in (MissionType.FENCE, MissionType.RALLY):
        if commands and commands <= supported_commands(mission_type):
            return mission_type
    return MissionType.MISSION
