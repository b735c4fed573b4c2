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
predict+update costs about what one 2-state one does (``python benchmarks/estimator.py``).

filterpy's per-call overhead is kept down without changing its arithmetic:

- F, B and Q are built once per time step and cached; a dt within 1e-9 relative
  of the step in use reuses its matrices. That covers the rounding jitter of
  differencing float timestamps (t = time_usec * 1e-6 gives a 10 ms step as
  dt = 0.01 s +- 1e-14 s at t = 100 s, +- 5e-12 s at t = 10 h). Sharing moves an
  angle by at most 1e-9 dt times the rate per step: 1e-11 rad at 1 rad/s and
  dt = 10 ms, ~1e-14 rad for the real jitter.
- H, R and the z buffer are built once per subset of measured channels; z is
  filled in place.
- filterpy's ``inv`` hook is its ``inv_diagonal``. The innovation covariance
  S = H P H^T + R is diagonal: H picks one angle per row from distinct blocks of
  a block-diagonal P, so the off-diagonal entries of H P H^T are sums of exact
  zeros, and R is diagonal. The reciprocal of its diagonal is then its exact
  inverse.
- Once the covariance recursion reaches an exact floating-point fixed point
  (the posterior P after a predict+update with every channel measured equals
  the one before it, bit for bit; ~1150 steps at dt = 0.01 s with the seed's
  tuning), the next steps with the same time step and every channel measured
  would recompute the same prior P, gain K and posterior P, bit for bit. They
  skip the covariance algebra and update x alone with that K, in plain floats,
  channel by channel: F, B, H and K are block diagonal, so each angle and bias
  takes the same products and sums as filterpy's ``predict_steadystate`` /
  ``update_steadystate`` would make, without numpy's per-call cost (the
  results agree to rounding, 1e-15 rad). A different time step or a missing
  measurement writes x back into the filter and drops back to the full
  recursion from the prior P the full predict would have produced.

``tests/estimators`` checks S, and the whole filter, against a filterpy filter
run the generic way (``np.linalg.inv``, full recursion every step).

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
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import itemgetter

import numpy as np
from filterpy.common import inv_diagonal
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


_SAME_STEP_RELATIVE = 1e-9
"""Time steps closer than this, relative, share F, B and Q (float timestamp jitter)."""
_MAX_CACHED_TIME_STEPS = 16
"""Time steps whose F, B, Q are kept; a jittering dt takes a few values, not hundreds."""


def _same_step(dt_s: float, reference_dt_s: float) -> bool:
    """dt within ``_SAME_STEP_RELATIVE`` of a (positive) reference step; False for NaN."""
    return abs(dt_s - reference_dt_s) <= _SAME_STEP_RELATIVE * reference_dt_s


@dataclass(frozen=True, eq=False)
class _TimeStepModel:
    """F, B and Q of the block filter for one time step dt_s (s)."""

    dt_s: float
    transition: np.ndarray
    control: np.ndarray
    process_noise: np.ndarray


@dataclass(frozen=True, eq=False)
class _MeasurementModel:
    """H, R and the z buffer for one subset of measured channels.

    ``pick`` takes the measured angles (in channel order, one per row of z) out of
    the n given ones; ``wrapping_rows`` holds (row of z, channel) of the wrapping
    channels; ``measurement_values`` is z as a flat (rows,) view.
    """

    row_count: int
    pick: Callable[[Sequence[float]], float | tuple[float, ...]]
    wrapping_rows: tuple[tuple[int, int], ...]
    matrix: np.ndarray
    noise: np.ndarray
    measurement: np.ndarray
    measurement_values: np.ndarray


@dataclass(frozen=True, eq=False)
class _SteadyState:
    """A time step and measurement set at whose covariance fixed point the filter sits.

    ``prior_covariance`` is the P every predict with that time step produces there;
    ``gains`` holds (angle gain, bias gain) per channel, the nonzero entries of K there.
    """

    time_step: _TimeStepModel
    measurement: _MeasurementModel
    prior_covariance: np.ndarray
    gains: tuple[tuple[float, float], ...]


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
    touching its bias or covariance. Rates and angles may be given as an ndarray
    of shape (n,) or as a tuple of n floats (the cheaper form).
    """

    def __init__(self, tuning: AngleBiasTuning, wraps: Sequence[bool]) -> None:
        if len(wraps) < 1:
            raise ValueError("AngleBiasKalman needs at least one channel, got wraps=[]")
        self._tuning = tuning
        self._wraps = tuple(bool(w) for w in wraps)
        self._wrap_state_rows = tuple(2 * i for i, w in enumerate(self._wraps) if w)
        n = len(self._wraps)
        self._n = n
        self._filter = KalmanFilter(dim_x=2 * n, dim_z=n, dim_u=n)
        self._filter.R = np.eye(n) * tuning.measurement_variance_rad2
        self._filter.inv = inv_diagonal
        self._q_diagonal = np.tile([tuning.angle_noise_rad2_s, tuning.bias_noise_rad2_s3], n)
        self._rates = np.zeros(n)
        self._rates_column = self._rates.reshape(n, 1)
        self._dt_s = math.nan
        self._time_step: _TimeStepModel | None = None
        self._time_steps: dict[float, _TimeStepModel] = {}
        self._measurement_models: dict[tuple[bool, ...], _MeasurementModel] = {}
        self._all_measured = (True,) * n
        self._variances_of: np.ndarray | None = None
        self._variances = np.zeros(0)
        self.reset()

    @property
    def channel_count(self) -> int:
        """Number of independent angle channels."""
        return self._n

    def reset(self) -> None:
        """Zero every angle, bias and covariance (the seed's start-up state)."""
        self._filter.x = np.zeros((2 * self._n, 1))
        self._filter.P = np.zeros((2 * self._n, 2 * self._n))
        self._steady: _SteadyState | None = None
        self._steady_state_values: list[float] | None = None
        self._pending_prior: np.ndarray | None = None
        self._cycle_start_covariance: np.ndarray | None = None

    def set_angle(self, channel: int, angle_rad: float) -> None:
        """Set one channel's angle estimate, rad, leaving its bias and covariance."""
        if not 0 <= channel < self._n:
            raise IndexError(f"channel {channel} out of range 0..{self._n - 1}")
        if not math.isfinite(angle_rad):
            raise ValueError(f"channel {channel}: angle must be finite, got {angle_rad!r}")
        value = wrap_angle_rad(angle_rad) if self._wraps[channel] else angle_rad
        if self._steady_state_values is not None:
            self._steady_state_values[2 * channel] = value
        else:
            self._filter.x[2 * channel, 0] = value

    def predict(self, rates_rad_s: np.ndarray | Sequence[float], dt_s: float) -> Sequence[float]:
        """Propagate every channel by its gyro rate over dt; returns the predicted state.

        Parameters
        ----------
        rates_rad_s : ndarray, shape (n,), or tuple of n floats
            Measured rate of each channel's angle, rad/s (bias not removed).
        dt_s : float
            Time step, s, > 0.

        Returns
        -------
        sequence of float
            ``[angle_0, bias_0, angle_1, bias_1, ...]`` after the prediction (read it, do not keep it).
        """
        rates = rates_rad_s if type(rates_rad_s) is tuple and len(rates_rad_s) == self._n else (
            self._channel_values("rates_rad_s", rates_rad_s))
        if not math.isfinite(sum(rates)) and not all(map(math.isfinite, rates)):  # a finite sum: all finite
            raise ValueError(f"rates_rad_s must be {self._n} finite values, got {rates_rad_s!r}")
        if dt_s != self._dt_s:
            self._use_time_step(dt_s)
        steady = self._steady
        state = self._steady_state_values
        if (
            state is not None
            and steady is not None
            and self._pending_prior is None
            and steady.time_step is self._time_step
        ):
            step_s = steady.time_step.dt_s
            for channel, rate in enumerate(rates):
                row = 2 * channel
                state[row] = (state[row] + -step_s * state[row + 1]) + step_s * rate
            for row in self._wrap_state_rows:
                state[row] = wrap_angle_rad(state[row])
            self._pending_prior = steady.prior_covariance
            return state
        self._leave_steady_state()
        self._rates[:] = rates
        self._cycle_start_covariance = self._filter.P
        self._filter.predict(u=self._rates_column)
        self._wrap_state()
        return self._filter.x.ravel().tolist()

    def update(self, angles_rad: np.ndarray | Sequence[float]) -> Sequence[float]:
        """Correct the channels with measured angles (NaN marks a channel not measured); returns the state.

        Parameters
        ----------
        angles_rad : ndarray, shape (n,), or tuple of n floats
            Measured angle per channel, rad; NaN (or infinite) entries are skipped.

        Returns
        -------
        sequence of float
            ``[angle_0, bias_0, angle_1, bias_1, ...]`` after the correction (read it, do not keep it).
        """
        angles = angles_rad if type(angles_rad) is tuple and len(angles_rad) == self._n else (
            self._channel_values("angles_rad", angles_rad))
        measured = self._all_measured if math.isfinite(sum(angles)) else tuple(map(math.isfinite, angles))
        model = self._measurement_models.get(measured)
        if model is None:
            if not any(measured):
                self._leave_steady_state()
                self._cycle_start_covariance = None
                return self._filter.x.ravel().tolist()
            model = self._measurement_model(measured)
        steady = self._steady
        state = self._steady_state_values
        if (
            state is not None
            and self._pending_prior is not None
            and steady is not None
            and model is steady.measurement
        ):
            wraps = self._wraps
            for channel, (angle_gain, bias_gain) in enumerate(steady.gains):
                row = 2 * channel
                predicted = state[row]
                measured = angles[channel]
                if wraps[channel]:
                    measured = predicted + wrap_angle_rad(measured - predicted)
                innovation = measured - predicted
                state[row] = predicted + angle_gain * innovation
                state[row + 1] += bias_gain * innovation
            for row in self._wrap_state_rows:
                state[row] = wrap_angle_rad(state[row])
            self._pending_prior = None
            return state
        self._leave_steady_state()
        values = model.measurement_values
        values[:] = model.pick(angles)
        filter_state = self._filter.x
        for row, channel in model.wrapping_rows:
            predicted = filter_state.item(2 * channel)
            values[row] = predicted + wrap_angle_rad(angles[channel] - predicted)
        prior_covariance = self._filter.P
        self._filter.update(model.measurement, R=model.noise, H=model.matrix)
        self._settle_if_fixed_point(model, prior_covariance)
        self._wrap_state()
        return self._steady_state_values if self._steady_state_values is not None else self._filter.x.ravel().tolist()

    def settled_step(self, dt_s: float) -> tuple[list[float], float, tuple[tuple[float, float], ...]] | None:
        """(live state, step, gains) when ``predict(dt_s)`` and a full ``update`` would both run settled, else None.

        For a caller that runs the settled cycle of its own channels in one go (the seed
        estimator: 100 cycles a second, where two calls and their loops cost more than the
        arithmetic). It must change the state in place exactly as ``predict`` and ``update``
        do when settled: per channel ``angle = (angle + -step * bias) + step * rate``, wrap,
        then ``angle = angle + k_angle * innovation`` and ``bias += k_bias * innovation``, wrap.
        The covariance stays at its fixed point.
        """
        steady = self._steady
        state = self._steady_state_values
        if (state is None or steady is None or self._pending_prior is not None or dt_s != self._dt_s
                or steady.time_step is not self._time_step
                or steady.measurement is not self._measurement_models.get(self._all_measured)):
            return None
        return state, steady.time_step.dt_s, steady.gains

    def angles_and_biases(self) -> tuple[list[float], list[float]]:
        """Angle (rad) and gyro-bias (rad/s) estimate per channel, as two lists of floats."""
        state = self._steady_state_values
        if state is None:
            state = self._filter.x.ravel().tolist()
        return state[0::2], state[1::2]

    @property
    def angles_rad(self) -> np.ndarray:
        """Angle estimate per channel, rad, shape (n,) (a copy)."""
        angles, _ = self.angles_and_biases()
        return np.array(angles)

    @property
    def biases_rad_s(self) -> np.ndarray:
        """Gyro-bias estimate per channel, rad/s, shape (n,) (a copy)."""
        _, biases = self.angles_and_biases()
        return np.array(biases)

    @property
    def angle_variances_rad2(self) -> np.ndarray:
        """Angle variance per channel (P00 of each block), rad^2, shape (n,), read-only.

        A view of the covariance of this step, whose values never change: the
        filter replaces P at each step instead of writing into it (so the view of
        the last covariance asked about is kept and handed out again while it holds).
        """
        covariance = self._filter.P if self._pending_prior is None else self._pending_prior
        if covariance is not self._variances_of:
            self._variances_of = covariance
            self._variances = covariance.diagonal()[0::2]
        return self._variances

    @property
    def bias_variances_rad2_s2(self) -> np.ndarray:
        """Gyro-bias variance per channel (P11 of each block), (rad/s)^2, shape (n,), read-only."""
        covariance = self._filter.P if self._pending_prior is None else self._pending_prior
        return covariance.diagonal()[1::2]

    @property
    def covariance(self) -> np.ndarray:
        """The whole covariance P, order [angle_0, bias_0, angle_1, ...], (2n, 2n) (a copy)."""
        covariance = self._filter.P if self._pending_prior is None else self._pending_prior
        return covariance.copy()

    @property
    def settled(self) -> bool:
        """The covariance sits at its fixed point: steps update the state alone, in floats."""
        return self._steady is not None

    def _channel_values(
        self, name: str, values: np.ndarray | Sequence[float]
    ) -> Sequence[float]:
        if type(values) is tuple and len(values) == self._n:
            return values
        array = np.asarray(values, dtype=float)
        if array.shape != (self._n,):
            raise ValueError(f"{name} must have shape ({self._n},), got {array.shape}")
        floats: list[float] = array.tolist()
        return floats

    def _use_time_step(self, dt_s: float) -> None:
        model = self._time_steps.get(dt_s)
        if model is None:
            current = self._time_step
            if current is not None and _same_step(dt_s, current.dt_s):
                model = current
            else:
                model = self._time_step_model(dt_s)
            if len(self._time_steps) >= _MAX_CACHED_TIME_STEPS:
                self._time_steps.clear()
            self._time_steps[dt_s] = model
        self._filter.F = model.transition
        self._filter.B = model.control
        self._filter.Q = model.process_noise
        self._time_step = model
        self._dt_s = dt_s

    def _time_step_model(self, dt_s: float) -> _TimeStepModel:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        transition = np.eye(2 * self._n)
        control = np.zeros((2 * self._n, self._n))
        for channel in range(self._n):
            transition[2 * channel, 2 * channel + 1] = -dt_s
            control[2 * channel, channel] = dt_s
        return _TimeStepModel(dt_s, transition, control, np.diag(self._q_diagonal * dt_s))

    def _measurement_model(self, measured: tuple[bool, ...]) -> _MeasurementModel:
        channels = [c for c, m in enumerate(measured) if m]
        size = len(channels)
        matrix = np.zeros((size, 2 * self._n))
        for row, channel in enumerate(channels):
            matrix[row, 2 * channel] = 1.0
        measurement = np.zeros((size, 1))
        model = _MeasurementModel(
            row_count=size,
            pick=itemgetter(*channels),
            wrapping_rows=tuple((r, c) for r, c in enumerate(channels) if self._wraps[c]),
            matrix=matrix,
            noise=np.eye(size) * self._tuning.measurement_variance_rad2,
            measurement=measurement,
            measurement_values=measurement.reshape(size),
        )
        self._measurement_models[measured] = model
        return model

    def _settle_if_fixed_point(
        self, model: _MeasurementModel, prior_covariance: np.ndarray
    ) -> None:
        """After a full update: enter the steady state if this cycle left P unchanged."""
        start = self._cycle_start_covariance
        self._cycle_start_covariance = None
        if (
            start is not None
            and self._time_step is not None
            and model.row_count == self._n
            and self._filter.P.tobytes() == start.tobytes()
        ):
            gain = self._filter.K
            gains = tuple((gain.item(2 * c, c), gain.item(2 * c + 1, c)) for c in range(self._n))
            self._steady = _SteadyState(self._time_step, model, prior_covariance, gains)
            self._steady_state_values = self._filter.x.ravel().tolist()

    def _leave_steady_state(self) -> None:
        """Back to the full recursion, from the prior P if a steady predict is pending."""
        if self._steady_state_values is not None:
            self._filter.x = np.array(self._steady_state_values).reshape(2 * self._n, 1)
            self._steady_state_values = None
        if self._pending_prior is not None:
            self._filter.P = self._pending_prior
            self._pending_prior = None
        self._steady = None

    def _wrap_state(self) -> None:
        state = self._filter.x
        for row in self._wrap_state_rows:
            state[row, 0] = wrap_angle_rad(state.item(row))
