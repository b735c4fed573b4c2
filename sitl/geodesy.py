"""Local NED metres to and from WGS-84 latitude/longitude around a fixed origin.

A tangent-plane approximation with the WGS-84 meridian and prime-vertical radii of
curvature at the origin latitude; over a lake (a few kilometres) its error is far below
a GPS's. Longitude wraps to [-180, 180), so a lake across the 180th meridian is one lake.
All values float64.

The simulator keeps this geodesy (and its own field model, ``sitl.magnetometer``) apart from
the autopilot's ``mission.geodesy`` on purpose: the truth must never share a bug with the
estimate it judges.
"""

import math
from dataclasses import dataclass, field

WGS84_SEMI_MAJOR_AXIS_M: float = 6378137.0
WGS84_FLATTENING: float = 1.0 / 298.257223563
_ECCENTRICITY_SQUARED: float = WGS84_FLATTENING * (2.0 - WGS84_FLATTENING)


@dataclass(frozen=True)
class LocalFrame:
    """A NED frame whose origin is at (origin_lat_deg, origin_lon_deg, origin_alt_m).

    Down is positive below the origin; altitude is metres above the WGS-84 ellipsoid
    or mean sea level, whichever the origin uses (the frame does not care).
    """

    origin_lat_deg: float
    origin_lon_deg: float
    origin_alt_m: float = 0.0
    meridian_radius_m: float = field(init=False, repr=False)
    """R_M = a (1 - e^2) / (1 - e^2 sin^2 lat)^(3/2), plus the origin altitude."""
    parallel_radius_m: float = field(init=False, repr=False)
    """R_N cos(lat) with R_N = a / sqrt(1 - e^2 sin^2 lat), plus the origin altitude."""

    def __post_init__(self) -> None:
        if not -90.0 < self.origin_lat_deg < 90.0:
            raise ValueError(f"origin latitude must lie strictly inside +-90 deg, got {self.origin_lat_deg}")
        if not -180.0 <= self.origin_lon_deg <= 180.0:
            raise ValueError(f"origin longitude must lie within +-180 deg, got {self.origin_lon_deg}")
        lat_rad = math.radians(self.origin_lat_deg)
        denominator = 1.0 - _ECCENTRICITY_SQUARED * math.sin(lat_rad) ** 2
        meridian = WGS84_SEMI_MAJOR_AXIS_M * (1.0 - _ECCENTRICITY_SQUARED) / denominator**1.5
        prime_vertical = WGS84_SEMI_MAJOR_AXIS_M / math.sqrt(denominator)
        object.__setattr__(self, "meridian_radius_m", meridian + self.origin_alt_m)
        object.__setattr__(self, "parallel_radius_m", (prime_vertical + self.origin_alt_m) * math.cos(lat_rad))

    def to_geodetic(self, north_m: float, east_m: float, down_m: float = 0.0) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of a point given in local NED metres."""
        lat_deg = self.origin_lat_deg + math.degrees(north_m / self.meridian_radius_m)
        lon_deg = self.origin_lon_deg + math.degrees(east_m / self.parallel_radius_m)
        lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
        return lat_deg, lon_deg, self.origin_alt_m - down_m

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """(north_m, east_m, down_m) of a geodetic point; longitude wraps the short way."""
        delta_lon_deg = (lon_deg - self.origin_lon_deg + 180.0) % 360.0 - 180.0
        north_m = math.radians(lat_deg - self.origin_lat_deg) * self.meridian_radius_m
        east_m = math.radians(delta_lon_deg) * self.parallel_radius_m
        return north_m, east_m, self.origin_alt_m - alt_m
