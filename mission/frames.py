"""MAV_FRAME values a mission item may use, grouped by meaning.

MAVLink has two spellings for each global frame: the original one and an ``_INT`` twin
introduced for MISSION_ITEM_INT. In MISSION_ITEM_INT both carry latitude and longitude as
integers in degrees x 1e7, so the pairs (GLOBAL 0, GLOBAL_INT 5), (GLOBAL_RELATIVE_ALT 3,
GLOBAL_RELATIVE_ALT_INT 6) and (GLOBAL_TERRAIN_ALT 10, GLOBAL_TERRAIN_ALT_INT 11) mean the
same thing. MAVSDK and MAVProxy send frame 3 even inside MISSION_ITEM_INT, so both members
of a pair are accepted everywhere (research: gcs-interop.md section 6).
"""

from pymavlink.dialects.v20 import common as mavlink

GLOBAL_FRAMES: frozenset[int] = frozenset(
    {
        mavlink.MAV_FRAME_GLOBAL,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
"""Frames whose x/y are latitude/longitude in degrees x 1e7."""

MISSION_FRAME: int = mavlink.MAV_FRAME_MISSION
"""Frame 2: the item is not a position; x/y are raw integers (DO and CONDITION commands)."""

_CANONICAL: dict[int, int] = {
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}


def is_global_frame(frame: int) -> bool:
    """Return True when ``frame`` carries latitude/longitude (any of the six global frames)."""
    return frame in GLOBAL_FRAMES


def canonical_frame(frame: int) -> int:
    """Map an ``_INT`` global frame to its original twin (5 -> 0, 6 -> 3, 11 -> 10); others unchanged."""
    return _CANONICAL.get(frame, frame)


def same_frame(frame_a: int, frame_b: int) -> bool:
    """Return True when two frames mean the same thing (equal, or the two members of a pair)."""
    return canonical_frame(frame_a) == canonical_frame(frame_b)


def frame_name(frame: int) -> str:
    """Short name of a MAV_FRAME value for messages (``GLOBAL_RELATIVE_ALT``), or its number."""
    entry = mavlink.enums["MAV_FRAME"].get(frame)
    if entry is None or entry.name.endswith("ENUM_END"):
        return str(frame)
    return entry.name.removeprefix("MAV_FRAME_")
