"""The seed's attitude estimator: three angle/bias Kalman filters, kept as the measured baseline.

As the thesis builds it (sections 2.2.4-2.2.6):

- roll from the accelerometer angle and gyro x, pitch from the accelerometer
  angle and gyro y, each through an angle/bias Kalman filter;
- the magnetometer sample calibrated and gated (last good sample kept), projected
  onto the water plane with the filtered roll and pitch, and its heading filtered
  with gyro z through a third angle/bias filter;
- the three filters, independent, run as one block-diagonal filterpy filter with
  a single update per step, so the projection uses the roll and pitch predicted
  for this step (the seed used them just after their own update: a difference
  of one gain, ~3 %, times the accelerometer innovation, hundredths of a degree
  at rest);
- true heading = filtered magnetic heading + declination.

Like the seed it treats each body rate as the rate of its Euler angle and takes
the accelerometer as gravity alone, so turns and waves bias it (research
section 3.1); that is what makes it the baseline. The accelerometer angles are
the exact ones of ``accel_tilt`` (the seed's pitch, atan2(ax, az), ignores roll:
5.3 instead of 5 deg at 20 deg of heel). Its faults do not reach the
defaults: tilt compensation is the exact rotation product unless
``tilt_compensation="seed"`` is asked for, the heading innovation is wrapped,
the heading filter starts from the first good compass sample (the seed started
it at 0 deg), and a held compass sample is used only while it is younger than
``mag_hold_limit_s`` (the seed reused it for ever).
"""

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman, AngleBiasTuning
from estimators.angles import wrap_angle_rad
from estimators.base import AttitudeEstimate
from estimators.magnetometer import SEED_MAG_GATE, GatedMagnetometer, MagCalibration, MagGate
from estimators.tilt_compass import (
    accel_tilt,
    tilt_compensated_heading,
    tilt_compensated_heading_seed,
)

_ROLL, _PITCH, _YAW = 0, 1, 2
_NAN = math.nan


@dataclass(frozen=True)
class SeedAttitudeConfig:
    """Settings of the seed attitude estimator.

    Attributes
    ----------
    tuning : AngleBiasTuning
        Noise constants of the three filters (default: the seed's, in radians).
    mag_calibration : MagCalibration
        Hard/soft-iron correction applied to every raw magnetometer sample.
    mag_gate : MagGate or None
        Sample acceptance test (default: the seed's bounds); None accepts all.
    tilt_compensation : {"exact", "seed"}
        "exact" derotates by the product of the roll and pitch rotations; "seed"
        reproduces the seed's dropped cross terms, for baseline comparisons only.
    mag_hold_limit_s : float
        Age beyond which the last good compass sample no longer corrects heading
        (heading then runs on the gyro alone), s; math.inf reproduces the seed.
    max_healthy_angle_std_rad : float
        An angle whose standard deviation exceeds this makes the estimate unhealthy, rad.
    """

    tuning: AngleBiasTuning = SEED_TUNING
    mag_calibration: MagCalibration = field(default_factory=MagCalibration.identity)
    mag_gate: MagGate | None = SEED_MAG_GATE
    tilt_compensation: Literal["exact", "seed"] = "exact"
    mag_hold_limit_s: float = 0.2
    max_healthy_angle_std_rad: float = math.radians(5.0)

    def __post_init__(self) -> None:
        if self.tilt_compensation not in ("exact", "seed"):
            raise ValueError(
                f"tilt_compensation must be 'exact' or 'seed', got {self.tilt_compensation!r}"
            )
        if not self.mag_hold_limit_s >= 0.0:
            raise ValueError(f"mag_hold_limit_s must be >= 0, got {self.mag_hold_limit_s!r}")
        if not self.max_healthy_angle_std_rad > 0.0:
            raise ValueError(
                f"max_healthy_angle_std_rad must be > 0, got {self.max_healthy_angle_std_rad!r}"
            )


class SeedAttitudeEstimator:
    """Roll, pitch and true heading from three independent angle/bias Kalman filters.

    Parameters
    ----------
    config : SeedAttitudeConfig, optional
        Defaults to ``SeedAttitudeConfig()``.

    Notes
    -----
    An update whose accelerometer, gyro, dt or declination is not finite (or dt
    <= 0) is skipped: the state is untouched and the previous estimate comes back
    marked unhealthy. A non-finite magnetometer sample is rejected like a gated
    one and also marks that update unhealthy.
    """

    def __init__(self, config: SeedAttitudeConfig | None = None) -> None:
        self._config = config if config is not None else SeedAttitudeConfig()
        self._heading_from_mag = (
            tilt_compensated_heading
            if self._config.tilt_compensation == "exact"
            else tilt_compensated_heading_seed
        )
        self._max_healthy_variance_rad2 = self._config.max_healthy_angle_std_rad**2
        self._kalman = AngleBiasKalman(self._config.tuning, wraps=(False, False, True))
        self._magnetometer = GatedMagnetometer(self._config.mag_calibration, self._config.mag_gate)
        self.reset()

    def reset(self) -> None:
        """Forget all state: filters zeroed, no compass sample, uninitialised."""
        self._kalman.reset()
        self._magnetometer.reset()
        self._tilt_initialised = False
        self._heading_initialised = False
        self._mag_age_s = math.inf
        self._declination_rad = 0.0
        self._rates_rad_s = np.zeros(3)

    def update(
        self,
        accel_m_s2: np.ndarray,
        gyro_rad_s: np.ndarray,
        mag_t: np.ndarray | None,
        dt_s: float,
        declination_rad: float,
    ) -> AttitudeEstimate:
        """Advance by dt with one IMU sample; see ``estimators.base.AttitudeEstimator``.

        Raises
        ------
        ValueError
            An input vector of the wrong shape (a programming error, not bad data).
        """
        accel = _vector3("accel_m_s2", accel_m_s2)
        gyro = _vector3("gyro_rad_s", gyro_rad_s)
        mag = None if mag_t is None else _vector3("mag_t", mag_t)
        step_valid = (
            bool(np.isfinite(accel).all() and np.isfinite(gyro).all())
            and math.isfinite(dt_s)
            and dt_s > 0.0
            and math.isfinite(declination_rad)
        )
        if not step_valid:
            return self._estimate(mag_accepted=False, inputs_valid=False)

        measured_roll_rad, measured_pitch_rad = accel_tilt(accel)
        if not self._tilt_initialised:
            self._kalman.set_angle(_ROLL, measured_roll_rad)
            self._kalman.set_angle(_PITCH, measured_pitch_rad)
            self._tilt_initialised = True
        self._kalman.predict(gyro, dt_s)

        mag_accepted = mag is not None and self._magnetometer.offer(mag)
        self._mag_age_s = 0.0 if mag_accepted else self._mag_age_s + dt_s
        held_sample_t = self._magnetometer.last_good_t
        measured_heading_rad = _NAN
        if held_sample_t is not None and self._mag_age_s <= self._config.mag_hold_limit_s:
            roll_rad, pitch_rad, _ = self._kalman.angles_rad
            measured_heading_rad = self._heading_from_mag(held_sample_t, roll_rad, pitch_rad)
            if not self._heading_initialised:
                self._kalman.set_angle(_YAW, measured_heading_rad)
                self._heading_initialised = True
        self._kalman.update(np.array([measured_roll_rad, measured_pitch_rad, measured_heading_rad]))

        self._declination_rad = declination_rad
        self._rates_rad_s = gyro - self._kalman.biases_rad_s
        mag_valid = mag is None or bool(np.isfinite(mag).all())
        return self._estimate(mag_accepted=mag_accepted, inputs_valid=mag_valid)

    def _estimate(self, mag_accepted: bool, inputs_valid: bool) -> AttitudeEstimate:
        roll_rad, pitch_rad, magnetic_heading_rad = self._kalman.angles_rad
        variances = self._kalman.angle_variances_rad2
        biases = self._kalman.biases_rad_s
        rates = self._rates_rad_s
        variances.flags.writeable = False
        biases.flags.writeable = False
        healthy = (
            inputs_valid
            and self._tilt_initialised
            and self._heading_initialised
            and bool(np.all(variances <= self._max_healthy_variance_rad2))
        )
        return AttitudeEstimate(
            roll_rad=float(roll_rad),
            pitch_rad=float(pitch_rad),
            yaw_rad=wrap_angle_rad(float(magnetic_heading_rad) + self._declination_rad),
            roll_rate_rad_s=float(rates[0]),
            pitch_rate_rad_s=float(rates[1]),
            yaw_rate_rad_s=float(rates[2]),
            gyro_bias_rad_s=biases,
            angle_variances_rad2=variances,
            mag_accepted=mag_accepted,
            healthy=healthy,
        )


def _vector3(name: str, value: np.ndarray) -> np.ndarray:
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {vector.shape}")
    return vector
