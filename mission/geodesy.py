"""Geodesy on the WGS-84 ellipsoid: a local tangent plane, geodesic distance and bearing.

Navigation works in north/east metres on a plane tangent to the ellipsoid at a reference
point, as ArduPilot does (``Location::get_distance_NE``), but with the WGS-84 radii of
curvature at that point instead of a sphere (research: aesthetics-ecosystem.md B9).
Distances and bearings between arbitrary points use Vincenty's inverse formula, accurate to
well under a millimetre. Angles: bearings are from true north, clockwise positive, in
radians wrapped to (-pi, pi]. Everything is float64.
"""

import math
from dataclasses import dataclass, field

WGS84_SEMI_MAJOR_AXIS_M: float = 6378137.0
"""a, equatorial radius (WGS-84 defining constant)."""
WGS84_FLATTENING: float = 1.0 / 298.257223563
"""f, flattening (WGS-84 defining constant)."""
WGS84_SEMI_MINOR_AXIS_M: float = WGS84_SEMI_MAJOR_AXIS_M * (1.0 - WGS84_FLATTENING)
"""b = a (1 - f), polar radius."""
WGS84_ECCENTRICITY_SQUARED: float = WGS84_FLATTENING * (2.0 - WGS84_FLATTENING)
"""e^2 = f (2 - f), first eccentricity squared."""

_VINCENTY_TOLERANCE_RAD = 1e-12
_VINCENTY_MAX_ITERATIONS = 200


class GeodesyError(ValueError):
    """A geodesy computation cannot give an answer for these inputs."""


@dataclass(frozen=True, slots=True)
class GeoPoint:
    """A point on the WGS-84 ellipsoid: latitude and longitude in degrees (float64)."""

    lat_deg: float
    lon_deg: float


def navigable(lat_deg: float, lon_deg: float) -> bool:
    """True for a finite latitude/longitude a local frame can steer to: off the poles, where
    east (and so a heading or a leg) is undefined, and longitude within [-180, 180]."""
    return math.isfinite(lat_deg) and math.isfinite(lon_deg) and -90.0 < lat_deg < 90.0 and -180.0 <= lon_deg <= 180.0


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] radians (so -pi becomes +pi)."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def _wrap_180(angle_deg: float) -> float:
    """Wrap an angle in degrees to (-180, 180]."""
    wrapped = math.remainder(angle_deg, 360.0)
    return 180.0 if wrapped == -180.0 else wrapped


def meridian_radius_m(lat_rad: float) -> float:
    """M, the radius of curvature in the meridian at geodetic latitude ``lat_rad``.

    M = a (1 - e^2) / (1 - e^2 sin^2 lat)^(3/2), for the ellipsoid of revolution with
    semi-major axis a and first eccentricity e.
    """
    w_squared = 1.0 - WGS84_ECCENTRICITY_SQUARED * math.sin(lat_rad) ** 2
    return WGS84_SEMI_MAJOR_AXIS_M * (1.0 - WGS84_ECCENTRICITY_SQUARED) / w_squared**1.5


def prime_vertical_radius_m(lat_rad: float) -> float:
    """N, the radius of curvature in the prime vertical at geodetic latitude ``lat_rad``.

    N = a / sqrt(1 - e^2 sin^2 lat), for the ellipsoid of revolution with semi-major axis a
    and first eccentricity e.
    """
    return WGS84_SEMI_MAJOR_AXIS_M / math.sqrt(1.0 - WGS84_ECCENTRICITY_SQUARED * math.sin(lat_rad) ** 2)


@dataclass(frozen=True)
class LocalFrame:
    """A north/east plane tangent to WGS-84 at an origin, for navigation over a few kilometres.

    north_m = dlat * M(lat0), east_m = dlon * N(lat0) * cos(lat0), with M and N the radii of
    curvature at the origin. The error grows with the square of the distance from the origin:
    at latitude 44 deg, 100 m from it distances agree with the geodesic to 0.3 mm and 1 km
    from it to 3 cm (bearings to 1e-4 rad). Longitude differences are wrapped, so a frame
    works across the antimeridian.

    Raises
    ------
    ValueError
        When the origin is not finite, or its latitude is not inside (-90, 90) degrees (east is
        undefined at a pole), or its longitude is outside [-180, 180].
    """

    origin_lat_deg: float
    origin_lon_deg: float
    _metres_per_rad_north: float = field(init=False, repr=False, compare=False)
    _metres_per_rad_east: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.origin_lat_deg) and -90.0 < self.origin_lat_deg < 90.0):
            raise ValueError(
                f"LocalFrame origin latitude {self.origin_lat_deg!r} deg is not inside (-90, 90)"
            )
        if not (math.isfinite(self.origin_lon_deg) and -180.0 <= self.origin_lon_deg <= 180.0):
            raise ValueError(
                f"LocalFrame origin longitude {self.origin_lon_deg!r} deg is not inside [-180, 180]"
            )
        lat_rad = math.radians(self.origin_lat_deg)
        object.__setattr__(self, "_metres_per_rad_north", meridian_radius_m(lat_rad))
        object.__setattr__(self, "_metres_per_rad_east", prime_vertical_radius_m(lat_rad) * math.cos(lat_rad))

    def to_ne(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(north_m, east_m) of a latitude/longitude relative to the origin."""
        north_m = math.radians(lat_deg - self.origin_lat_deg) * self._metres_per_rad_north
        east_m = math.radians(_wrap_180(lon_deg - self.origin_lon_deg)) * self._metres_per_rad_east
        return north_m, east_m

    def to_latlon(self, north_m: float, east_m: float) -> GeoPoint:
        """The latitude/longitude ``north_m``, ``east_m`` from the origin (inverse of ``to_ne``)."""
        lat_deg = self.origin_lat_deg + math.degrees(north_m / self._metres_per_rad_north)
        lon_deg = _wrap_180(self.origin_lon_deg + math.degrees(east_m / self._metres_per_rad_east))
        return GeoPoint(lat_deg, lon_deg)


def _vincenty_inverse(start: GeoPoint, end: GeoPoint) -> tuple[float, float]:
    """(distance_m, initial_bearing_rad) of the geodesic from ``start`` to ``end``.

    T. Vincenty, "Direct and inverse solutions of geodesics on the ellipsoid with application
    of nested equations", Survey Review 23(176), 1975: the inverse problem, iterated on the
    longitude difference on the auxiliary sphere (lambda) until it changes by under 1e-12 rad.
    """
    a, b, f = WGS84_SEMI_MAJOR_AXIS_M, WGS84_SEMI_MINOR_AXIS_M, WGS84_FLATTENING
    lon_difference = math.radians(_wrap_180(end.lon_deg - start.lon_deg))
    reduced_lat_1 = math.atan((1.0 - f) * math.tan(math.radians(start.lat_deg)))
    reduced_lat_2 = math.atan((1.0 - f) * math.tan(math.radians(end.lat_deg)))
    sin_u1, cos_u1 = math.sin(reduced_lat_1), math.cos(reduced_lat_1)
    sin_u2, cos_u2 = math.sin(reduced_lat_2), math.cos(reduced_lat_2)

    lam = lon_difference
    for _ in range(_VINCENTY_MAX_ITERATIONS):
        sin_lam, cos_lam = math.sin(lam), math.cos(lam)
        sin_sigma = math.hypot(cos_u2 * sin_lam, cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_lam)
        if sin_sigma == 0.0:
            return 0.0, 0.0
        cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_lam
        sigma = math.atan2(sin_sigma, cos_sigma)
        sin_alpha = cos_u1 * cos_u2 * sin_lam / sin_sigma
        cos_sq_alpha = 1.0 - sin_alpha**2
        # On the equator cos^2(alpha) = 0 and the term below is taken as 0 (Vincenty 1975).
        cos_2sigma_m = cos_sigma - 2.0 * sin_u1 * sin_u2 / cos_sq_alpha if cos_sq_alpha != 0.0 else 0.0
        c = f / 16.0 * cos_sq_alpha * (4.0 + f * (4.0 - 3.0 * cos_sq_alpha))
        previous_lam = lam
        lam = lon_difference + (1.0 - c) * f * sin_alpha * (
            sigma + c * sin_sigma * (cos_2sigma_m + c * cos_sigma * (-1.0 + 2.0 * cos_2sigma_m**2))
        )
        if abs(lam - previous_lam) < _VINCENTY_TOLERANCE_RAD:
            break
    else:
        raise GeodesyError(
            f"Vincenty inverse did not converge between {start} and {end} (nearly antipodal points)"
        )

    u_squared = cos_sq_alpha * (a * a - b * b) / (b * b)
    big_a = 1.0 + u_squared / 16384.0 * (
        4096.0 + u_squared * (-768.0 + u_squared * (320.0 - 175.0 * u_squared))
    )
    big_b = u_squared / 1024.0 * (256.0 + u_squared * (-128.0 + u_squared * (74.0 - 47.0 * u_squared)))
    delta_sigma = (
        big_b
        * sin_sigma
        * (
            cos_2sigma_m
            + big_b
            / 4.0
            * (
                cos_sigma * (-1.0 + 2.0 * cos_2sigma_m**2)
                - big_b / 6.0 * cos_2sigma_m * (-3.0 + 4.0 * sin_sigma**2) * (-3.0 + 4.0 * cos_2sigma_m**2)
            )
        )
    )
    distance = b * big_a * (sigma - delta_sigma)
    bearing = math.atan2(cos_u2 * math.sin(lam), cos_u1 * sin_u2 - sin_u1 * cos_u2 * math.cos(lam))
    return distance, wrap_pi(bearing)


def distance_m(start: GeoPoint, end: GeoPoint) -> float:
    """Geodesic distance in metres between two points on WGS-84 (Vincenty inverse).

    Raises
    ------
    GeodesyError
        For nearly antipodal points, where the iteration does not converge.
    """
    return _vincenty_inverse(start, end)[0]


def bearing_rad(start: GeoPoint, end: GeoPoint) -> float:
    """Initial bearing of the geodesic from ``start`` to ``end``: radians from true north,
    clockwise positive, wrapped to (-pi, pi]; 0 for coincident points.

    Raises
    ------
    GeodesyError
        For nearly antipodal points, where the iteration does not converge.
    """
    return _vincenty_inverse(start, end)[1]
