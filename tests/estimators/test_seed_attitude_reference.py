"""The seed attitude estimator against a plain reference implementation, over long runs.

The reference below restates the estimator in the simplest form: three scalar
angle/bias filters written out as the thesis section 2.3 recursion in floats,
the magnetometer calibrated and gated with plain numpy, the tilt compensation
as the product of explicit rotation matrices. The estimator takes shortcuts for
speed (filterpy's diagonal inverse, steady-state calls once the covariance has
settled, shared matrices for time steps within 1e-9, float maths); none may
move a result by more than 1e-9 rad.
"""

import math

import numpy as np
import pytest
from tests.estimators.synthetic_attitude import (
    imu_samples,
    rotation_x,
    rotation_y,
    wave_and_turn_motion,
)
from tests.estimators.test_seed_attitude import (
    DECLINATION_RAD,
    RATE_HZ,
    _calibration,
    _errors,
    _magnetic_field_ned,
)

from estimators.base import AttitudeEstimate
from estimators.seed_attitude import SeedAttitudeConfig, SeedAttitudeEstimator

ANGLE_TOLERANCE_RAD = 1e-9


def _wrap(angle_rad: float) -> float:
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


class _ScalarAngleBiasFilter:
    """x = [angle, bias], F = [[1, -dt], [0, 1]], H = [1, 0], P <- (I - K H) P."""

    def __init__(self, config: SeedAttitudeConfig, wraps: bool) -> None:
        self.q_angle = config.tuning.angle_noise_rad2_s
        self.q_bias = config.tuning.bias_noise_rad2_s3
        self.r_angle = config.tuning.measurement_variance_rad2
        self.wraps = wraps
        self.angle = 0.0
        self.bias = 0.0
        self.p00 = self.p01 = self.p10 = self.p11 = 0.0

    def set_angle(self, angle_rad: float) -> None:
        self.angle = _wrap(angle_rad) if self.wraps else angle_rad

    def predict(self, rate: float, dt: float) -> None:
        self.angle += dt * (rate - self.bias)
        if self.wraps:
            self.angle = _wrap(self.angle)
        p00, p01, p10, p11 = self.p00, self.p01, self.p10, self.p11
        self.p00 = p00 - dt * p10 - dt * p01 + dt * dt * p11 + self.q_angle * dt
        self.p01 = p01 - dt * p11
        self.p10 = p10 - dt * p11
        self.p11 = p11 + self.q_bias * dt

    def update(self, measured_angle: float) -> None:
        innovation = measured_angle - self.angle
        if self.wraps:
            innovation = _wrap(innovation)
        s = self.p00 + self.r_angle
        k0, k1 = self.p00 / s, self.p10 / s
        self.angle += k0 * innovation
        self.bias += k1 * innovation
        if self.wraps:
            self.angle = _wrap(self.angle)
        p00, p01 = self.p00, self.p01
        self.p00 -= k0 * p00
        self.p01 -= k0 * p01
        self.p10 -= k1 * p00
        self.p11 -= k1 * p01


class _ReferenceEstimator:
    """The estimator's specification, step by step (see ``estimators.seed_attitude``)."""

    def __init__(self, config: SeedAttitudeConfig) -> None:
        self.config = config
        self.filters = [
            _ScalarAngleBiasFilter(config, wraps=False),
            _ScalarAngleBiasFilter(config, wraps=False),
            _ScalarAngleBiasFilter(config, wraps=True),
        ]
        self.tilt_initialised = False
        self.heading_initialised = False
        self.mag_age_s = math.inf
        self.held_mag_t: np.ndarray | None = None
        self.declination_rad = 0.0
        self.rates = [0.0, 0.0, 0.0]

    def _mag_accepted(self, raw: np.ndarray) -> bool:
        if not np.isfinite(raw).all():
            return False
        calibration = self.config.mag_calibration
        corrected = calibration.soft_iron_correction @ (raw - calibration.hard_iron_t)
        gate = self.config.mag_gate
        if gate is not None:
            if not np.all(np.abs(raw) < gate.axis_limit_t):
                return False
            if not gate.min_norm_t < np.linalg.norm(corrected) < gate.max_norm_t:
                return False
        self.held_mag_t = corrected
        return True

    def _heading(self, mag_t: np.ndarray, roll: float, pitch: float) -> float:
        if self.config.tilt_compensation == "exact":
            level = rotation_y(pitch) @ rotation_x(roll) @ mag_t
            return math.atan2(-level[1], level[0])
        level_y = math.cos(roll) * mag_t[1] - math.sin(roll) * mag_t[2]
        level_x = math.cos(pitch) * mag_t[0] + math.sin(pitch) * mag_t[2]
        return math.atan2(-level_y, level_x)

    def update(
        self,
        accel: np.ndarray,
        gyro: np.ndarray,
        mag: np.ndarray | None,
        dt: float,
        declination_rad: float,
    ) -> tuple[float, ...]:
        valid = (
            np.isfinite(accel).all()
            and np.isfinite(gyro).all()
            and math.isfinite(dt)
            and dt > 0.0
            and math.isfinite(declination_rad)
        )
        if not valid:
            return self._estimate(mag_accepted=False, inputs_valid=False)
        roll_filter, pitch_filter, heading_filter = self.filters
        measured_roll = math.atan2(-accel[1], -accel[2])
        measured_pitch = math.atan2(accel[0], math.hypot(accel[1], accel[2]))
        if not self.tilt_initialised:
            roll_filter.set_angle(measured_roll)
            pitch_filter.set_angle(measured_pitch)
            self.tilt_initialised = True
        for channel_filter, rate in zip(self.filters, gyro, strict=True):
            channel_filter.predict(float(rate), dt)
        mag_accepted = mag is not None and self._mag_accepted(mag)
        self.mag_age_s = 0.0 if mag_accepted else self.mag_age_s + dt
        if self.held_mag_t is not None and self.mag_age_s <= self.config.mag_hold_limit_s:
            # Projected with the roll and pitch predicted for this step, before their update.
            measured_heading = self._heading(self.held_mag_t, roll_filter.angle, pitch_filter.angle)
            if not self.heading_initialised:
                heading_filter.set_angle(measured_heading)
                self.heading_initialised = True
            heading_filter.update(measured_heading)
        roll_filter.update(measured_roll)
        pitch_filter.update(measured_pitch)
        self.declination_rad = declination_rad
        self.rates = [float(g) - f.bias for g, f in zip(gyro, self.filters, strict=True)]
        mag_valid = mag is None or bool(np.isfinite(mag).all())
        return self._estimate(mag_accepted=mag_accepted, inputs_valid=mag_valid)

    def _estimate(self, mag_accepted: bool, inputs_valid: bool) -> tuple[float, ...]:
        bound = self.config.max_healthy_angle_std_rad**2
        variances = [f.p00 for f in self.filters]
        healthy = (
            inputs_valid
            and self.tilt_initialised
            and self.heading_initialised
            and all(v <= bound for v in variances)
        )
        return (
            self.filters[0].angle,
            self.filters[1].angle,
            _wrap(self.filters[2].angle + self.declination_rad),
            *self.rates,
            *(f.bias for f in self.filters),
            *variances,
            float(mag_accepted),
            float(healthy),
        )


def _estimate_row(estimate: AttitudeEstimate) -> tuple[float, ...]:
    return (
        estimate.roll_rad,
        estimate.pitch_rad,
        estimate.yaw_rad,
        estimate.roll_rate_rad_s,
        estimate.pitch_rate_rad_s,
        estimate.yaw_rate_rad_s,
        *estimate.gyro_bias_rad_s,
        *estimate.angle_variances_rad2,
        float(estimate.mag_accepted),
        float(estimate.healthy),
    )


def _vehicle_time_steps(count: int) -> np.ndarray:
    """dt as the vehicle computes it: differences of time_usec * 1e-6 (float jitter)."""
    time_s = np.arange(count, dtype=np.int64) * round(1e6 / RATE_HZ) * 1e-6
    return np.diff(time_s, prepend=-1.0 / RATE_HZ)


def _long_run_inputs() -> tuple[np.ndarray, np.ndarray, list[np.ndarray | None], np.ndarray]:
    """150 s of waves and turns through +-180 deg, with every kind of disturbance."""
    rng = np.random.default_rng(41)
    turns = [(20.0, math.radians(15.0)), (50.0, 0.0), (80.0, math.radians(-25.0)), (110.0, 0.0)]
    motion = wave_and_turn_motion(150.0, RATE_HZ, math.radians(170.0), turns)
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    dt_s = _vehicle_time_steps(accel.shape[0])
    dt_s[6000:6400] = 0.008  # a faster IMU for 3.2 s
    dt_s[9000:9200] = 0.02
    dt_s[7000] = 0.0  # skipped steps
    dt_s[7001] = math.nan
    accel[7002] = math.nan
    mag[8000:8100] = np.array([0.0, 0.0, 80e-6])  # gated out for 1 s: the held sample expires
    mag[8500] = math.nan
    samples: list[np.ndarray | None] = list(mag)
    for k in (*range(3000, 3050), *range(4000, 4010)):  # no new sample (0.5 s, 0.1 s)
        samples[k] = None
    return accel, gyro, samples, dt_s


@pytest.mark.parametrize("seed_like", [False, True], ids=["default", "seed-like"])
def test_long_run_matches_the_reference_to_1e_9_rad(seed_like: bool) -> None:
    """15 000 steps, a reset at 100 s: angles, rates, biases within 1e-9, flags identical.

    The run must also exercise the settled (steady-state) path for most of its steps,
    or the comparison would not cover it.
    """
    accel, gyro, mag, dt_s = _long_run_inputs()
    calibration = _calibration(np.random.default_rng(42))
    config = (
        SeedAttitudeConfig(
            mag_calibration=calibration, tilt_compensation="seed", mag_hold_limit_s=math.inf
        )
        if seed_like
        # A health bound that the heading std (0.03 deg settled) crosses in the compass gap.
        else SeedAttitudeConfig(
            mag_calibration=calibration, max_healthy_angle_std_rad=math.radians(0.05)
        )
    )
    estimator = SeedAttitudeEstimator(config)
    reference = _ReferenceEstimator(config)
    rows, expected_rows, settled_steps = [], [], 0
    for k in range(accel.shape[0]):
        if k == 10000:
            estimator.reset()
            reference = _ReferenceEstimator(config)
        step = (accel[k], gyro[k], mag[k], float(dt_s[k]), DECLINATION_RAD)
        rows.append(_estimate_row(estimator.update(*step)))
        expected_rows.append(reference.update(*step))
        settled_steps += estimator.covariance_settled
    actual, expected = np.array(rows), np.array(expected_rows)

    yaw_difference = np.remainder(actual[:, 2] - expected[:, 2] + math.pi, 2 * math.pi) - math.pi
    assert np.abs(yaw_difference).max() < ANGLE_TOLERANCE_RAD
    for columns in ([0, 1], slice(3, 9)):  # roll, pitch; rates and biases
        np.testing.assert_allclose(
            actual[:, columns], expected[:, columns], rtol=0, atol=ANGLE_TOLERANCE_RAD
        )
    np.testing.assert_allclose(actual[:, 9:12], expected[:, 9:12], rtol=1e-9, atol=0)
    np.testing.assert_array_equal(actual[:, 12:], expected[:, 12:])
    assert settled_steps > 0.5 * accel.shape[0]
    # The disturbances did happen: rejected samples, unhealthy steps, an unmeasured heading.
    assert 0 < expected[:, 12].sum() < accel.shape[0] - 100
    assert 0 < expected[:, 13].sum() < accel.shape[0]


def test_settles_under_vehicle_timestamp_jitter_and_again_after_a_compass_loss() -> None:
    """dt jitters by ~1e-14 s; the covariance still settles, ~11 s after start or a disturbance."""
    rng = np.random.default_rng(43)
    motion = wave_and_turn_motion(40.0, RATE_HZ, 0.3, [])
    accel, gyro, mag = imu_samples(motion, _magnetic_field_ned(), _errors(), rng)
    dt_s = _vehicle_time_steps(accel.shape[0])
    assert len(set(dt_s[1:].tolist())) > 3
    estimator = SeedAttitudeEstimator(SeedAttitudeConfig(mag_calibration=_calibration(rng)))
    settled = []
    for k in range(accel.shape[0]):
        sample = None if 2000 <= k < 2030 else mag[k]
        estimator.update(accel[k], gyro[k], sample, float(dt_s[k]), DECLINATION_RAD)
        settled.append(estimator.covariance_settled)
    first = settled.index(True)
    assert 1000 < first < 1300
    assert all(settled[first:2000])
    assert not any(settled[2021:2900])  # the held sample expired: heading unmeasured
    again = settled.index(True, 2021)
    assert again < 3400
    assert all(settled[again:])
