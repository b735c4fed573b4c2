"""Rotations, quaternions and the local NED <-> WGS-84 conversion."""

import math

import numpy as np
import pytest

from sitl.frames import attitude_quaternion, body_rates_from_euler_rates, body_to_ned_matrix, ned_to_body, wrap_pi
from sitl.geodesy import LocalFrame


@pytest.mark.parametrize("angle", [0.0, math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 7.0, -7.0, 1e-12, 2 * math.pi])
def test_wrap_pi_lands_in_half_open_interval_and_keeps_the_direction(angle: float) -> None:
    wrapped = wrap_pi(angle)
    assert -math.pi < wrapped <= math.pi
    assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-12)
    assert math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-12)


def test_pi_and_minus_pi_both_wrap_to_plus_pi() -> None:
    assert wrap_pi(-math.pi) == math.pi
    assert wrap_pi(math.pi) == math.pi


def _quaternion_to_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_matrix_is_a_rotation_and_agrees_with_the_quaternion() -> None:
    rng = np.random.default_rng(3)
    for roll, pitch, yaw in rng.uniform(-1.4, 1.4, size=(50, 3)):
        matrix = np.array(body_to_ned_matrix(roll, pitch, yaw))
        assert np.allclose(matrix @ matrix.T, np.eye(3), atol=1e-12)
        assert math.isclose(np.linalg.det(matrix), 1.0, abs_tol=1e-12)
        quaternion = attitude_quaternion(roll, pitch, yaw)
        assert math.isclose(sum(q * q for q in quaternion), 1.0, abs_tol=1e-12)
        assert np.allclose(_quaternion_to_matrix(*quaternion), matrix, atol=1e-12)


def test_heading_east_maps_body_forward_to_east_and_roll_puts_starboard_down() -> None:
    east_heading = np.array(body_to_ned_matrix(0.0, 0.0, math.pi / 2))
    assert np.allclose(east_heading @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    rolled = np.array(body_to_ned_matrix(0.3, 0.0, 0.0))
    assert (rolled @ [0.0, 1.0, 0.0])[2] > 0.0  # starboard axis points below the horizon
    pitched = np.array(body_to_ned_matrix(0.0, 0.3, 0.0))
    assert (pitched @ [1.0, 0.0, 0.0])[2] < 0.0  # bow above the horizon


def test_gravity_in_body_axes_when_level_and_heeled() -> None:
    gravity = (0.0, 0.0, 9.81)
    level = ned_to_body(body_to_ned_matrix(0.0, 0.0, 1.0), gravity)
    assert np.allclose(level, [0.0, 0.0, 9.81], atol=1e-12)
    roll = 0.2
    heeled = ned_to_body(body_to_ned_matrix(roll, 0.0, 0.0), gravity)
    assert np.allclose(heeled, [0.0, 9.81 * math.sin(roll), 9.81 * math.cos(roll)], atol=1e-12)


def test_body_rates_match_the_derivative_of_the_rotation() -> None:
    rng = np.random.default_rng(5)
    step = 1e-6
    for roll, pitch, yaw, roll_rate, pitch_rate, yaw_rate in rng.uniform(-1.0, 1.0, size=(20, 6)):
        now = np.array(body_to_ned_matrix(roll, pitch, yaw))
        later = np.array(body_to_ned_matrix(roll + roll_rate * step, pitch + pitch_rate * step, yaw + yaw_rate * step))
        skew = now.T @ (later - now) / step  # R^T R_dot = S(omega_body)
        expected = (skew[2, 1], skew[0, 2], skew[1, 0])
        assert np.allclose(body_rates_from_euler_rates(roll, pitch, roll_rate, pitch_rate, yaw_rate), expected, atol=1e-5)


def test_degree_lengths_match_the_wgs84_series_at_the_seed_lake() -> None:
    latitude = 43.936445
    frame = LocalFrame(latitude, 11.4654, 0.0)
    phi = math.radians(latitude)
    # Standard series for WGS-84 degree lengths (metres per degree).
    metres_per_degree_lat = 111132.954 - 559.822 * math.cos(2 * phi) + 1.175 * math.cos(4 * phi)
    metres_per_degree_lon = 111412.84 * math.cos(phi) - 93.5 * math.cos(3 * phi) + 0.118 * math.cos(5 * phi)
    north, east, _ = frame.to_local(latitude + 0.001, 11.4654 + 0.001, 0.0)
    assert math.isclose(north, metres_per_degree_lat * 0.001, rel_tol=1e-5)
    assert math.isclose(east, metres_per_degree_lon * 0.001, rel_tol=1e-5)


def test_round_trip_keeps_float64_resolution() -> None:
    frame = LocalFrame(43.936445, 11.4654, 190.0)
    for north, east, down in [(0.0, 0.0, 0.0), (1234.5, -987.25, 3.0), (-0.001, 0.001, -1.0)]:
        lat, lon, alt = frame.to_geodetic(north, east, down)
        back = frame.to_local(lat, lon, alt)
        assert np.allclose(back, (north, east, down), atol=1e-7)
    assert frame.to_geodetic(0.0, 0.0, 5.0)[2] == 185.0


def test_longitude_wraps_across_the_antimeridian() -> None:
    frame = LocalFrame(0.0, 179.9999, 0.0)
    lat, lon, _ = frame.to_geodetic(0.0, 50.0)
    assert -180.0 <= lon < -179.999
    assert math.isclose(frame.to_local(lat, lon, 0.0)[1], 50.0, abs_tol=1e-6)


@pytest.mark.parametrize("lat, lon", [(90.0, 0.0), (-91.0, 0.0), (0.0, 181.0)])
def test_impossible_origins_are_refused(lat: float, lon: float) -> None:
    with pytest.raises(ValueError, match="origin"):
        LocalFrame(lat, lon)
