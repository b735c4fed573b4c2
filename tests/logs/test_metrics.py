"""The figures of merit's maths against answers found another way."""

import math

import numpy as np
import pytest

from mission.geodesy import GeoPoint, LocalFrame, bearing_rad, distance_m
from mavboat.logs.run_data import LegSpan, RunData, Series, Track
from mavboat.metrics import (
    compute_metrics, cross_track_m, energy_j, in_intervals, north_east_m, path_length_m, resample, rms, wrap_angle_rad,
)

ORIGIN = GeoPoint(43.936445, 11.465400)
TARGET = GeoPoint(43.936275, 11.465941)  # about 45 m to the south-east


def test_wrap_gives_minus_pi_exclusive_plus_pi_inclusive():
    wrapped = wrap_angle_rad(np.array([math.pi, -math.pi, 3 * math.pi, 0.5 - 2 * math.pi, -1e-12]))
    assert wrapped == pytest.approx([math.pi, math.pi, math.pi, 0.5, -1e-12])


def test_north_east_is_the_navigators_local_frame():
    frame = LocalFrame(ORIGIN.lat_deg, ORIGIN.lon_deg)
    north, east = north_east_m(np.array([TARGET.lat_deg]), np.array([TARGET.lon_deg]), ORIGIN)
    assert (north[0], east[0]) == pytest.approx(frame.to_ne(TARGET.lat_deg, TARGET.lon_deg), abs=1e-9)


def test_cross_track_matches_the_geodesic_distance_times_the_sine_of_the_bearing_difference():
    rng = np.random.default_rng(5)
    frame = LocalFrame(ORIGIN.lat_deg, ORIGIN.lon_deg)
    points = [frame.to_latlon(float(n), float(e)) for n, e in rng.uniform(-40, 40, size=(20, 2))]
    lat = np.array([p.lat_deg for p in points])
    lon = np.array([p.lon_deg for p in points])
    computed = cross_track_m(lat, lon, ORIGIN, TARGET)
    track = bearing_rad(ORIGIN, TARGET)
    expected = [distance_m(ORIGIN, p) * math.sin(bearing_rad(ORIGIN, p) - track) for p in points]
    assert computed == pytest.approx(expected, abs=5e-3)  # Vincenty against the tangent plane, 40 m out
    right_of_track = frame.to_latlon(-10.0, -10.0)  # south-west of a south-east leg: to its right
    assert cross_track_m(np.array([right_of_track.lat_deg]), np.array([right_of_track.lon_deg]), ORIGIN, TARGET)[0] > 0


def test_a_leg_of_no_length_has_no_cross_track():
    assert np.isnan(cross_track_m(np.array([ORIGIN.lat_deg]), np.array([ORIGIN.lon_deg]), ORIGIN, ORIGIN)).all()


def test_rms_ignores_nan_and_is_nan_for_nothing():
    assert rms(np.array([3.0, math.nan, -4.0])) == pytest.approx(math.sqrt(12.5))
    assert math.isnan(rms(np.array([math.nan])))


def test_energy_holds_each_reading_until_the_next():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    assert energy_j(t, np.array([20.0, 20.0, 10.0, 99.0]), np.array([2.0, 1.0, 1.0, 99.0])) == pytest.approx(
        40.0 + 40.0 + 10.0)


def test_path_length_of_a_square_walk():
    frame = LocalFrame(ORIGIN.lat_deg, ORIGIN.lon_deg)
    corners = [frame.to_latlon(n, e) for n, e in ((0, 0), (10, 0), (10, 10), (0, 10), (0, 0))]
    length = path_length_m(np.array([p.lat_deg for p in corners]), np.array([p.lon_deg for p in corners]))
    assert length == pytest.approx(40.0, abs=1e-6)


def test_intervals_are_half_open():
    assert in_intervals(np.array([0.0, 1.0, 2.0, 3.0]), [(1.0, 2.0), (3.0, 9.0)]).tolist() == [False, True, False, True]


def test_resample_interpolates_angles_across_the_wrap_and_holds_on_request():
    series = Series(np.array([0.0, 1.0, 2.0]), np.array([3.0, -3.0, -2.5]))
    halfway = resample(series, np.array([0.5]), angular=True)[0]
    assert halfway == pytest.approx(wrap_angle_rad(3.0 + (2 * math.pi - 6.0) / 2))
    assert resample(series, np.array([1.5, 5.0]), hold=True)[0] == -3.0
    assert np.isnan(resample(series, np.array([-1.0, 5.0]))).all()


def test_metrics_of_a_synthetic_run_with_a_known_offset_from_the_leg():
    """A boat sailing parallel to its leg 1.5 m to starboard, with a constant 0.1 rad heading error."""
    frame = LocalFrame(ORIGIN.lat_deg, ORIGIN.lon_deg)
    north_t, east_t = frame.to_ne(TARGET.lat_deg, TARGET.lon_deg)
    length = math.hypot(north_t, east_t)
    unit_n, unit_e = north_t / length, east_t / length
    right_n, right_e = -unit_e, unit_n  # starboard of the direction of travel (heading + 90 deg)
    t = np.arange(0.0, 20.0, 0.1)
    along = t / t[-1] * length
    points = [frame.to_latlon(a * unit_n + 1.5 * right_n, a * unit_e + 1.5 * right_e) for a in along]
    track = Track(t, np.array([p.lat_deg for p in points]), np.array([p.lon_deg for p in points]))
    path = math.atan2(east_t, north_t)
    leg = LegSpan(1, ORIGIN, TARGET, 2.0, 0.0, 20.05, True)
    run = RunData(name="synthetic", source="test", duration_s=20.0,
                  heading_desired=Series(t, np.full(len(t), path)),
                  heading_estimated=Series(t, np.full(len(t), path - 0.1)),
                  speed_setpoint=Series(t, np.full(len(t), 2.0)), speed_estimated=Series(t, np.full(len(t), 1.9)),
                  track_estimated=track, tracking=((0.0, 20.05),), legs=(leg,),
                  voltage=Series(t, np.full(len(t), 25.0)), current=Series(t, np.full(len(t), 2.0)))
    metrics = compute_metrics(run)
    assert metrics.position_source == "estimate"
    assert metrics.cross_track_rms_m == pytest.approx(1.5, abs=1e-3)
    assert metrics.cross_track_max_m == pytest.approx(1.5, abs=1e-3)
    assert metrics.heading_error_rms_rad == pytest.approx(0.1)
    assert metrics.speed_error_mean_m_s == pytest.approx(0.1)
    assert metrics.speed_error_rms_fraction == pytest.approx(0.05)
    (visit,) = metrics.waypoint_visits
    assert visit.closest_m == pytest.approx(1.5, abs=1e-3) and not visit.missed
    assert metrics.distance_m == pytest.approx(length, abs=1e-3)
    assert metrics.energy_j == pytest.approx(25.0 * 2.0 * (t[-1] - t[0]))
    assert metrics.charge_mah == pytest.approx(2.0 * (t[-1] - t[0]) / 3.6)
