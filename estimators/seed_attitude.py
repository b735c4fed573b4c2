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
section 3.1); that is what makes it the baseline. Told the velocity over ground
(``set_ground_velocity``), it takes the centripetal acceleration of a turn out
of the accelerometer first: uncorrected, a turn at 1.7 m/s and 0.7 rad/s tilts
the apparent vertical by 7 deg, and the compass, tilt-compensated by it, errs
by up to that times tan(dip): 12 deg at Lake Vicchio, 40 deg at 71 N, where the
field dips 81 deg and a boat steering by it spins. The accelerometer angles are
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
from typing import Literal, Sequence

import numpy as np

from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman, AngleBiasTuning
from estimators.angles import wrap_angle_rad
from estimators.base import AttitudeEstimate
from estimators.magnetometer import (
    SEED_MAG_GATE,
    SEED_MAG_GATE_FIELD_T,
    GatedMagnetometer,
    MagCalibration,
    MagGate,
    gate_around_field,
)
from estimators.tilt_compass import (
    accel_tilt_xyz,
    tilt_compensated_heading_seed_xyz,
    tilt_compensated_heading_xyz,
)

_ROLL, _PITCH, _YAW = 0, 1, 2
_FLOAT64 = np.dtype(np.float64)
_new_record = tuple.__new__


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
    mag_gate_field_t : float or None
        The Earth field ``mag_gate`` was set around, tesla (default: the seed's, Italy's).
        The gate then follows the place: it spans every field on Earth until
        ``expect_field`` gives the field expected at the boat, and is moved around that
        one. None keeps ``mag_gate`` as given wherever the boat is (the seed's own
        behaviour: its bounds reject the real field in Sydney or Alaska).
    tilt_compensation : {"exact", "seed"}
        "exact" derotates by the product of the roll and pitch rotations; "seed"
        reproduces the seed's dropped cross terms, for baseline comparisons only.
    centripetal_correction : bool
        Take the centripetal acceleration (yaw rate x velocity over ground, from
        ``set_ground_velocity``) out of the accelerometer before it measures roll and
        pitch; False ignores the velocity, as the seed did.
    mag_hold_limit_s : float
        Age beyond which the last good compass sample no longer corrects heading
        (heading then runs on the gyro alone), s; math.inf reproduces the seed.
    max_healthy_angle_std_rad : float
        An angle whose standard deviation exceeds this makes the estimate unhealthy, rad.
    """

    tuning: AngleBiasTuning = SEED_TUNING
    mag_calibration: MagCalibration = field(default_factory=MagCalibration.identity)
    mag_gate: MagGate | None = SEED_MAG_GATE
    mag_gate_field_t: float | None = SEED_MAG_GATE_FIELD_T
    tilt_compensation: Literal["exact", "seed"] = "exact"
    centripetal_correction: bool = True
    mag_hold_limit_s: float = 0.2
    max_healthy_angle_std_rad: float = math.radians(5.0)

    def __post_init__(self) -> None:
        if self.tilt_compensation not in ("exact", "seed"):
            raise ValueError(
                f"tilt_compensation must be 'exact' or 'seed', got {self.tilt_compensation!r}"
            )
        if self.mag_gate_field_t is not None and not (
            math.isfinite(self.mag_gate_field_t) and self.mag_gate_field_t > 0.0
        ):
            raise ValueError(f"mag_gate_field_t must be finite and > 0, got {self.mag_gate_field_t!r}")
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
            tilt_compensated_heading_xyz
            if self._config.tilt_compensation == "exact"
            else tilt_compensated_heading_seed_xyz
        )
        self._mag_hold_limit_s = self._config.mag_hold_limit_s
        self._max_healthy_variance_rad2 = self._config.max_healthy_angle_std_rad**2
        self._kalman = AngleBiasKalman(self._config.tuning, wraps=(False, False, True))
        self._judged_variances: np.ndarray | None = None
        self._variances = (math.nan, math.nan, math.nan)
        self._variances_within_bound = False
        self._magnetometer = GatedMagnetometer(self._config.mag_calibration, self._gate_for(None))
        self.reset()

    def _gate_for(self, expected_t: float | None) -> MagGate | None:
        gate, set_for_t = self._config.mag_gate, self._config.mag_gate_field_t
        if gate is None or set_for_t is None:
            return gate
        return gate_around_field(gate, set_for_t, expected_t)

    def expect_field(self, total_t: float) -> None:
        """Gate the compass around ``total_t``, the Earth field expected where the boat is (the
        World Magnetic Model's total there), tesla; the place is kept across ``reset``.

        Raises
        ------
        ValueError
            When ``total_t`` is not finite and > 0.
        """
        if not (math.isfinite(total_t) and total_t > 0.0):
            raise ValueError(f"expected field must be finite and > 0 T, got {total_t!r}")
        self._magnetometer.set_gate(self._gate_for(total_t))

    def set_ground_velocity(self, velocity_ne_m_s: tuple[float, float] | None) -> None:
        """The boat's velocity over ground (north, east; a GPS fix's), m/s, held until the next
        call; None (no fix) or a non-finite one forgets it. Ignored unless ``centripetal_correction``."""
        usable = (velocity_ne_m_s is not None and self._config.centripetal_correction
                  and math.isfinite(velocity_ne_m_s[0]) and math.isfinite(velocity_ne_m_s[1]))
        self._ground_velocity_ne = (float(velocity_ne_m_s[0]), float(velocity_ne_m_s[1])) if usable else None

    def reset(self) -> None:
        """Forget all state: filters zeroed, no compass sample, uninitialised."""
        self._kalman.reset()
        self._magnetometer.reset()
        self._tilt_initialised = False
        self._heading_initialised = False
        self._mag_age_s = math.inf
        self._declination_rad = 0.0
        self._true_heading_rad = 0.0
        self._rates_rad_s = (0.0, 0.0, 0.0)
        self._ground_velocity_ne: tuple[float, float] | None = None

    @property
    def covariance_settled(self) -> bool:
        """The filters' covariance has reached its fixed point (updates then cost less).

        Updates then run filterpy's steady-state calls, with the same results; see
        ``estimators.angle_bias_kalman``.
        """
        return self._kalman.settled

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
        f_x, f_y, f_z = _floats3("accel_m_s2", accel_m_s2)
        rate_x, rate_y, rate_z = _floats3("gyro_rad_s", gyro_rad_s)
        mag = None if mag_t is None else _floats3("mag_t", mag_t)
        isfinite = math.isfinite
        inputs = (f_x, f_y, f_z, rate_x, rate_y, rate_z, dt_s, declination_rad)
        # A finite sum means every input is finite (NaN and inf propagate); only an overflow of
        # huge finite inputs needs the one-by-one test.
        step_valid = dt_s > 0.0 and (isfinite(sum(inputs)) or all(map(isfinite, inputs)))
        if not step_valid:
            angles, biases = self._kalman.angles_and_biases()
            return self._estimate(angles, biases, mag_accepted=False, inputs_valid=False)

        kalman = self._kalman
        if self._ground_velocity_ne is not None and self._heading_initialised:
            # specific force = gravity + omega x v in body axes; for a boat omega ~ (0, 0, r)
            north, east = self._ground_velocity_ne
            cos_yaw, sin_yaw = math.cos(self._true_heading_rad), math.sin(self._true_heading_rad)
            f_x += rate_z * (east * cos_yaw - north * sin_yaw)
            f_y -= rate_z * (north * cos_yaw + east * sin_yaw)
        measured_roll_rad, measured_pitch_rad = accel_tilt_xyz(f_x, f_y, f_z)
        if not self._tilt_initialised:
            kalman.set_angle(_ROLL, measured_roll_rad)
            kalman.set_angle(_PITCH, measured_pitch_rad)
            self._tilt_initialised = True
        mag_accepted = mag is not None and self._magnetometer.offer_xyz(*mag)
        self._mag_age_s = 0.0 if mag_accepted else self._mag_age_s + dt_s
        held_sample_t = self._magnetometer.last_good_xyz_t
        compass_usable = held_sample_t is not None and self._mag_age_s <= self._mag_hold_limit_s
        settled = kalman.settled_step(dt_s) if compass_usable and self._heading_initialised else None
        if settled is not None:
            state = self._settled_cycle(settled, rate_x, rate_y, rate_z, measured_roll_rad, measured_pitch_rad,
                                        held_sample_t)
        else:
            predicted = kalman.predict((rate_x, rate_y, rate_z), dt_s)
            measured_heading_rad = math.nan
            if compass_usable:
                measured_heading_rad = self._heading_from_mag(*held_sample_t, predicted[0], predicted[2])
                if not self._heading_initialised:
                    kalman.set_angle(_YAW, measured_heading_rad)
                    self._heading_initialised = True
            state = kalman.update((measured_roll_rad, measured_pitch_rad, measured_heading_rad))

        self._declination_rad = declination_rad
        self._true_heading_rad = state[4] + declination_rad
        angles = (state[0], state[2], state[4])
        biases = (state[1], state[3], state[5])
        self._rates_rad_s = (rate_x - biases[0], rate_y - biases[1], rate_z - biases[2])
        mag_valid = mag is None or isfinite(sum(mag)) or all(map(isfinite, mag))
        return self._estimate(angles, biases, mag_accepted=mag_accepted, inputs_valid=mag_valid)

    def _settled_cycle(
        self,
        settled: tuple[list[float], float, tuple[tuple[float, float], ...]],
        rate_x: float,
        rate_y: float,
        rate_z: float,
        measured_roll_rad: float,
        measured_pitch_rad: float,
        held_sample_t: tuple[float, float, float],
    ) -> list[float]:
        """Predict, heading from the predicted tilt, update: ``AngleBiasKalman.settled_step``'s arithmetic
        for the three channels written out, bit for bit what ``predict`` and ``update`` give settled."""
        state, step_s, ((roll_gain, roll_bias_gain), (pitch_gain, pitch_bias_gain), (yaw_gain, yaw_bias_gain)) = settled
        state[0] = (state[0] + -step_s * state[1]) + step_s * rate_x
        state[2] = (state[2] + -step_s * state[3]) + step_s * rate_y
        predicted_yaw = state[4] = wrap_angle_rad((state[4] + -step_s * state[5]) + step_s * rate_z)
        measured_heading_rad = self._heading_from_mag(*held_sample_t, state[0], state[2])
        innovation = measured_roll_rad - state[0]
        state[0] = state[0] + roll_gain * innovation
        state[1] += roll_bias_gain * innovation
        innovation = measured_pitch_rad - state[2]
        state[2] = state[2] + pitch_gain * innovation
        state[3] += pitch_bias_gain * innovation
        innovation = (predicted_yaw + wrap_angle_rad(measured_heading_rad - predicted_yaw)) - predicted_yaw
        state[4] = wrap_angle_rad(predicted_yaw + yaw_gain * innovation)
        state[5] += yaw_bias_gain * innovation
        return state

    def _estimate(
        self, angles: Sequence[float], biases: Sequence[float], mag_accepted: bool, inputs_valid: bool
    ) -> AttitudeEstimate:
        roll_rad, pitch_rad, magnetic_heading_rad = angles
        covariance_view = self._kalman.angle_variances_rad2
        if covariance_view is not self._judged_variances:
            # Settled, the filter hands out the same covariance every step: read and judge it once.
            bound = self._max_healthy_variance_rad2
            self._judged_variances = covariance_view
            roll_variance, pitch_variance, heading_variance = covariance_view.tolist()
            self._variances = (roll_variance, pitch_variance, heading_variance)
            self._variances_within_bound = all(v <= bound for v in self._variances)
        healthy = (
            inputs_valid
            and self._tilt_initialised
            and self._heading_initialised
            and self._variances_within_bound
        )
        roll_rate, pitch_rate, yaw_rate = self._rates_rad_s
        # tuple.__new__ in field order: the NamedTuple constructor is a Python function (0.25 us, 100 times a second)
        return _new_record(AttitudeEstimate, (
            roll_rad,
            pitch_rad,
            wrap_angle_rad(magnetic_heading_rad + self._declination_rad),
            roll_rate,
            pitch_rate,
            yaw_rate,
            tuple(biases),
            self._variances,
            mag_accepted,
            healthy,
        ))


def _floats3(name: str, value: np.ndarray | tuple[float, float, float]) -> tuple[float, float, float]:
    """A 3-vector's components as floats; ValueError naming the input if it is not (3,)."""
    if type(value) is tuple and len(value) == 3:
        x, y, z = value
        return float(x), float(y), float(z)
    if type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == (3,):
        x, y, z = value.tolist()
        return x, y, z
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {vector.shape}")
    x, y, z = vector.tolist()
    return x, y, z
