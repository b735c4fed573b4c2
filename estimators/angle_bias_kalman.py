"""The seed's angle / gyro-bias Kalman filter, for one or several independent angles.

Each channel estimates x = [angle (rad), gyro bias (rad/s)] from a gyro rate
(the input) and a direct measurement of the angle (accelerometer tilt or
compass heading). The equations are those of the thesis, section 2.3 (the
``Kalman.h`` filter the seed took from the ArduIMU/TKJ code)::

    predict   angle <- angle + dt * (rate - bias)
              P     <- F P F^T + diag(q_angle, q_bias) * dt,   F = [[1, -dt], [0, 1]]
    update    y = z - angle,   S = P00 + r_angle,   K = P[:, 0] / S
              x <- x + K y,    P <- (I - K H) P,    H = [1, 0]

filterpy's ``KalmanFilter`` carries them out. Several channels run as one
block-diagonal filterpy filter (state [angle_0, bias_0, angle_1, bias_1, ...]):
mathematically identical to independent filters, since every matrix stays block
diagonal. filterpy's cost is mostly per call, not per state: one 6-state
predict+update costs about what one 2-state one does, so three channels cost
~26 us here against ~74 us as three filters (``python -m estimators.bench``).

Units of the seed's constants: the thesis documents the call as
``getAngle(newAngle [deg], newRate [deg/s], dt [s])``, so Q_angle = 0.001,
Q_bias = 0.003 and R_angle = 0.03 are in deg^2/s, (deg/s)^2/s and deg^2.
``SEED_TUNING`` holds them times (pi/180)^2, in rad units. The gains depend only
on the ratios of the three constants (the covariance starts at zero), so the
angles and biases come out the same whichever unit the constants are read in;
what the conversion gets right is the covariance itself, which the estimators
report as angle variances in rad^2 and judge health by (read as radians, the
seed's constants would claim variances 3283 times too large).

Wrapping channels (heading) get their innovation wrapped to (-pi, pi] and their
angle kept in (-pi, pi], so a measurement of +179 deg against an estimate of
-179 deg pulls the short way (2 deg), not 358 deg the long way.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from estimators.angles import wrap_angle_rad

_RAD_PER_DEG = math.pi / 180.0


@dataclass(frozen=True)
class AngleBiasTuning:
    """Noise constants of one angle/bias channel, in radian units.

    Attributes
    ----------
    angle_noise_rad2_s : float
        Q_angle: angle process-noise density, rad^2/s (added to P00 as q * dt).
    bias_noise_rad2_s3 : float
        Q_bias: gyro-bias random-walk density, (rad/s)^2/s (added to P11 as q * dt).
    measurement_variance_rad2 : float
        R_angle: variance of one angle measurement, rad^2.
    """

    angle_noise_rad2_s: float
    bias_noise_rad2_s3: float
    measurement_variance_rad2: float

    def __post_init__(self) -> None:
        for name in ("angle_noise_rad2_s", "bias_noise_rad2_s3", "measurement_variance_rad2"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"AngleBiasTuning.{name} must be finite and >= 0, got {value!r}")
        if self.measurement_variance_rad2 == 0.0:
            raise ValueError("AngleBiasTuning.measurement_variance_rad2 must be > 0, got 0.0")

    @classmethod
    def from_degrees(
        cls, q_angle_deg2_s: float, q_bias_deg2_s3: float, r_angle_deg2: float
    ) -> "AngleBiasTuning":
        """Build a tuning from constants given in degree units (as the seed's code).

        Parameters
        ----------
        q_angle_deg2_s : float
            Q_angle, deg^2/s.
        q_bias_deg2_s3 : float
            Q_bias, (deg/s)^2/s.
        r_angle_deg2 : float
            R_angle, deg^2.
        """
        scale = _RAD_PER_DEG**2
        return cls(q_angle_deg2_s * scale, q_bias_deg2_s3 * scale, r_angle_deg2 * scale)


SEED_TUNING = AngleBiasTuning.from_degrees(
    q_angle_deg2_s=0.001, q_bias_deg2_s3=0.003, r_angle_deg2=0.03
)
"""The seed's Q_angle = 0.001, Q_bias = 0.003, R_angle = 0.03 (degree units), in radians."""


@dataclass(frozen=True)
class _MeasurementModel:
    """H, R and the wrapping rows for one subset of measured channels."""

    channels: list[int]
    matrix: np.ndarray
    noise: np.ndarray
    wrapping_rows: tuple[int, ...]


class AngleBiasKalman:
    """Independent angle/bias Kalman filters run as one block-diagonal filterpy filter.

    Parameters
    ----------
    tuning : AngleBiasTuning
        Noise constants shared by every channel.
    wraps : sequence of bool
        One entry per channel: True for an angle that wraps at +-pi (heading).

    Notes
    -----
    As in the seed, the state and covariance start at zero; ``set_angle`` puts a
    first measurement into a channel's angle (the seed's ``setAngle``) without
    touching its bias or covariance.
    """

    def __init__(self, tuning: AngleBiasTuning, wraps: Sequence[bool]) -> None:
        if len(wraps) < 1:
            raise ValueError("AngleBiasKalman needs at least one channel, got wraps=[]")
        self._tuning = tuning
        self._wraps = tuple(bool(w) for w in wraps)
        self._wrap_indices = tuple(i for i, w in enumerate(self._wraps) if w)
        n = len(self._wraps)
        self._n = n
        self._filter = KalmanFilter(dim_x=2 * n, dim_z=n, dim_u=n)
        self._filter.B = np.zeros((2 * n, n))
        self._filter.R = np.eye(n) * tuning.measurement_variance_rad2
        self._q_diagonal = np.tile([tuning.angle_noise_rad2_s, tuning.bias_noise_rad2_s3], n)
        self._dt_s = math.nan
        self._measurement_models: dict[tuple[bool, ...], _MeasurementModel] = {}
        self.reset()

    @property
    def channel_count(self) -> int:
        """Number of independent angle channels."""
        return self._n

    def reset(self) -> None:
        """Zero every angle, bias and covariance (the seed's start-up state)."""
        self._filter.x = np.zeros((2 * self._n, 1))
        self._filter.P = np.zeros((2 * self._n, 2 * self._n))

    def set_angle(self, channel: int, angle_rad: float) -> None:
        """Set one channel's angle estimate, rad, leaving its bias and covariance."""
        if not 0 <= channel < self._n:
            raise IndexError(f"channel {channel} out of range 0..{self._n - 1}")
        if not math.isfinite(angle_rad):
            raise ValueError(f"channel {channel}: angle must be finite, got {angle_rad!r}")
        self._filter.x[2 * channel, 0] = (
            wrap_angle_rad(angle_rad) if self._wraps[channel] else angle_rad
        )

    def predict(self, rates_rad_s: np.ndarray, dt_s: float) -> None:
        """Propagate every channel by its gyro rate over dt.

        Parameters
        ----------
        rates_rad_s : ndarray, shape (n,)
            Measured rate of each channel's angle, rad/s (bias not removed).
        dt_s : float
            Time step, s, > 0.
        """
        rates = np.asarray(rates_rad_s, dtype=float)
        if rates.shape != (self._n,) or not np.isfinite(rates).all():
            raise ValueError(f"rates_rad_s must be {self._n} finite values, got {rates_rad_s!r}")
        if dt_s != self._dt_s:
            self._set_time_step(dt_s)
        self._filter.predict(u=rates.reshape(self._n, 1))
        self._wrap_state()

    def update(self, angles_rad: np.ndarray) -> None:
        """Correct the channels with measured angles; NaN marks a channel not measured.

        Parameters
        ----------
        angles_rad : ndarray, shape (n,)
            Measured angle per channel, rad; NaN entries are skipped.
        """
        angles = np.asarray(angles_rad, dtype=float)
        if angles.shape != (self._n,):
            raise ValueError(f"angles_rad must have shape ({self._n},), got {angles.shape}")
        measured = tuple(np.isfinite(angles).tolist())
        if not any(measured):
            return
        model = self._measurement_model(measured)
        predicted = model.matrix @ self._filter.x
        innovation = angles[model.channels].reshape(-1, 1) - predicted
        for row in model.wrapping_rows:
            innovation[row, 0] = wrap_angle_rad(innovation[row, 0])
        self._filter.update(predicted + innovation, R=model.noise, H=model.matrix)
        self._wrap_state()

    @property
    def angles_rad(self) -> np.ndarray:
        """Angle estimate per channel, rad, shape (n,) (a copy)."""
        angles: np.ndarray = self._filter.x[0::2, 0].copy()
        return angles

    @property
    def biases_rad_s(self) -> np.ndarray:
        """Gyro-bias estimate per channel, rad/s, shape (n,) (a copy)."""
        biases: np.ndarray = self._filter.x[1::2, 0].copy()
        return biases

    @property
    def angle_variances_rad2(self) -> np.ndarray:
        """Angle variance per channel (P00 of each block), rad^2, shape (n,)."""
        return np.diag(self._filter.P)[0::2].copy()

    @property
    def bias_variances_rad2_s2(self) -> np.ndarray:
        """Gyro-bias variance per channel (P11 of each block), (rad/s)^2, shape (n,)."""
        return np.diag(self._filter.P)[1::2].copy()

    def _set_time_step(self, dt_s: float) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        transition = np.eye(2 * self._n)
        control = self._filter.B
        for channel in range(self._n):
            transition[2 * channel, 2 * channel + 1] = -dt_s
            control[2 * channel, channel] = dt_s
        self._filter.F = transition
        self._filter.Q = np.diag(self._q_diagonal * dt_s)
        self._dt_s = dt_s

    def _measurement_model(self, measured: tuple[bool, ...]) -> _MeasurementModel:
        model = self._measurement_models.get(measured)
        if model is None:
            channels = [c for c, m in enumerate(measured) if m]
            matrix = np.zeros((len(channels), 2 * self._n))
            for row, channel in enumerate(channels):
                matrix[row, 2 * channel] = 1.0
            model = _MeasurementModel(
                channels=channels,
                matrix=matrix,
                noise=np.eye(len(channels)) * self._tuning.measurement_variance_rad2,
                wrapping_rows=tuple(r for r, c in enumerate(channels) if self._wraps[c]),
            )
            self._measurement_models[measured] = model
        return model

    def _wrap_state(self) -> None:
        for channel in self._wrap_indices:
            self._filter.x[2 * channel, 0] = wrap_angle_rad(self._filter.x[2 * channel, 0])
