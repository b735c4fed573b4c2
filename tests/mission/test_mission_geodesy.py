"""Geodesy against independent answers: a published geodesic, closed-form arcs, integration."""

import math

import pytest

from mission.geodesy import (
    GeodesyError,
    GeoPoint,
    LocalFrame,
    bearing_rad,
    distance_m,
    wrap_pi,
)

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563


def dms(degrees: int, minutes: int, seconds: float) -> float:
    return degrees + minutes / 60.0 + seconds / 3600.0


def test_flinders_peak_to_buninyong_matches_the_published_geodesic() -> None:
    # Geoscience Australia's worked example of Vincenty's inverse formula (GRS80, whose
    # flattening differs from WGS-84 by 1e-12: far below the millimetre quoted).
    flinders_peak = GeoPoint(-dms(37, 57, 3.72030), dms(144, 25, 29.52440))
    buninyong = GeoPoint(-dms(37, 39, 10.15610), dms(143, 55, 35.38390))
    assert distance_m(flinders_peak, buninyong) == pytest.approx(54972.271, abs=0.001)
    published_azimuth_rad = math.radians(dms(306, 52, 5.37))
    assert wrap_pi(bearing_rad(flinders_peak, buninyong) - published_azimuth_rad) == pytest.approx(
        0.0, abs=1e-7
    )


def test_one_degree_along_the_equator_is_a_times_the_angle() -> None:
    start, end = GeoPoint(0.0, 10.0), GeoPoint(0.0, 11.0)
    assert distance_m(start, end) == pytest.approx(WGS84_A * math.radians(1.0), abs=1e-4)
    assert bearing_rad(start, end) == pytest.approx(math.pi / 2.0)
    assert bearing_rad(end, start) == pytest.approx(-math.pi / 2.0)


def test_one_degree_of_meridian_matches_numerical_integration() -> None:
    e2 = WGS84_F * (2.0 - WGS84_F)

    def meridian_radius(lat_rad: float) -> float:
        return WGS84_A * (1.0 - e2) / (1.0 - e2 * math.sin(lat_rad) ** 2) ** 1.5

    def arc(lat1_deg: float, lat2_deg: float, steps: int = 1000) -> float:
        # Composite Simpson's rule of M(lat) over [lat1, lat2].
        low, high = math.radians(lat1_deg), math.radians(lat2_deg)
        h = (high - low) / steps
        total = meridian_radius(low) + meridian_radius(high)
        total += sum((4 if k % 2 else 2) * meridian_radius(low + k * h) for k in range(1, steps))
        return total * h / 3.0

    for lat1, lat2 in ((0.0, 1.0), (43.5, 44.5), (-60.0, -59.0)):
        start, end = GeoPoint(lat1, 7.0), GeoPoint(lat2, 7.0)
        assert distance_m(start, end) == pytest.approx(arc(lat1, lat2), abs=1e-4)
        assert bearing_rad(start, end) == pytest.approx(0.0, abs=1e-12)
        assert bearing_rad(end, start) == pytest.approx(math.pi)


def test_distance_is_symmetric_and_zero_for_one_point() -> None:
    a, b = GeoPoint(43.936445, 11.465400), GeoPoint(43.936105, 11.465644)
    assert distance_m(a, b) == pytest.approx(distance_m(b, a), abs=1e-6)
    assert distance_m(a, a) == 0.0
    assert bearing_rad(a, a) == 0.0


def test_distance_across_the_antimeridian_is_the_short_way() -> None:
    west, east = GeoPoint(0.0, 179.5), GeoPoint(0.0, -179.5)
    assert distance_m(west, east) == pytest.approx(WGS84_A * math.radians(1.0), abs=1e-4)
    assert bearing_rad(west, east) == pytest.approx(math.pi / 2.0)


def test_nearly_antipodal_points_raise_a_geodesy_error() -> None:
    with pytest.raises(GeodesyError, match="antipodal"):
        distance_m(GeoPoint(0.0, 0.0), GeoPoint(0.5, 179.7))


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3.0 * math.pi / 2.0, -math.pi / 2.0),
        (-3.0 * math.pi, math.pi),
        (7.0, 7.0 - 2.0 * math.pi),
        (-0.25, -0.25),
    ],
)
def test_wrap_pi_lands_in_minus_pi_exclusive_to_pi_inclusive(angle: float, wrapped: float) -> None:
    assert wrap_pi(angle) == pytest.approx(wrapped, abs=1e-15)


def test_local_frame_round_trip_is_exact_to_float_precision() -> None:
    frame = LocalFrame(43.936445, 11.465400)
    for north_m, east_m in ((0.0, 0.0), (30.0, -12.5), (-250.0, 400.0), (1500.0, 1500.0)):
        point = frame.to_latlon(north_m, east_m)
        back = frame.to_ne(point.lat_deg, point.lon_deg)
        assert back == pytest.approx((north_m, east_m), abs=1e-9)


@pytest.mark.parametrize("bearing_deg", range(0, 360, 30))
def test_local_frame_agrees_with_vincenty_near_the_origin(bearing_deg: int) -> None:
    origin = GeoPoint(43.936445, 11.465400)
    frame = LocalFrame(origin.lat_deg, origin.lon_deg)
    for range_m, distance_tolerance_m in ((100.0, 0.001), (1000.0, 0.05)):
        north_m = range_m * math.cos(math.radians(bearing_deg))
        east_m = range_m * math.sin(math.radians(bearing_deg))
        point = frame.to_latlon(north_m, east_m)
        assert distance_m(origin, point) == pytest.approx(range_m, abs=distance_tolerance_m)
        assert wrap_pi(bearing_rad(origin, point) - math.radians(bearing_deg)) == pytest.approx(0.0, abs=2e-4)


def test_local_frame_scales_longitude_by_the_parallel_radius() -> None:
    # One degree of longitude at 60 deg N spans N(60) cos(60) metres (closed form).
    e2 = WGS84_F * (2.0 - WGS84_F)
    prime_vertical = WGS84_A / math.sqrt(1.0 - e2 * math.sin(math.radians(60.0)) ** 2)
    north_m, east_m = LocalFrame(60.0, 5.0).to_ne(60.0, 6.0)
    assert north_m == 0.0
    assert east_m == pytest.approx(
        prime_vertical * math.cos(math.radians(60.0)) * math.radians(1.0), rel=1e-12
    )


def test_local_frame_wraps_longitude_across_the_antimeridian() -> None:
    frame = LocalFrame(-17.0, 179.9999)
    _, east_m = frame.to_ne(-17.0, -179.9999)
    assert 0.0 < east_m < 25.0
    assert frame.to_latlon(0.0, east_m).lon_deg == pytest.approx(-179.9999, abs=1e-9)


@pytest.mark.parametrize(
    ("lat", "lon"), [(90.0, 0.0), (-90.0, 0.0), (math.nan, 0.0), (10.0, 181.0), (10.0, math.inf)]
)
def test_local_frame_refuses_an_origin_it_cannot_use(lat: float, lon: float) -> None:
    with pytest.raises(ValueError, match="LocalFrame origin"):
        LocalFrame(lat, lon)


def test_navigable_points_are_finite_and_off_the_poles():
    from mission.geodesy import navigable

    assert navigable(-33.7952, 150.9983) and navigable(89.999, 180.0) and navigable(-89.999, -180.0)
    assert not navigable(90.0, 0.0) and not navigable(-90.0, 10.0)
    assert not navigable(10.0, 180.5) and not navigable(float("nan"), 0.0) and not navigable(0.0, float("inf"))
