"""Where the boat is tried: both hemispheres, both sides of Greenwich, high latitudes, the 180th meridian.

Each place has a home and a short square mission around it, given as offsets in metres and
turned into coordinates here on a sphere (mean radius), independently of both the autopilot's
and the simulator's geodesy: a point is wherever these numbers put it, and the tests measure
the truth against it by Vincenty's geodesics. The simulator's calm default scenario has no
shore, so what differs from place to place is the Earth: its field and its coordinates.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from mission.builders import cycle_mission
from mission.geodesy import GeoPoint
from mission.items import Mission
from sitl.scenario import Scenario, StartPose

_MEAN_EARTH_RADIUS_M = 6_371_008.8
LEG_M = 40.0
"""Side of each place's square mission."""
ACCEPTANCE_RADIUS_M = 2.0


def offset(origin: GeoPoint, north_m: float, east_m: float) -> GeoPoint:
    """The point ``north_m``, ``east_m`` from ``origin`` on a sphere, longitude wrapped to [-180, 180)."""
    lat_deg = origin.lat_deg + math.degrees(north_m / _MEAN_EARTH_RADIUS_M)
    east_deg = math.degrees(east_m / (_MEAN_EARTH_RADIUS_M * math.cos(math.radians(origin.lat_deg))))
    return GeoPoint(lat_deg, (origin.lon_deg + east_deg + 180.0) % 360.0 - 180.0)


def square_about(centre: GeoPoint, half_side_m: float) -> list[GeoPoint]:
    """The corners of a square ``2 half_side_m`` wide about ``centre`` (``offset``): SW, SE, NE, NW."""
    signs = ((-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0))
    return [offset(centre, north * half_side_m, east * half_side_m) for north, east in signs]


@dataclass(frozen=True)
class Place:
    """A home on the water: latitude and longitude in degrees, altitude in metres above sea level."""

    name: str
    lat_deg: float
    lon_deg: float
    alt_m: float

    @property
    def home(self) -> GeoPoint:
        """Where the boat starts and where home is."""
        return GeoPoint(self.lat_deg, self.lon_deg)

    def offset(self, north_m: float, east_m: float) -> GeoPoint:
        """The point ``north_m``, ``east_m`` from home (``offset``)."""
        return offset(self.home, north_m, east_m)

    def square(self) -> tuple[GeoPoint, GeoPoint, GeoPoint]:
        """East, then north, then west of home by ``LEG_M``: the return home closes the square."""
        return self.offset(0.0, LEG_M), self.offset(LEG_M, LEG_M), self.offset(LEG_M, 0.0)

    def mission(self) -> Mission:
        """Home, the three corners (no hold, ``ACCEPTANCE_RADIUS_M``), then return home: items 0-4."""
        return cycle_mission(self.home, self.square(), 1, 0.0, ACCEPTANCE_RADIUS_M)

    def scenario(self) -> Scenario:
        """The default scenario with the boat starting at home, bow north."""
        return dataclasses.replace(Scenario.default(), start=StartPose(self.lat_deg, self.lon_deg, self.alt_m, 0.0))


SYDNEY = Place("sydney", -33.7952, 150.9983, 0.0)
"""South and east; a strong field (570 mG) that the seed's compass gate refused. Issue 17's home."""
TITICACA = Place("titicaca", -15.8000, -69.4000, 3812.0)
"""South and west, 3.8 km up; the weak field of the South Atlantic Anomaly (230 mG)."""
VICTORIA = Place("victoria", -1.0000, 33.0000, 1134.0)
"""Lake Victoria, just south of the equator, east of Greenwich (330 mG)."""
TAHOE = Place("tahoe", 39.1000, -120.0000, 1897.0)
"""Lake Tahoe: north and west of Greenwich."""
UTQIAGVIK = Place("utqiagvik", 71.2900, -156.7800, 0.0)
"""71 N, west: the field dips 81 deg, its horizontal part is 93 mG (235 mG at Lake Vicchio)."""
TAVEUNI = Place("taveuni", -16.8000, 179.9998, 0.0)
"""By Taveuni, Fiji: the square crosses the 180th meridian eastward and back."""
CHUKOTKA = Place("chukotka", 65.0000, 179.9995, 0.0)
"""Chukotka at 65 N: the 180th meridian where a degree of longitude is 47 km."""

PLACES = (SYDNEY, TITICACA, VICTORIA, TAHOE, UTQIAGVIK, TAVEUNI, CHUKOTKA)
"""The matrix, every place sailed by the default tests."""
