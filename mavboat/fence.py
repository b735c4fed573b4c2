"""The geofence: inclusion and exclusion polygons and circles (the FENCE mission list) and a
maximum distance from home (FENCE_RADIUS). Pure geometry in a local north/east plane.

A point is inside the fence when it lies inside every inclusion zone (if there is any), in
no exclusion zone, and within FENCE_RADIUS of home when that is set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.geodesy import GeoPoint, LocalFrame
from mission.items import Mission
from mavboat.mavlink import mavlink
from mavboat.params import ParamSpec, ParamType

PARAMS = (
    ParamSpec("FENCE_ENABLE", ParamType.INT8, 1, 0, 1, "", "Geofence checks on (1) or off (0)"),
    ParamSpec("FENCE_ACTION", ParamType.INT8, 1, 0, 2, "", "On a fence breach: 0 = report only, 1 = RTL, 2 = HOLD"),
    ParamSpec("FENCE_RADIUS", ParamType.REAL32, 0.0, 0.0, 10000.0, "m", "Maximum distance from home; 0 = no limit"),
    ParamSpec("FENCE_MARGIN", ParamType.REAL32, 2.0, 0.0, 100.0, "m", "Distance outside the fence tolerated before a breach"),
)

_INCLUSION_POLYGON = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
_EXCLUSION_POLYGON = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
_INCLUSION_CIRCLE = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
_EXCLUSION_CIRCLE = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION


@dataclass(frozen=True)
class Zone:
    """One fence zone in local metres: a polygon (vertices) or a circle (centre, radius)."""

    inclusion: bool
    vertices: tuple[tuple[float, float], ...] = ()
    centre: tuple[float, float] | None = None
    radius_m: float = 0.0

    def signed_distance_m(self, north_m: float, east_m: float) -> float:
        """Distance to the zone's edge: negative inside, positive outside."""
        if self.centre is not None:
            return math.hypot(north_m - self.centre[0], east_m - self.centre[1]) - self.radius_m
        edge = min(_segment_distance(north_m, east_m, a, b)
                   for a, b in zip(self.vertices, self.vertices[1:] + self.vertices[:1]))
        return -edge if _inside_polygon(north_m, east_m, self.vertices) else edge


def _inside_polygon(north_m: float, east_m: float, vertices: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd ray casting."""
    inside = False
    for (n1, e1), (n2, e2) in zip(vertices, vertices[1:] + vertices[:1]):
        if (n1 > north_m) != (n2 > north_m):
            cross_e = e1 + (north_m - n1) * (e2 - e1) / (n2 - n1)
            if east_m < cross_e:
                inside = not inside
    return inside


def _segment_distance(north_m: float, east_m: float, a: tuple[float, float], b: tuple[float, float]) -> float:
    dn, de = b[0] - a[0], b[1] - a[1]
    length2 = dn * dn + de * de
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((north_m - a[0]) * dn + (east_m - a[1]) * de) / length2))
    return math.hypot(north_m - (a[0] + t * dn), east_m - (a[1] + t * de))


class Geofence:
    """The zones of the FENCE list, in a local frame at their first point."""

    def __init__(self, fence: Mission) -> None:
        self.zones: list[Zone] = []
        self._frame: LocalFrame | None = None
        polygon: list[tuple[float, float]] = []
        polygon_kind: int | None = None
        for item in fence.items:
            if self._frame is None:
                self._frame = LocalFrame(item.lat_deg, item.lon_deg)
            point = self._frame.to_ne(item.lat_deg, item.lon_deg)
            if item.command in (_INCLUSION_POLYGON, _EXCLUSION_POLYGON):
                polygon.append(point)
                polygon_kind = item.command
                if len(polygon) == int(item.param1):
                    self.zones.append(Zone(inclusion=polygon_kind == _INCLUSION_POLYGON, vertices=tuple(polygon)))
                    polygon = []
            elif item.command in (_INCLUSION_CIRCLE, _EXCLUSION_CIRCLE):
                self.zones.append(Zone(inclusion=item.command == _INCLUSION_CIRCLE, centre=point, radius_m=item.param1))

    def breach_m(self, point: GeoPoint, home: GeoPoint | None, max_radius_m: float) -> float:
        """How far outside the fence ``point`` is (<= 0 when inside)."""
        worst = -math.inf
        if self.zones and self._frame is not None:
            north, east = self._frame.to_ne(point.lat_deg, point.lon_deg)
            for zone in self.zones:  # inside all inclusion zones (their overlap), outside every exclusion
                distance = zone.signed_distance_m(north, east)
                worst = max(worst, distance if zone.inclusion else -distance)
        if max_radius_m > 0 and home is not None:
            north, east = LocalFrame(home.lat_deg, home.lon_deg).to_ne(point.lat_deg, point.lon_deg)
            worst = max(worst, math.hypot(north, east) - max_radius_m)
        return worst
