"""The mission model: frozen items and missions as MAVLink's mission protocol carries them.

An item is one MISSION_ITEM_INT: a MAV_CMD with its frame, four float parameters, x/y as
integers (latitude/longitude in degrees x 1e7 for global frames, raw integers otherwise) and
z as a float. A NaN parameter means "not given", as MAVLink allows for some parameters; NaN
parameters compare equal so that a mission equals itself after a round trip through a file.
Item 0 of a MISSION is home, as ArduPilot and the ground stations treat it.
"""

import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from decimal import ROUND_HALF_EVEN, Decimal

from pymavlink.dialects.v20 import common as mavlink

from mission.errors import MissionError
from mission.frames import is_global_frame
from mission.geodesy import GeoPoint
from mission.mission_type import MissionType

__all__ = [
    "DEG_E7_PER_DEG",
    "Mission",
    "MissionItem",
    "MissionSet",
    "MissionType",
    "degrees_to_e7",
    "e7_to_degrees",
]

DEG_E7_PER_DEG: int = 10_000_000
"""MAVLink's integer encoding of latitude/longitude: degrees x 1e7 (about 1.1 cm)."""


def degrees_to_e7(value_deg: float | str | Decimal) -> int:
    """Degrees to the nearest integer degrees x 1e7 (ties to even).

    Strings and Decimals are converted exactly (``"43.9364450"`` -> 439364450), so a value read
    from a file never picks up binary rounding on the way.

    Raises
    ------
    ValueError
        When the value is not a finite number.
    """
    exact = Decimal(value_deg) if not isinstance(value_deg, float) else Decimal(repr(value_deg))
    if not exact.is_finite():
        raise ValueError(f"{value_deg!r} is not a finite number of degrees")
    return int((exact * DEG_E7_PER_DEG).to_integral_value(rounding=ROUND_HALF_EVEN))


def e7_to_degrees(value_e7: int) -> float:
    """Integer degrees x 1e7 to float64 degrees (the nearest double to the exact value)."""
    return value_e7 / DEG_E7_PER_DEG


def _nan_free(value: float) -> float | None:
    """``value`` with NaN replaced by None, so that two NaN parameters compare equal."""
    return None if math.isnan(value) else value


@dataclass(frozen=True, kw_only=True, eq=False)
class MissionItem:
    """One mission item, as in MISSION_ITEM_INT.

    Attributes
    ----------
    seq : int
        Position in its mission, from 0 (for a MISSION, 0 is home).
    frame : int
        MAV_FRAME (see ``mission.frames``: the ``_INT`` twins of global frames are accepted).
    command : int
        MAV_CMD.
    current : bool
        The MAVLink "current" flag as uploaded (not used to run the mission).
    autocontinue : bool
        The MAVLink "autocontinue" flag as uploaded (ArduPilot, and mavboat, ignore it).
    param1, param2, param3, param4 : float
        Command parameters in the command's own units; NaN means "not given".
    x, y : int
        Latitude, longitude in degrees x 1e7 for global frames; raw integers otherwise.
    z : float
        Altitude in metres (frame-relative); unused by a boat, kept for round trips.
    mission_type : MissionType
        Which list the item belongs to.

    The float fields are converted with ``float()`` on construction, so ints are accepted.
    """

    seq: int
    frame: int
    command: int
    current: bool = False
    autocontinue: bool = True
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: MissionType = MissionType.MISSION

    def __post_init__(self) -> None:
        for name in ("param1", "param2", "param3", "param4", "z"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def _key(self) -> tuple[object, ...]:
        return (
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            _nan_free(self.param1),
            _nan_free(self.param2),
            _nan_free(self.param3),
            _nan_free(self.param4),
            self.x,
            self.y,
            _nan_free(self.z),
            self.mission_type,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @property
    def lat_deg(self) -> float:
        """Latitude in degrees (meaningful for global frames)."""
        return e7_to_degrees(self.x)

    @property
    def lon_deg(self) -> float:
        """Longitude in degrees (meaningful for global frames)."""
        return e7_to_degrees(self.y)

    @property
    def position(self) -> GeoPoint:
        """The item's latitude/longitude as a ``GeoPoint`` (meaningful for global frames)."""
        return GeoPoint(self.lat_deg, self.lon_deg)

    @property
    def is_global(self) -> bool:
        """True when the frame carries latitude/longitude."""
        return is_global_frame(self.frame)

    @property
    def params(self) -> tuple[float, float, float, float]:
        """(param1, param2, param3, param4)."""
        return (self.param1, self.param2, self.param3, self.param4)


@dataclass(frozen=True)
class Mission:
    """One mission list of a single type, in sequence order.

    For a MISSION, item 0 is home. Items must be numbered 0, 1, 2, ... and all belong to
    ``mission_type``; ``Mission.numbered`` builds such a tuple from unnumbered items.

    Raises
    ------
    MissionError
        MAV_MISSION_INVALID_SEQUENCE when an item's seq is not its position, or
        MAV_MISSION_INVALID when an item belongs to another mission type.
    """

    items: tuple[MissionItem, ...]
    mission_type: MissionType = MissionType.MISSION

    def __post_init__(self) -> None:
        for index, item in enumerate(self.items):
            if item.seq != index:
                raise MissionError(
                    mavlink.MAV_MISSION_INVALID_SEQUENCE,
                    item.seq,
                    f"item {index}: seq is {item.seq}",
                    f"item at position {index} carries seq {item.seq}; items must be numbered 0, 1, 2, ...",
                )
            if item.mission_type != self.mission_type:
                raise MissionError(
                    mavlink.MAV_MISSION_INVALID,
                    item.seq,
                    f"item {index}: type {item.mission_type.name}",
                    f"item {index} is a {item.mission_type.name} item in a {self.mission_type.name} list",
                )

    @classmethod
    def empty(cls, mission_type: MissionType = MissionType.MISSION) -> "Mission":
        """A mission with no items (what a clear leaves)."""
        return cls((), mission_type)

    @classmethod
    def numbered(
        cls, items: Iterable[MissionItem], mission_type: MissionType = MissionType.MISSION
    ) -> "Mission":
        """A mission from ``items`` in order, renumbered 0, 1, 2, ... and set to ``mission_type``."""
        return cls(
            tuple(replace(item, seq=index, mission_type=mission_type) for index, item in enumerate(items)),
            mission_type,
        )

    def __len__(self) -> int:
        return len(self.items)

    @property
    def home(self) -> MissionItem | None:
        """Item 0 of a MISSION (home), or None for an empty mission or another type."""
        if self.mission_type != MissionType.MISSION or not self.items:
            return None
        return self.items[0]

    @property
    def home_position(self) -> GeoPoint | None:
        """Home's latitude/longitude, or None when there is no home or it is 0, 0 ("not given")."""
        home = self.home
        if home is None or (home.x == 0 and home.y == 0):
            return None
        return home.position

    def with_home(self, home: MissionItem) -> "Mission":
        """A copy of this MISSION with item 0 replaced by ``home`` (inserted if empty).

        Raises
        ------
        ValueError
            When this is not a MISSION (FENCE and RALLY lists have no home).
        """
        if self.mission_type != MissionType.MISSION:
            raise ValueError(f"a {self.mission_type.name} list has no home item")
        home = replace(home, seq=0, mission_type=MissionType.MISSION)
        return Mission((home, *self.items[1:]), MissionType.MISSION)


@dataclass(frozen=True)
class MissionSet:
    """The lists one file or store holds; None marks a list the source does not carry.

    A QGC WPL file carries one list; a ``.plan`` carries a mission and, when present, a fence
    and rally points. Loading a set replaces only the lists that are not None.
    """

    mission: Mission | None = None
    fence: Mission | None = None
    rally: Mission | None = None
    _by_type: dict[MissionType, Mission | None] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_type = {
            MissionType.MISSION: self.mission,
            MissionType.FENCE: self.fence,
            MissionType.RALLY: self.rally,
        }
        for mission_type, mission in by_type.items():
            if mission is not None and mission.mission_type != mission_type:
                raise ValueError(
                    f"MissionSet.{mission_type.name.lower()} holds a {mission.mission_type.name} list"
                )
        object.__setattr__(self, "_by_type", by_type)

    @classmethod
    def of(cls, *missions: Mission) -> "MissionSet":
        """A set holding each of ``missions`` under its own type.

        Raises
        ------
        ValueError
            When two missions have the same type.
        """
        by_type: dict[MissionType, Mission] = {}
        for mission in missions:
            if mission.mission_type in by_type:
                raise ValueError(f"two {mission.mission_type.name} lists given")
            by_type[mission.mission_type] = mission
        return cls(
            by_type.get(MissionType.MISSION), by_type.get(MissionType.FENCE), by_type.get(MissionType.RALLY)
        )

    def get(self, mission_type: MissionType) -> Mission | None:
        """The list of ``mission_type``, or None when the source does not carry it."""
        return self._by_type[mission_type]

    def present(self) -> tuple[Mission, ...]:
        """The lists carried, in MISSION, FENCE, RALLY order."""
        return tuple(mission for mission in self._by_type.values() if mission is not None)
