"""The seed attitude estimator on synthetic motions with known truth."""

import math

import numpy as np
import pytest
from tests.estimators.synthetic_attitude import (
    EARTH_FIELD_T,
    BoatMotion,
    SensorErrors,
    earth_field_ned,
    imu_samples,
    random_orientations,
    wave_and_turn_motion,
    wrapped_difference_rad,
)

from estimators.angle_bias_kalman import AngleBiasKalman
from estimators.base import AttitudeEstimator
from estimators.magnetometer import TESLA_PER_HMC5883L_COUNT, MagCalibration, fit_ellipsoid
from estimators.seed_attitude import SeedAttitudeConfig, SeedAttitudeEstimator
from estimators.tilt_compass import accel_tilt, tilt_compensated_heading

DECLINATION_RAD = math.radians(4.0)
RATE_HZ = 100.0
DT_S = 1.0 / RATE_HZ
# The seed's own hard iron (offsets +19, +99, -30 counts were added to the raw axes).
HARD_IRON_T = np.array([-19.0, -99.0, 30.0]) * TESLA_PER_HMC5883L_COUNT
SOFT_IRON = np.array([[1.04, 0.02, -0.01], [0.02, 0.97, 0.03], [-0.01, 0.03, 1.01]])


def _errors(mag_noise_t: float = 0.2e-6) -> SensorErrors:
    return SensorErrors(
        gyro_bias_rad_s=np.radians([0.5, -0.4, 0.5]),
        gyro_noise_rad_s=math.radians(0.2),
        accel_noise_m_s2=0.04,
        mag_noise_t=mag_noise_t,
        mag_hard_iron_t=HARD_IRON_T,
        mag_soft_iron=SOFT_IRON,
    )


def _calibration(rng: np.random.Generator) -> MagCalibration:
    """Calibrate as a user would: a fit over a sphere of orientations, before the run."""
    body_fields = np.einsum("nji,j->ni", random_orientations(300, rng), earth_field_ned())
    raw = body_fields @ SOFT_IRON.T + HARD_IRON_T + rng.normal(0.0, 0.2e-6, (300, 3))
    return fit_ellipsoid(raw, EARTH_FIELD_T)


def _static(
    duration_s: float, yaw_rad: float, roll_rad: float = 0.0, pitch_rad: float = 0.0
) -> BoatMotion:
    time_s = np.arange(0.0, duration_s, DT_S)
    count = time_s.size
    return BoatMotion(
        time_s=time_s,
        roll_rad=np.full(count, roll_rad),
        pitch_rad=np.full(count, pitch_rad),
        yaw_rad=np.full(count, yaw_rad),
        body_rate_rad_s=np.zeros((count, 3)),
    )


def _run(
    estimator: SeedAttitudeEstimator,
    accel: np.ndarray,
    gyro: np.ndarray,
    mag: np.ndarray,
) -> np.ndarray:
    """Rows of (roll, pitch, yaw, healthy, mag_accepted) per step."""
    rows = []
    for k in range(accel.shape[0]):
        estimate = estimator.update(accel[k], gyro[k], mag[k], DT_S, DECLINATION_RAD)
        rows.append(
            (
                estimate.roll_rad,
                estimate.pitch_rad,
                estimate.yaw_rad,
                estimate.healthy,
                estimate.mag_accepted,
            )
        )
    return np.array(rows)


def _magnetic_field_ned() -> np.ndarray:
    return earth_field_ned(declination_rad=DECLINATION_RAD)


def _band_deg(values_deg: np.ndarray) -> float:
    """Width of the band holding 99 % of the values (a robust peak-to-peak)."""
    return float(np.percentile(values_deg, 99.5) - np.percentile(values_deg, 0.5))


def test_it_is_an_attitude_estimator() -> None:
    assert isinstance(SeedAttitudeEstimator(), AttitudeEstimator)


def test_static_noise_reduction_as_the_seed_reports() -> None:
    """Raw compass ~5.5 deg peak to peak -> filtered ~0.75 deg (std 1.1 -> 0.14 deg);
    roll and pitch to a few hundredths of a degree (the seed: 5 deg -> < 0.25 deg, and 0.03 deg)."""
    rng = np.random.default_rng(31)
    calibration = _calibration(rng)
    true_yaw = math.radians(30.0)
    motion = _static(40.0, true_yaw)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(mag_noise_t=0.4e-6), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=calibration))
    rows = _run(estimator, accel, gyro, mag)
    settled = slice(2000, None)  # after 20 s

    raw_heading_deg = np.degrees(
        [
            tilt_compensated_heading(calibration.apply(m), *accel_tilt(a)) + DECLINATION_RAD
            for a, m in zip(accel[settled], mag[settled], strict=True)
        ]
    )
    filtered_heading_deg = np.degrees(rows[settled, 2])
    assert _band_deg(raw_heading_deg) > 4.5
    assert _band_deg(filtered_heading_deg) < 1.0
    assert np.std(filtered_heading_deg) < 0.2 * np.std(raw_heading_deg)
    assert np.mean(filtered_heading_deg) == pytest.approx(30.0, abs=0.3)
    raw_roll_deg = np.degrees([accel_tilt(a)[0] for a in accel[settled]])
    assert np.std(np.degrees(rows[settled, 0])) < 0.25 * np.std(raw_roll_deg)
    assert np.std(np.degrees(rows[settled, 0])) < 0.06
    assert rows[settled, 3].all()


def test_gyro_bias_is_estimated_at_rest() -> None:
    rng = np.random.default_rng(32)
    motion = _static(60.0, math.radians(-100.0))
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    biases = []
    for k in range(accel.shape[0]):
        estimate = estimator.update(accel[k], gyro[k], mag[k], DT_S, DECLINATION_RAD)
        biases.append(estimate.gyro_bias_rad_s)
    np.testing.assert_allclose(
        np.degrees(np.mean(biases[-1000:], axis=0)), [0.5, -0.4, 0.5], atol=0.05
    )
    assert np.degrees(estimate.yaw_rate_rad_s) == pytest.approx(0.0, abs=0.6)


def test_tracks_a_simulated_trajectory_within_bounds() -> None:
    """Waves (roll 4 deg at 0.7 Hz, pitch 2 deg at 0.9 Hz) and turns through +-180, 60 deg dip.

    Rotation about the IMU only (no centripetal or surge acceleration), gyro bias
    0.5 deg/s per axis, calibrated compass. Measured here: roll/pitch RMS ~0.1-0.2 deg,
    heading RMS ~0.2 deg, max ~0.7 deg; the bounds leave a factor of about three.
    """
    rng = np.random.default_rng(33)
    calibration = _calibration(rng)
    turns = [(20.0, math.radians(20.0)), (40.0, 0.0), (60.0, math.radians(-30.0)), (80.0, 0.0)]
    motion = wave_and_turn_motion(100.0, RATE_HZ, math.radians(170.0), turns)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    rows = _run(
        SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=calibration)), accel, gyro, mag
    )
    settled = slice(1000, None)
    roll_error_deg = np.degrees(rows[settled, 0] - motion.roll_rad[settled])
    pitch_error_deg = np.degrees(rows[settled, 1] - motion.pitch_rad[settled])
    yaw_error_deg = np.degrees(wrapped_difference_rad(rows[settled, 2], motion.yaw_rad[settled]))
    assert np.sqrt(np.mean(roll_error_deg**2)) < 0.4
    assert np.sqrt(np.mean(pitch_error_deg**2)) < 0.6
    assert np.max(np.abs(roll_error_deg)) < 1.2
    assert np.max(np.abs(pitch_error_deg)) < 1.5
    assert np.sqrt(np.mean(yaw_error_deg**2)) < 0.7
    assert np.max(np.abs(yaw_error_deg)) < 2.5
    assert rows[settled, 3].all()
    assert np.all((rows[:, 2] > -math.pi) & (rows[:, 2] <= math.pi))


def test_heading_crosses_180_the_short_way() -> None:
    """A slow turn from +178 to -178 deg true: the estimate never swings back through 0."""
    rng = np.random.default_rng(34)
    motion = wave_and_turn_motion(
        30.0,
        RATE_HZ,
        math.radians(178.0),
        [(10.0, math.radians(0.2))],
        roll_amplitude_rad=0.0,
        pitch_amplitude_rad=0.0,
    )
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    rows = _run(
        SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng))),
        accel,
        gyro,
        mag,
    )
    yaw_deg = np.degrees(rows[500:, 2])
    assert np.all(np.abs(yaw_deg) > 175.0)
    assert yaw_deg[-1] == pytest.approx(-178.0, abs=0.5)
    assert np.any(yaw_deg > 179.0) and np.any(yaw_deg < -179.0)


def test_true_heading_adds_the_declination_and_wraps() -> None:
    """Magnetic 178 deg plus 4 deg declination is true -178 deg."""
    field = earth_field_ned(declination_rad=0.0)
    mag_yaw = math.radians(178.0)
    body_field = np.array([math.cos(mag_yaw), -math.sin(mag_yaw), 0.0]) * field[0] + [
        0.0,
        0.0,
        field[2],
    ]
    estimator = SeedAttitudeEstimator()
    estimate = estimator.update(
        np.array([0.0, 0.0, -9.81]), np.zeros(3), body_field, DT_S, DECLINATION_RAD
    )
    assert math.degrees(estimate.yaw_rad) == pytest.approx(-178.0, abs=1e-6)


def test_seed_tilt_compensation_is_selectable_and_worse_when_heeled() -> None:
    """Heeled 20 deg, trimmed 5 deg: the seed's projection errs by degrees, the exact one not."""
    rng = np.random.default_rng(35)
    calibration = _calibration(rng)
    worst = {"exact": 0.0, "seed": 0.0}
    for yaw_deg in (-90.0, 0.0, 90.0, 180.0):
        motion = _static(
            8.0, math.radians(yaw_deg), roll_rad=math.radians(20.0), pitch_rad=math.radians(5.0)
        )
        accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
        for tilt in worst:
            config = SeedAttitudeConfig(mag_calibration=calibration, tilt_compensation=tilt)
            rows = _run(SeedAttitudeEstimator(config), accel, gyro, mag)
            error_deg = np.degrees(
                wrapped_difference_rad(np.mean(rows[-200:, 2]), math.radians(yaw_deg))
            )
            worst[tilt] = max(worst[tilt], abs(float(error_deg)))
    assert worst["exact"] < 0.4
    assert worst["seed"] > 1.8  # the closed form gives 2.2 deg at heading -90


def test_non_finite_inputs_are_skipped_and_reported() -> None:
    rng = np.random.default_rng(36)
    motion = _static(10.0, math.radians(60.0))
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    for k in range(500):
        previous = estimator.update(accel[k], gyro[k], mag[k], DT_S, DECLINATION_RAD)
    assert previous.healthy
    bad_steps = [
        (np.array([math.nan, 0.0, -9.8]), gyro[500], mag[500], DT_S, DECLINATION_RAD),
        (accel[500], np.array([0.0, math.inf, 0.0]), mag[500], DT_S, DECLINATION_RAD),
        (accel[500], gyro[500], mag[500], 0.0, DECLINATION_RAD),
        (accel[500], gyro[500], mag[500], math.nan, DECLINATION_RAD),
        (accel[500], gyro[500], mag[500], DT_S, math.nan),
    ]
    for bad in bad_steps:
        estimate = estimator.update(*bad)
        assert not estimate.healthy
        assert not estimate.mag_accepted
        assert estimate.yaw_rad == previous.yaw_rad
        np.testing.assert_array_equal(estimate.angle_variances_rad2, previous.angle_variances_rad2)
    nan_mag = estimator.update(accel[500], gyro[500], np.full(3, math.nan), DT_S, DECLINATION_RAD)
    assert not nan_mag.healthy
    assert not nan_mag.mag_accepted
    assert math.isfinite(nan_mag.yaw_rad)
    for k in range(501, 600):
        estimate = estimator.update(accel[k], gyro[k], mag[k], DT_S, DECLINATION_RAD)
    assert estimate.healthy
    assert math.degrees(estimate.yaw_rad) == pytest.approx(60.0, abs=1.0)


def test_unhealthy_until_a_compass_sample_arrives() -> None:
    rng = np.random.default_rng(37)
    motion = _static(3.0, 0.5)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    for k in range(200):
        assert not estimator.update(accel[k], gyro[k], None, DT_S, DECLINATION_RAD).healthy
    estimate = estimator.update(accel[200], gyro[200], mag[200], DT_S, DECLINATION_RAD)
    assert estimate.mag_accepted
    assert estimate.healthy
    estimator.reset()
    assert not estimator.update(accel[201], gyro[201], None, DT_S, DECLINATION_RAD).healthy


def test_gated_samples_are_rejected_and_a_long_compass_loss_turns_unhealthy() -> None:
    rng = np.random.default_rng(38)
    motion = _static(60.0, 1.0)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    for k in range(1000):
        estimator.update(accel[k], gyro[k], mag[k], DT_S, DECLINATION_RAD)
    saturated = np.array([0.0, 0.0, 80e-6])  # beyond the seed's +-55 uT per axis
    health = []
    for k in range(1000, accel.shape[0]):
        estimate = estimator.update(accel[k], gyro[k], saturated, DT_S, DECLINATION_RAD)
        assert not estimate.mag_accepted
        health.append(estimate.healthy)
    assert all(health[:500])  # 5 s on the gyro alone: still within 5 deg
    assert not health[-1]  # 50 s: the heading variance has outgrown the bound


def test_held_compass_sample_expires_unless_configured_like_the_seed() -> None:
    """Compass lost during a 90 deg turn: by default heading follows the gyro; the seed's
    'keep the last good sample for ever' pins it to the old heading."""
    rng = np.random.default_rng(39)
    motion = wave_and_turn_motion(
        30.0,
        RATE_HZ,
        0.0,
        [(10.0, math.radians(10.0)), (19.0, 0.0)],
        roll_amplitude_rad=0.0,
        pitch_amplitude_rad=0.0,
    )
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    mag[1000:] = np.array([0.0, 0.0, 80e-6])  # gated out from the start of the turn
    calibration = _calibration(rng)
    final_error_deg = {}
    for hold_limit_s in (0.2, math.inf):
        config = SeedAttitudeConfig(mag_calibration=calibration, mag_hold_limit_s=hold_limit_s)
        rows = _run(SeedAttitudeEstimator(config), accel, gyro, mag)
        final_error_deg[hold_limit_s] = abs(
            math.degrees(wrapped_difference_rad(rows[-1, 2], motion.yaw_rad[-1]))
        )
    assert final_error_deg[0.2] < 5.0
    assert final_error_deg[math.inf] > 60.0


def test_wrong_shapes_raise() -> None:
    estimator = SeedAttitudeEstimator()
    with pytest.raises(ValueError, match="accel_m_s2"):
        estimator.update(np.zeros(2), np.zeros(3), None, DT_S, 0.0)
    with pytest.raises(ValueError, match="mag_t"):
        estimator.update(np.zeros(3), np.zeros(3), np.zeros((3, 1)), DT_S, 0.0)


def test_config_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="tilt_compensation"):
        SeedAttitudeConfig(tilt_compensation="sum")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="mag_hold_limit_s"):
        SeedAttitudeConfig(mag_hold_limit_s=-1.0)
    with pytest.raises(ValueError, match="max_healthy_angle_std_rad"):
        SeedAttitudeConfig(max_healthy_angle_std_rad=0.0)


def test_estimate_arrays_are_read_only() -> None:
    estimate = SeedAttitudeEstimator().update(
        np.array([0.0, 0.0, -9.81]), np.zeros(3), None, DT_S, 0.0
    )
    with pytest.raises(TypeError):
        estimate.gyro_bias_rad_s[0] = 1.0  # type: ignore[index]
    with pytest.raises(TypeError):
        estimate.angle_variances_rad2[0] = 1.0  # type: ignore[index]
    with pytest.raises(AttributeError):
        estimate.healthy = True  # type: ignore[misc]


def test_estimate_arrays_keep_their_values_through_later_updates() -> None:
    """The arrays of an estimate are a snapshot: settling, a compass gap and a reset
    afterwards leave them as they were."""
    rng = np.random.default_rng(40)
    motion = _static(20.0, 0.7)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    kept = []
    for k in range(accel.shape[0]):
        sample = None if 1500 <= k < 1600 else mag[k]
        if k == 1800:
            estimator.reset()
        estimate = estimator.update(accel[k], gyro[k], sample, DT_S, DECLINATION_RAD)
        if k % 97 == 0:
            kept.append(
                (estimate, tuple(estimate.gyro_bias_rad_s), tuple(estimate.angle_variances_rad2))
            )
    for estimate, biases, variances in kept:
        np.testing.assert_array_equal(estimate.gyro_bias_rad_s, biases)
        np.testing.assert_array_equal(estimate.angle_variances_rad2, variances)


def test_the_settled_cycle_in_one_go_is_bit_for_bit_the_filters_own_predict_and_update(monkeypatch) -> None:
    rng = np.random.default_rng(11)
    field_t = np.array([2.2e-5, 1.0e-6, 4.0e-5])
    samples = []
    for step in range(8000):
        heel = 0.2 * math.sin(step * 0.003)
        accel = (float(rng.normal(0.0, 0.2)), float(-9.81 * math.sin(heel) + rng.normal(0.0, 0.2)),
                 float(-9.81 * math.cos(heel) + rng.normal(0.0, 0.2)))
        gyro = tuple(float(v) for v in rng.normal(0.0, 0.02, 3))
        yaw = 3.1 + 0.3 * math.sin(step * 0.002)  # across +-180 deg
        mag = (float(field_t[0] * math.cos(yaw)), float(-field_t[0] * math.sin(yaw)), float(field_t[2]))
        if step % 97 == 0:
            mag = (1e-3, 0.0, 0.0)  # out of the gate: rejected, the held sample is used
        elif 3000 <= step < 3030:
            mag = None  # a compass outage longer than the hold limit: heading on the gyro alone
        dt_s = 0.0100004 if step in (2500, 6500) else 0.01  # timestamp jitter now and then
        samples.append((accel, gyro, mag, dt_s))
    with monkeypatch.context() as patch:
        # the reference never takes the settled cycle: always the filter's own predict and update
        patch.setattr(AngleBiasKalman, "settled_step", lambda self, dt_s: None)
        reference = SeedAttitudeEstimator()
        expected = [tuple(reference.update(accel, gyro, mag, dt_s, 0.05)) for accel, gyro, mag, dt_s in samples]
    fused = SeedAttitudeEstimator()
    fused_steps = 0
    for step, (accel, gyro, mag, dt_s) in enumerate(samples):
        fused_steps += fused._kalman.settled_step(dt_s) is not None
        got = fused.update(accel, gyro, mag, dt_s, 0.05)
        assert tuple(got) == expected[step], step
    assert fused_steps > 4000  # settled (after ~1150 steps, and again after the outage): the fused cycle ran
