"""Declination and Earth field from WMM-2025 at the seed's lake, the cache, and input errors."""

import datetime
import math

import numpy as np
import pytest
from pygeomag import GeoMag

from estimators.declination import (
    SEED_FIXED_DECLINATION_RAD,
    GeomagneticModelError,
    WorldMagneticModel,
    decimal_year,
    declination_rad,
    earth_field_ned_t,
)

# Lake Vicchio (Mugello, Tuscany): the seed's test mission, point A.
VICCHIO_LAT_DEG = 43.936445
VICCHIO_LON_DEG = 11.465644
VICCHIO_ALT_M = 200.0
MID_2026 = 2026.5


def test_vicchio_declination_is_the_wmm_value() -> None:
    expected_deg = (
        GeoMag()
        .calculate(
            glat=VICCHIO_LAT_DEG, glon=VICCHIO_LON_DEG, alt=VICCHIO_ALT_M / 1000.0, time=MID_2026
        )
        .d
    )
    value = declination_rad(VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    assert math.degrees(value) == pytest.approx(expected_deg, abs=1e-9)


def test_vicchio_declination_agrees_with_published_charts() -> None:
    """An independent check of sign and size (east positive, about +4 deg).

    The IGM topographic sheets of Tuscany gave ~11' E for 1991 with ~6' E a year of
    secular change (https://www.avventurosamente.it, "Declinazione magnetica"),
    ~3.7 deg E extrapolated to 2026; the change has quickened since, and the
    research notes give +4.0 deg for Rome in 2026. A range of 3 to 5 deg holds both,
    and excludes the seed's +2 deg and any sign or unit slip.
    """
    value_deg = math.degrees(
        declination_rad(VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    )
    assert 3.0 < value_deg < 5.0


def test_vicchio_field_vector() -> None:
    """About 47.5 uT, dip ~60 deg (the seed's figure for Italy), east = north * tan(D)."""
    field = earth_field_ned_t(VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    north, east, down = field
    assert np.linalg.norm(field) == pytest.approx(47.5e-6, rel=0.02)
    assert math.degrees(math.atan2(down, math.hypot(north, east))) == pytest.approx(60.0, abs=1.5)
    declination = declination_rad(VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    assert east == pytest.approx(north * math.tan(declination), rel=1e-9)
    assert not field.flags.writeable


def test_southern_hemisphere_field_points_up() -> None:
    field = earth_field_ned_t(-33.9, 151.2, 0.0, MID_2026)  # Sydney
    assert field[2] < 0.0


def test_override_is_returned_as_given() -> None:
    assert pytest.approx(math.radians(2.0)) == SEED_FIXED_DECLINATION_RAD
    value = declination_rad(
        VICCHIO_LAT_DEG,
        VICCHIO_LON_DEG,
        VICCHIO_ALT_M,
        MID_2026,
        override_rad=SEED_FIXED_DECLINATION_RAD,
    )
    assert value == SEED_FIXED_DECLINATION_RAD
    with pytest.raises(GeomagneticModelError, match="override_rad"):
        declination_rad(
            VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026, override_rad=math.nan
        )


def test_cache_reuses_nearby_queries_and_recomputes_far_ones() -> None:
    model = WorldMagneticModel()
    first = model.field(VICCHIO_LAT_DEG, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    # ~5 km north-east, 100 m up, 6 hours later: the same answer object.
    near = model.field(
        VICCHIO_LAT_DEG + 0.03, VICCHIO_LON_DEG + 0.03, 300.0, MID_2026 + 0.25 / 365.25
    )
    assert near is first
    # ~20 km away, two days later, 2 km up: each recomputed.
    far = model.field(VICCHIO_LAT_DEG + 0.18, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026)
    assert far is not first
    assert far.declination_rad != first.declination_rad
    later = model.field(
        VICCHIO_LAT_DEG + 0.18, VICCHIO_LON_DEG, VICCHIO_ALT_M, MID_2026 + 2 / 365.25
    )
    assert later is not far
    higher = model.field(VICCHIO_LAT_DEG + 0.18, VICCHIO_LON_DEG, 2200.0, MID_2026 + 2 / 365.25)
    assert higher is not later


def test_cache_measures_longitude_across_the_antimeridian() -> None:
    model = WorldMagneticModel()
    first = model.field(-17.0, 179.99, 0.0, MID_2026)
    assert model.field(-17.0, -179.99, 0.0, MID_2026) is first  # ~2 km apart, not 38 000 km


@pytest.mark.parametrize(
    ("lat_deg", "lon_deg", "alt_m", "year", "named"),
    [
        (91.0, 0.0, 0.0, MID_2026, "lat_deg"),
        (math.nan, 0.0, 0.0, MID_2026, "lat_deg"),
        (0.0, 181.0, 0.0, MID_2026, "lon_deg"),
        (0.0, 0.0, -5000.0, MID_2026, "alt_m"),
        (0.0, 0.0, 0.0, math.inf, "decimal_year"),
        (0.0, 0.0, 0.0, 2031.0, "2031.0"),
        (0.0, 0.0, 0.0, 2024.5, "2024.5"),
    ],
)
def test_bad_queries_raise_naming_the_value(
    lat_deg: float, lon_deg: float, alt_m: float, year: float, named: str
) -> None:
    with pytest.raises(GeomagneticModelError, match=named):
        WorldMagneticModel().field(lat_deg, lon_deg, alt_m, year)


def test_decimal_year() -> None:
    assert decimal_year(datetime.datetime(2026, 1, 1)) == 2026.0
    # 2 July 00:00: 182 of 365 days gone.
    assert decimal_year(datetime.datetime(2026, 7, 2)) == pytest.approx(2026 + 182 / 365)
    # Leap year: 1 July 2028 00:00 is 182 of 366 days in.
    assert decimal_year(datetime.datetime(2028, 7, 1)) == pytest.approx(2028 + 182 / 366)
    rome = datetime.timezone(datetime.timedelta(hours=1))
    assert decimal_year(datetime.datetime(2026, 1, 1, 1, 0, tzinfo=rome)) == 2026.0
