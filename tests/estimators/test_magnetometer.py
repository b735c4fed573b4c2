"""Magnetometer calibration, the seed's gate, and the ellipsoid fit on synthetic hard/soft iron."""

import math

import numpy as np
import pytest
from tests.estimators.synthetic_attitude import (
    EARTH_FIELD_T,
    earth_field_ned,
    field_body,
    random_orientations,
    wrapped_difference_rad,
)

from estimators.magnetometer import (
    SEED_MAG_GATE,
    TESLA_PER_HMC5883L_COUNT,
    GatedMagnetometer,
    MagCalibration,
    MagCalibrationError,
    MagGate,
    fit_ellipsoid,
)
from estimators.tilt_compass import tilt_compensated_heading

# Research section 3.4's check case: hard iron (120, -80, 250) mG, ~5 % soft iron, 2 mG noise.
HARD_IRON_T = np.array([12.0e-6, -8.0e-6, 25.0e-6])
SOFT_IRON = np.array([[1.05, 0.03, -0.02], [0.03, 0.96, 0.03], [-0.02, 0.03, 1.02]])
NOISE_T = 0.2e-6


def _sphere_samples(rng: np.random.Generator, count: int, distortion: np.ndarray) -> np.ndarray:
    field_ned = earth_field_ned()
    body_fields = np.einsum("nji,j->ni", random_orientations(count, rng), field_ned)
    return body_fields @ distortion.T + HARD_IRON_T + rng.normal(0.0, NOISE_T, (count, 3))


def test_apply_subtracts_offset_then_multiplies() -> None:
    calibration = MagCalibration(
        hard_iron_t=np.array([1e-6, 0.0, -2e-6]), soft_iron_correction=np.diag([2.0, 1.0, 0.5])
    )
    corrected = calibration.apply(np.array([3e-6, 5e-6, 2e-6]))
    np.testing.assert_allclose(corrected, [4e-6, 5e-6, 2e-6], atol=1e-18)


def test_identity_changes_nothing_and_arrays_are_frozen() -> None:
    calibration = MagCalibration.identity()
    sample = np.array([20e-6, -3e-6, 40e-6])
    np.testing.assert_array_equal(calibration.apply(sample), sample)
    with pytest.raises(ValueError):
        calibration.hard_iron_t[0] = 1.0
    with pytest.raises(AttributeError):
        calibration.hard_iron_t = np.zeros(3)  # type: ignore[misc]


def test_calibration_rejects_bad_shapes_and_singular_matrix() -> None:
    with pytest.raises(MagCalibrationError, match="hard_iron_t"):
        MagCalibration(hard_iron_t=np.zeros(2), soft_iron_correction=np.eye(3))
    with pytest.raises(MagCalibrationError, match="soft_iron_correction"):
        MagCalibration(hard_iron_t=np.zeros(3), soft_iron_correction=np.full((3, 3), math.nan))
    with pytest.raises(MagCalibrationError, match="singular"):
        MagCalibration(hard_iron_t=np.zeros(3), soft_iron_correction=np.diag([1.0, 1.0, 0.0]))


def test_seed_gate_numbers_in_tesla() -> None:
    """600, 420, 585 counts at 1090 counts/G = 55.05, 38.53, 53.67 uT (1 G = 100 uT)."""
    assert pytest.approx(100e-6 / 1090) == TESLA_PER_HMC5883L_COUNT
    assert SEED_MAG_GATE.axis_limit_t == pytest.approx(55.046e-6, rel=1e-4)
    assert SEED_MAG_GATE.min_norm_t == pytest.approx(38.532e-6, rel=1e-4)
    assert SEED_MAG_GATE.max_norm_t == pytest.approx(53.670e-6, rel=1e-4)


@pytest.mark.parametrize(
    ("sample_t", "accepted"),
    [
        ((23e-6, 2e-6, 41e-6), True),  # the Earth field near Vicchio, 47 uT
        ((0.0, 0.0, 39e-6), True),
        ((0.0, 0.0, 38e-6), False),  # inside the inner sphere
        ((31.5e-6, 31.5e-6, 31.5e-6), False),  # 54.6 uT: outside the outer sphere
        ((0.0, 0.0, 56e-6), False),  # one axis beyond +-55 uT
        ((0.0, -56e-6, 0.0), False),
    ],
)
def test_seed_gate_decisions(sample_t: tuple[float, float, float], accepted: bool) -> None:
    sample = np.array(sample_t)
    assert SEED_MAG_GATE.accepts(sample, sample) is accepted


def test_gate_tests_raw_axes_and_corrected_norm() -> None:
    """A big hard-iron offset puts a raw axis out of bounds even when the corrected norm is fine."""
    gate = MagGate(axis_limit_t=50e-6, min_norm_t=40e-6, max_norm_t=55e-6)
    raw = np.array([70e-6, 0.0, 0.0])
    assert not gate.accepts(raw, np.array([47e-6, 0.0, 0.0]))
    assert gate.accepts(np.array([45e-6, 0.0, 0.0]), np.array([47e-6, 0.0, 0.0]))


def test_gate_rejects_bad_settings() -> None:
    with pytest.raises(ValueError, match="axis_limit_t"):
        MagGate(axis_limit_t=0.0, min_norm_t=1e-6, max_norm_t=2e-6)
    with pytest.raises(ValueError, match="min_norm_t < max_norm_t"):
        MagGate(axis_limit_t=1e-4, min_norm_t=3e-6, max_norm_t=2e-6)


def test_gated_magnetometer_keeps_the_last_good_sample() -> None:
    calibration = MagCalibration(
        hard_iron_t=np.array([1e-6, 0.0, 0.0]), soft_iron_correction=np.eye(3)
    )
    magnetometer = GatedMagnetometer(calibration, SEED_MAG_GATE)
    assert magnetometer.last_good_t is None
    assert magnetometer.offer(np.array([24e-6, 2e-6, 41e-6]))
    good = magnetometer.last_good_t
    np.testing.assert_allclose(good, [23e-6, 2e-6, 41e-6])
    assert not magnetometer.offer(np.array([0.0, 0.0, 90e-6]))
    assert not magnetometer.offer(np.array([math.nan, 0.0, 41e-6]))
    np.testing.assert_array_equal(magnetometer.last_good_t, good)
    magnetometer.reset()
    assert magnetometer.last_good_t is None


def test_gated_magnetometer_without_gate_accepts_any_finite_sample() -> None:
    magnetometer = GatedMagnetometer(MagCalibration.identity(), gate=None)
    assert magnetometer.offer(np.array([0.0, 0.0, 500e-6]))
    assert not magnetometer.offer(np.array([math.inf, 0.0, 0.0]))
    with pytest.raises(ValueError, match="shape"):
        magnetometer.offer(np.zeros(4))


def test_ellipsoid_fit_recovers_known_hard_and_soft_iron() -> None:
    rng = np.random.default_rng(21)
    samples = _sphere_samples(rng, 400, SOFT_IRON)
    calibration = fit_ellipsoid(samples, EARTH_FIELD_T)
    # A symmetric positive definite distortion: the rotation-free correction is its inverse.
    np.testing.assert_allclose(calibration.hard_iron_t, HARD_IRON_T, atol=0.1e-6)
    np.testing.assert_allclose(
        calibration.soft_iron_correction, np.linalg.inv(SOFT_IRON), atol=3e-3
    )
    assert calibration.fit_residual_rms_t is not None
    assert 0.7 * NOISE_T < calibration.fit_residual_rms_t < 1.5 * NOISE_T


def test_ellipsoid_fit_with_a_rotated_distortion_still_restores_the_field_norm() -> None:
    """A distortion with a rotation part: the norm comes back, the rotation stays (unobservable)."""
    rng = np.random.default_rng(22)
    rotation = random_orientations(1, rng)[0]
    distortion = rotation @ SOFT_IRON
    calibration = fit_ellipsoid(_sphere_samples(rng, 400, distortion), EARTH_FIELD_T)
    fresh = _sphere_samples(rng, 200, distortion)
    norms = np.linalg.norm([calibration.apply(sample) for sample in fresh], axis=1)
    assert np.sqrt(np.mean((norms - EARTH_FIELD_T) ** 2)) < 2 * NOISE_T
    correction_times_distortion = calibration.soft_iron_correction @ distortion
    np.testing.assert_allclose(
        correction_times_distortion @ correction_times_distortion.T, np.eye(3), atol=0.02
    )


def test_ellipsoid_fit_beats_the_seed_min_max_offsets_on_heading() -> None:
    """Level heading error over 360 deg: ellipsoid fit ~0.1 deg, the seed's min/max offsets more."""
    rng = np.random.default_rng(23)
    samples = _sphere_samples(rng, 400, SOFT_IRON)
    ellipsoid = fit_ellipsoid(samples, EARTH_FIELD_T)
    min_max = MagCalibration(
        hard_iron_t=(samples.max(axis=0) + samples.min(axis=0)) / 2, soft_iron_correction=np.eye(3)
    )
    field_ned = earth_field_ned()
    errors = {"ellipsoid": [], "min_max": []}
    for yaw_deg in range(-180, 180, 5):
        yaw = math.radians(yaw_deg)
        raw = SOFT_IRON @ field_body(field_ned, 0.0, 0.0, yaw) + HARD_IRON_T
        for name, calibration in (("ellipsoid", ellipsoid), ("min_max", min_max)):
            heading = tilt_compensated_heading(calibration.apply(raw), 0.0, 0.0)
            errors[name].append(abs(math.degrees(wrapped_difference_rad(heading, yaw))))
    assert max(errors["ellipsoid"]) < 0.3
    assert max(errors["min_max"]) > 2.0


def test_ellipsoid_fit_refuses_a_yaw_only_swing() -> None:
    rng = np.random.default_rng(24)
    field_ned = earth_field_ned()
    samples = np.array(
        [
            SOFT_IRON @ field_body(field_ned, 0.0, 0.0, yaw) + HARD_IRON_T
            for yaw in np.linspace(-3, 3, 200)
        ]
    ) + rng.normal(0.0, NOISE_T, (200, 3))
    with pytest.raises(MagCalibrationError, match="orientations"):
        fit_ellipsoid(samples, EARTH_FIELD_T)


def test_ellipsoid_fit_input_errors() -> None:
    rng = np.random.default_rng(25)
    samples = _sphere_samples(rng, 50, SOFT_IRON)
    with pytest.raises(MagCalibrationError, match="at least 12"):
        fit_ellipsoid(samples[:5], EARTH_FIELD_T)
    with pytest.raises(MagCalibrationError, match=r"shape \(N, 3\)"):
        fit_ellipsoid(samples[:, :2], EARTH_FIELD_T)
    broken = samples.copy()
    broken[17, 1] = math.nan
    with pytest.raises(MagCalibrationError, match="row 17"):
        fit_ellipsoid(broken, EARTH_FIELD_T)
    with pytest.raises(MagCalibrationError, match="field_t"):
        fit_ellipsoid(samples, 0.0)
    with pytest.raises(MagCalibrationError, match="do not spread"):
        fit_ellipsoid(np.tile(samples[0], (20, 1)), EARTH_FIELD_T)
