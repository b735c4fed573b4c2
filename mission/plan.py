"""QGroundControl ``.plan`` files: mission, geofence and rally points in one JSON document.

Format (QGroundControl developer guide, "Plan File Format"): ``fileType`` "Plan",
``version`` 1; ``mission`` (version 2) with ``plannedHomePosition`` [lat, lon, alt AMSL] and
``items``; optional ``geoFence`` (version 2: ``polygons``, ``circles``, ``breachReturn``) and
``rallyPoints`` (version 2: ``points`` [lat, lon, alt]).

Each ``SimpleItem`` is one MISSION_ITEM: ``command``, ``frame``, ``params`` (param1..4, then
latitude, longitude, altitude; ``null`` = NaN), ``autoContinue`` and ``doJumpId``. DO_JUMP's
param1 in a plan names the target's ``doJumpId``; it is mapped to a sequence number on
reading and back on writing (mavboat writes doJumpId = seq). The planned home becomes item
0. ``ComplexItem`` (survey, corridor and structure scans) is refused: QGC expands those into
waypoints only when it uploads them. A plan does not carry MAVLink's "current" flag: on
reading, home is marked current and nothing else. Numbers are read exactly
(latitude/longitude to the 1e-7 degree MAVLink carries).
"""

import json
import math
import os
from collections.abc import Callable
from dataclasses import replace
from decimal import Decimal
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink

from mission import commands as cmd
from mission.builders import fence_circle_item, fence_polygon_items, fence_return_item, rally_item
from mission.errors import MissionError, MissionFileError
from mission.frames import is_global_frame
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionItem, MissionSet, MissionType, degrees_to_e7, e7_to_degrees
from mission.validation import validate_mission

PLAN_FILE_VERSION: int = 1
PLAN_MISSION_VERSION: int = 2
PLAN_GEOFENCE_VERSION: int = 2
PLAN_RALLY_VERSION: int = 2
_SHAPE_VERSION = 1
_GROUND_STATION = "mavboat"

Json = dict[str, object]


class _Reader:
    """Typed access to parsed JSON, raising MissionFileError that names the key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, location: str, reason: str) -> MissionFileError:
        return MissionFileError(reason, source=self.source, location=location)

    def obj(self, value: object, location: str) -> Json:
        if not isinstance(value, dict):
            raise self.fail(location, f"expected an object, got {type(value).__name__}")
        return value

    def key(self, parent: Json, key: str, location: str) -> object:
        if key not in parent:
            raise self.fail(location, f"missing key {key!r}")
        return parent[key]

    def array(self, value: object, location: str, length: int | None = None) -> list[object]:
        if not isinstance(value, list):
            raise self.fail(location, f"expected an array, got {type(value).__name__}")
        if length is not None and len(value) != length:
            raise self.fail(location, f"expected {length} values, got {len(value)}")
        return value

    def number(self, value: object, location: str) -> Decimal:
        if isinstance(value, bool) or not isinstance(value, (int, Decimal)):
            raise self.fail(location, f"expected a number, got {json.dumps(value, default=str)}")
        return Decimal(value)

    def optional_number(self, value: object, location: str) -> Decimal | None:
        return None if value is None else self.number(value, location)

    def integer(self, value: object, location: str) -> int:
        number = self.number(value, location)
        if number != number.to_integral_value():
            raise self.fail(location, f"expected a whole number, got {number}")
        return int(number)

    def boolean(self, value: object, location: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(location, f"expected true or false, got {json.dumps(value, default=str)}")
        return value

    def version(self, parent: Json, location: str, expected: int) -> None:
        found = self.integer(self.key(parent, "version", location), f"{location}.version")
        if found != expected:
            raise self.fail(f"{location}.version", f"version {found} not supported (expected {expected})")

    def lat_lon(self, value: object, location: str, length: int = 2) -> tuple[GeoPoint, Decimal | None]:
        """[lat, lon] or [lat, lon, alt] as a GeoPoint (exact degrees kept via e7) and altitude."""
        values = self.array(value, location, length)
        lat = self.number(values[0], f"{location}[0]")
        lon = self.number(values[1], f"{location}[1]")
        alt = self.number(values[2], f"{location}[2]") if length == 3 else None
        point = GeoPoint(e7_to_degrees(degrees_to_e7(lat)), e7_to_degrees(degrees_to_e7(lon)))
        return point, alt


def _float(value: Decimal | None) -> float:
    return math.nan if value is None else float(value)


def _coordinate(reader: _Reader, value: Decimal | None, frame: int, location: str) -> int:
    if value is None:
        return 0
    if is_global_frame(frame):
        return degrees_to_e7(value)
    if value != value.to_integral_value():
        raise reader.fail(location, f"expected a whole number in frame {frame}, got {value}")
    return int(value)


def _simple_item(reader: _Reader, raw: Json, seq: int, location: str) -> tuple[MissionItem, int | None]:
    """The item and its doJumpId (None when the file gives none)."""
    command = reader.integer(reader.key(raw, "command", location), f"{location}.command")
    frame = reader.integer(reader.key(raw, "frame", location), f"{location}.frame")
    params_raw = reader.array(reader.key(raw, "params", location), f"{location}.params", 7)
    params = [
        reader.optional_number(value, f"{location}.params[{index}]") for index, value in enumerate(params_raw)
    ]
    autocontinue = reader.boolean(raw.get("autoContinue", True), f"{location}.autoContinue")
    jump_id = raw.get("doJumpId")
    do_jump_id = None if jump_id is None else reader.integer(jump_id, f"{location}.doJumpId")
    item = MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        autocontinue=autocontinue,
        param1=_float(params[0]),
        param2=_float(params[1]),
        param3=_float(params[2]),
        param4=_float(params[3]),
        x=_coordinate(reader, params[4], frame, f"{location}.params[4]"),
        y=_coordinate(reader, params[5], frame, f"{location}.params[5]"),
        z=_float(params[6]),
    )
    return item, do_jump_id


def _resolve_jumps(
    reader: _Reader, items: list[MissionItem], jump_ids: dict[int, int], locations: list[str]
) -> None:
    """Replace each DO_JUMP's param1 (a doJumpId) by the target's sequence number."""
    for index, item in enumerate(items):
        if item.command != cmd.DO_JUMP or not math.isfinite(item.param1):
            continue
        target_seq = jump_ids.get(int(item.param1)) if item.param1.is_integer() else None
        if target_seq is None:
            raise reader.fail(
                f"{locations[index]}.params[0]", f"DO_JUMP to doJumpId {item.param1:g}, which no item has"
            )
        items[index] = replace(item, param1=float(target_seq))


def _read_mission(reader: _Reader, raw: Json) -> tuple[Mission, list[str]]:
    reader.version(raw, "mission", PLAN_MISSION_VERSION)
    home_point, home_alt = reader.lat_lon(
        reader.key(raw, "plannedHomePosition", "mission"), "mission.plannedHomePosition", 3
    )
    home = MissionItem(
        seq=0,
        frame=mavlink.MAV_FRAME_GLOBAL,
        command=cmd.NAV_WAYPOINT,
        current=True,
        x=degrees_to_e7(home_point.lat_deg),
        y=degrees_to_e7(home_point.lon_deg),
        z=_float(home_alt),
    )
    items = [home]
    locations = ["mission.plannedHomePosition"]
    jump_ids: dict[int, int] = {}
    for index, value in enumerate(reader.array(reader.key(raw, "items", "mission"), "mission.items")):
        location = f"mission.items[{index}]"
        entry = reader.obj(value, location)
        kind = entry.get("type")
        if kind == "ComplexItem":
            name = entry.get("complexItemType", "unknown")
            raise reader.fail(location, f"ComplexItem {name!r} not supported; use simple waypoints")
        if kind != "SimpleItem":
            raise reader.fail(
                f"{location}.type", f"expected 'SimpleItem', got {json.dumps(kind, default=str)}"
            )
        seq = len(items)
        item, do_jump_id = _simple_item(reader, entry, seq, location)
        jump_id = seq if do_jump_id is None else do_jump_id
        if jump_id in jump_ids:
            raise reader.fail(f"{location}.doJumpId", f"doJumpId {jump_id} already used")
        jump_ids[jump_id] = seq
        items.append(item)
        locations.append(location)
    _resolve_jumps(reader, items, jump_ids, locations)
    return Mission(tuple(items), MissionType.MISSION), locations


def _read_fence(reader: _Reader, raw: Json) -> tuple[Mission, list[str]]:
    reader.version(raw, "geoFence", PLAN_GEOFENCE_VERSION)
    items: list[MissionItem] = []
    locations: list[str] = []
    for index, value in enumerate(reader.array(raw.get("polygons", []), "geoFence.polygons")):
        location = f"geoFence.polygons[{index}]"
        polygon = reader.obj(value, location)
        inclusion = reader.boolean(reader.key(polygon, "inclusion", location), f"{location}.inclusion")
        vertices_raw = reader.array(reader.key(polygon, "polygon", location), f"{location}.polygon")
        if len(vertices_raw) < 3:
            raise reader.fail(
                f"{location}.polygon", f"{len(vertices_raw)} vertices; a polygon needs at least 3"
            )
        vertices = [
            reader.lat_lon(vertex, f"{location}.polygon[{k}]")[0] for k, vertex in enumerate(vertices_raw)
        ]
        items.extend(fence_polygon_items(vertices, inclusion))
        locations.extend(f"{location}.polygon[{k}]" for k in range(len(vertices)))
    for index, value in enumerate(reader.array(raw.get("circles", []), "geoFence.circles")):
        location = f"geoFence.circles[{index}]"
        circle_entry = reader.obj(value, location)
        inclusion = reader.boolean(reader.key(circle_entry, "inclusion", location), f"{location}.inclusion")
        circle = reader.obj(reader.key(circle_entry, "circle", location), f"{location}.circle")
        centre, _ = reader.lat_lon(
            reader.key(circle, "center", f"{location}.circle"), f"{location}.circle.center"
        )
        radius = reader.number(
            reader.key(circle, "radius", f"{location}.circle"), f"{location}.circle.radius"
        )
        items.append(fence_circle_item(centre, float(radius), inclusion))
        locations.append(location)
    if "breachReturn" in raw:
        point, alt = reader.lat_lon(raw["breachReturn"], "geoFence.breachReturn", 3)
        items.append(fence_return_item(point, _float(alt)))
        locations.append("geoFence.breachReturn")
    return Mission.numbered(items, MissionType.FENCE), locations


def _read_rally(reader: _Reader, raw: Json) -> tuple[Mission, list[str]]:
    reader.version(raw, "rallyPoints", PLAN_RALLY_VERSION)
    items: list[MissionItem] = []
    locations: list[str] = []
    for index, value in enumerate(reader.array(raw.get("points", []), "rallyPoints.points")):
        location = f"rallyPoints.points[{index}]"
        point, alt = reader.lat_lon(value, location, 3)
        items.append(rally_item(point, _float(alt)))
        locations.append(location)
    return Mission.numbered(items, MissionType.RALLY), locations


def _validated(reader: _Reader, mission: Mission, locations: list[str]) -> Mission:
    try:
        validate_mission(mission)
    except MissionError as error:
        location = locations[error.seq] if error.seq is not None and error.seq < len(locations) else None
        raise MissionFileError(error.detail, source=reader.source, location=location) from error
    return mission


def parse_plan(text: str, source: str = "<text>", validate: bool = True) -> MissionSet:
    """Read ``.plan`` JSON text into a ``MissionSet`` (mission; fence and rally when present).

    Raises
    ------
    MissionFileError
        Naming the key path (``mission.items[2].params[0]``): not JSON, wrong ``fileType`` or
        version, a missing or mistyped key, a ComplexItem, a DO_JUMP to an unknown doJumpId,
        or (with ``validate``) an item ``validate_mission`` refuses.
    """
    reader = _Reader(source)
    try:
        document = json.loads(text, parse_float=Decimal)
    except json.JSONDecodeError as error:
        raise reader.fail(f"line {error.lineno}", f"not valid JSON: {error.msg}") from error
    top = reader.obj(document, "top level")
    if top.get("fileType") != "Plan":
        raise reader.fail("fileType", f"expected 'Plan', got {json.dumps(top.get('fileType'), default=str)}")
    reader.version(top, "top level", PLAN_FILE_VERSION)
    sections: list[tuple[str, Callable[[_Reader, Json], tuple[Mission, list[str]]]]] = [
        ("mission", _read_mission),
        ("geoFence", _read_fence),
        ("rallyPoints", _read_rally),
    ]
    missions: list[Mission] = []
    for key, read_section in sections:
        if key not in top and key != "mission":
            continue
        mission, locations = read_section(reader, reader.obj(reader.key(top, key, "top level"), key))
        missions.append(_validated(reader, mission, locations) if validate else mission)
    return MissionSet.of(*missions)


def read_plan(path_or_text: str | os.PathLike[str], validate: bool = True) -> MissionSet:
    """Read a ``.plan`` file, or JSON text starting with ``{`` (see ``parse_plan``).

    Raises
    ------
    MissionFileError
        As ``parse_plan``, or when the file cannot be read.
    """
    if isinstance(path_or_text, str) and path_or_text.lstrip("\ufeff \t\r\n").startswith("{"):
        return parse_plan(path_or_text, "<text>", validate)
    path = Path(path_or_text)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise MissionFileError(f"cannot read: {error}", source=str(path)) from error
    return parse_plan(text, str(path), validate)


def _json_number(value: float, where: str) -> float | int | None:
    if math.isnan(value):
        return None
    if math.isinf(value):
        raise MissionFileError(f"{value} cannot be written to a .plan", location=where)
    return int(value) if value.is_integer() and abs(value) < 2.0**53 else value


def _mission_json(mission: Mission, cruise_speed_m_s: float) -> Json:
    home = mission.home
    planned_home = (
        [0, 0, 0]
        if home is None
        else [e7_to_degrees(home.x), e7_to_degrees(home.y), _json_number(home.z, "home")]
    )
    items = []
    for item in mission.items[1:]:
        where = f"item {item.seq}"
        x, y = (e7_to_degrees(item.x), e7_to_degrees(item.y)) if item.is_global else (item.x, item.y)
        items.append(
            {
                "autoContinue": item.autocontinue,
                "command": item.command,
                "doJumpId": item.seq,
                "frame": item.frame,
                "params": [
                    *(_json_number(value, where) for value in item.params),
                    x,
                    y,
                    _json_number(item.z, where),
                ],
                "type": "SimpleItem",
            }
        )
    return {
        "cruiseSpeed": cruise_speed_m_s,
        "firmwareType": mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        "hoverSpeed": cruise_speed_m_s,
        "items": items,
        "plannedHomePosition": planned_home,
        "vehicleType": mavlink.MAV_TYPE_SURFACE_BOAT,
        "version": PLAN_MISSION_VERSION,
    }


def _fence_json(fence: Mission) -> Json:
    polygons: list[Json] = []
    circles: list[Json] = []
    document: Json = {"circles": circles, "polygons": polygons, "version": PLAN_GEOFENCE_VERSION}
    index = 0
    while index < len(fence.items):
        item = fence.items[index]
        if item.command in cmd.FENCE_POLYGON_COMMANDS:
            count = int(item.param1)
            vertices = fence.items[index : index + count]
            polygons.append(
                {
                    "inclusion": item.command == cmd.FENCE_POLYGON_INCLUSION,
                    "polygon": [[e7_to_degrees(vertex.x), e7_to_degrees(vertex.y)] for vertex in vertices],
                    "version": _SHAPE_VERSION,
                }
            )
            index += count
            continue
        if item.command in cmd.FENCE_CIRCLE_COMMANDS:
            circles.append(
                {
                    "circle": {
                        "center": [e7_to_degrees(item.x), e7_to_degrees(item.y)],
                        "radius": item.param1,
                    },
                    "inclusion": item.command == cmd.FENCE_CIRCLE_INCLUSION,
                    "version": _SHAPE_VERSION,
                }
            )
        elif item.command == cmd.FENCE_RETURN_POINT:
            document["breachReturn"] = [
                e7_to_degrees(item.x),
                e7_to_degrees(item.y),
                _json_number(item.z, "return point"),
            ]
        index += 1
    return document


def _rally_json(rally: Mission) -> Json:
    points = [
        [e7_to_degrees(item.x), e7_to_degrees(item.y), _json_number(item.z, f"rally {item.seq}")]
        for item in rally.items
    ]
    return {"points": points, "version": PLAN_RALLY_VERSION}


def write_plan(missions: MissionSet, cruise_speed_m_s: float = 2.0) -> str:
    """``.plan`` JSON for a set: its mission, and its fence and rally points when present.

    Written as QGroundControl writes it (keys sorted, 4-space indent); doJumpId = seq.
    ``cruise_speed_m_s`` fills the plan's cruiseSpeed/hoverSpeed (QGC's planning speed).
    Fence polygons are written before circles whatever their order in the list.

    Raises
    ------
    ValueError
        When the set holds no mission (a plan always has one).
    MissionFileError
        When a value is infinite (JSON has no infinity).
    """
    if missions.mission is None:
        raise ValueError("a .plan needs a mission list")
    document: Json = {
        "fileType": "Plan",
        "groundStation": _GROUND_STATION,
        "mission": _mission_json(missions.mission, cruise_speed_m_s),
        "version": PLAN_FILE_VERSION,
    }
    if missions.fence is not None:
        document["geoFence"] = _fence_json(missions.fence)
    if missions.rally is not None:
        document["rallyPoints"] = _rally_json(missions.rally)
    return json.dumps(document, indent=4, sort_keys=True) + "\n"
