"""Magnetic declination and the Earth field from the World Magnetic Model (WMM-2025, pygeomag).

The model costs ~0.07 ms a call, the field changes by ~0.1 deg a year and little
over a lake, so results are cached: a query within ``cache_distance_m`` (10 km),
``cache_altitude_m`` (1 km) and ``cache_time_years`` (one day) of the last computed
one returns the same field. The seed used a fixed +2 deg for Italy; it stays
available as ``SEED_FIXED_DECLINATION_RAD`` for an explicit override.
"""

import datetime
import functools
import math
from dataclasses import dataclass

import numpy as np
from pygeomag import GeoMag

TESLA_PER_NANOTESLA = 1e-9
_METRES_PER_KILOMETRE = 1000.0
_EARTH_MEAN_RADIUS_M = 6_371_008.8
_DAYS_PER_YEAR = 365.25

SEED_FIXED_DECLINATION_RAD = math.radians(2.0)
"""The seed's fixed declination for Italy, +2 deg (east positive), rad."""


class GeomagneticModelError(ValueError):
    """A position or date the World Magnetic Model cannot answer for."""


@dataclass(frozen=True, eq=False)
class GeomagneticField:
    """The main geomagnetic field at one place and time.

    Attributes
    ----------
    declination_rad : float
        Angle from true north to magnetic north, east positive, rad.
    inclination_rad : float
        Dip below the horizontal, down positive, rad.
    field_ned_t : ndarray, shape (3,)
        Field vector in NED, tesla (read-only).
    total_t : float
        Field magnitude, tesla.
    """

    declination_rad: float
    inclination_rad: float
    field_ned_t: np.ndarray
    total_t: float


class WorldMagneticModel:
    """WMM-2025 through pygeomag, with a cache of the last computed field.

    Parameters
    ----------
    cache_distance_m : float
        Horizontal distance within which the cached field is reused, m.
    cache_altitude_m : float
        Altitude difference within which the cached field is reused, m.
    cache_time_years : float
        Time difference within which the cached field is reused, decimal years.
    """

    def __init__(
        self,
        cache_distance_m: float = 10_000.0,
        cache_altitude_m: float = 1_000.0,
        cache_time_years: float = 1.0 / _DAYS_PER_YEAR,
    ) -> None:
        self._model = GeoMag()
        self._cache_distance_m = cache_distance_m
        self._cache_altitude_m = cache_altitude_m
        self._cache_time_years = cache_time_years
        self._cache: tuple[tuple[float, float, float, float], GeomagneticField] | None = None

    def field(
        self, lat_deg: float, lon_deg: float, alt_m: float, decimal_year: float
    ) -> GeomagneticField:
        """The geomagnetic field at a WGS-84 position and time.

        Parameters
        ----------
        lat_deg, lon_deg : float
            Geodetic latitude [-90, 90] and longitude [-180, 180], degrees.
        alt_m : float
            Altitude above the WGS-84 ellipsoid (or sea level), m, -1000 to 850 000.
        decimal_year : float
            Date as a decimal year (2026.5 = early July 2026), inside the model's
            life span (WMM-2025: 2025.0 to 2030.0).

        Raises
        ------
        GeomagneticModelError
            A value out of range or not finite, or a date outside the model.
        """
        _check_query(lat_deg, lon_deg, alt_m, decimal_year)
        query = (lat_deg, lon_deg, alt_m, decimal_year)
        if self._cache is not None and self._is_near(query, self._cache[0]):
            return self._cache[1]
        try:
            result = self._model.calculate(
                glat=lat_deg, glon=lon_deg, alt=alt_m / _METRES_PER_KILOMETRE, time=decimal_year
            )
        except ValueError as error:
            low, high = self._model.life_span
            raise GeomagneticModelError(
                f"decimal_year {decimal_year!r} is outside the {self._model.model} "
                f"life span {low}..{high}: {error}"
            ) from error
        field_ned_t = np.array([result.x, result.y, result.z]) * TESLA_PER_NANOTESLA
        field_ned_t.flags.writeable = False
        field = GeomagneticField(
            declination_rad=math.radians(result.d),
            inclination_rad=math.radians(result.i),
            field_ned_t=field_ned_t,
            total_t=result.f * TESLA_PER_NANOTESLA,
        )
        self._cache = (query, field)
        return field

    def _is_near(
        self, query: tuple[float, float, float, float], cached: tuple[float, float, float, float]
    ) -> bool:
        lat_deg, lon_deg, alt_m, decimal_year = query
        cached_lat, cached_lon, cached_alt, cached_year = cached
        if abs(decimal_year - cached_year) > self._cache_time_years:
            return False
        if abs(alt_m - cached_alt) > self._cache_altitude_m:
            return False
        north_m = math.radians(lat_deg - cached_lat) * _EARTH_MEAN_RADIUS_M
        east_rad = math.radians(math.remainder(lon_deg - cached_lon, 360.0))
        east_m = east_rad * math.cos(math.radians(cached_lat)) * _EARTH_MEAN_RADIUS_M
        return math.hypot(north_m, east_m) <= self._cache_distance_m


def _check_query(lat_deg: float, lon_deg: float, alt_m: float, decimal_year: float) -> None:
    checks = (
        ("lat_deg", lat_deg, -90.0, 90.0),
        ("lon_deg", lon_deg, -180.0, 180.0),
        ("alt_m", alt_m, -1_000.0, 850_000.0),
    )
    for name, value, low, high in checks:
        if not (math.isfinite(value) and low <= value <= high):
            raise GeomagneticModelError(
                f"{name} must be finite and in [{low}, {high}], got {value!r}"
            )
    if not math.isfinite(decimal_year):
        raise GeomagneticModelError(f"decimal_year must be finite, got {decimal_year!r}")


@functools.cache
def _model() -> WorldMagneticModel:
    """The shared model behind the module-level functions (built on first use)."""
    return WorldMagneticModel()


def declination_rad(
    lat_deg: float,
    lon_deg: float,
    alt_m: float,
    decimal_year: float,
    override_rad: float | None = None,
) -> float:
    """Magnetic declination (east positive), rad: the WMM value, or an explicit override.

    Parameters
    ----------
    lat_deg, lon_deg, alt_m, decimal_year
        As in ``WorldMagneticModel.field``.
    override_rad : float or None
        A fixed declination to use instead of the model (e.g.
        ``SEED_FIXED_DECLINATION_RAD`` for the seed baseline), rad.
    """
    if override_rad is not None:
        if not math.isfinite(override_rad):
            raise GeomagneticModelError(f"override_rad must be finite, got {override_rad!r}")
        return override_rad
    return _model().field(lat_deg, lon_deg, alt_m, decimal_year).declination_rad


def earth_field_ned_t(
    lat_deg: float, lon_deg: float, alt_m: float, decimal_year: float
) -> np.ndarray:
    """The WMM Earth field vector in NED, tesla, shape (3,) read-only."""
    return _model().field(lat_deg, lon_deg, alt_m, decimal_year).field_ned_t


def geomagnetic_field(
    lat_deg: float, lon_deg: float, alt_m: float, decimal_year: float
) -> GeomagneticField:
    """The whole WMM field at a place and time (declination, dip, vector, strength), as
    ``WorldMagneticModel.field`` of the shared model gives it."""
    return _model().field(lat_deg, lon_deg, alt_m, decimal_year)


def decimal_year(when: datetime.datetime) -> float:
    """A UTC date and time as a decimal year (the WMM's time argument).

    Parameters
    ----------
    when : datetime.datetime
        Timezone-aware, or naive meaning UTC.

    Returns
    -------
    float
        year + (time since 1 January 00:00 UTC) / (length of that year).
    """
    if when.tzinfo is not None:
        when = when.astimezone(datetime.UTC).replace(tzinfo=None)
    start = datetime.datetime(when.year, 1, 1)
    end = datetime.datetime(when.year + 1, 1, 1)
    return when.year + (when - start) / (end - start)
