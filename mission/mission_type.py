"""The three MAVLink mission types (MAV_MISSION_TYPE), kept apart by the mission protocol."""

from enum import IntEnum

from pymavlink.dialects.v20 import common as mavlink


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: which list an item belongs to; values are the MAVLink ones."""

    MISSION = mavlink.MAV_MISSION_TYPE_MISSION
    FENCE = mavlink.MAV_MISSION_TYPE_FENCE
    RALLY = mavlink.MAV_MISSION_TYPE_RALLY
