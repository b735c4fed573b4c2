"""Position and velocity over ground in a local north-east plane: a filterpy Kalman filter.

State x = [north, east, v_north, v_east] (m, m/s), driven by the IMU's horizontal
acceleration (the specific force rotated to NED, gravity added back) as a known input:

    x' = F x + B a,  F = [[I, dt I], [0, I]],  B = [[dt^2/2 I], [dt I]],
    Q = B B^T sigma_a^2 + a velocity random walk (its position part q dt^3/3, velocity q dt)

The GPS reports where the boat was ``delay`` seconds ago. As ArduPilot's EKF does, the filter
itself runs at that delayed horizon: each fix is fused against the state at its own time,
and the output the vehicle reads is that state brought up to now through the accelerations
held since (a ring of about a second of samples). Position and velocity are gated separately
by their normalised innovation: a position jump the velocity does not confirm (a glitch) is
refused while the Doppler velocity keeps the estimate going; refused for longer than
``glitch_reset_s`` the position is reset to the GPS (a lasting jump was real). Without fixes
the covariance grows by the process noise alone: an outage is reported as it is.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from filterpy.kalman import KalmanFilter

_H_POSITION = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
_H_VELOCITY = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class PositionVelocityTuning:
    """Noise and gate settings (SI).

    Attributes
    ----------
    accel_sigma_m_s2 : float
        Error of the IMU's horizontal acceleration from sample to sample (noise, vibration), m/s^2.
    velocity_walk_m2_s3 : float
        Velocity random walk, m^2/s^3: what slowly wandering tilt errors (each 0.5 deg is
        0.09 m/s^2) do to the integrated acceleration. 0.1 makes the velocity 1.4 m/s uncertain
        after 20 s without GPS, as the simulator's truth finds it.
    position_gate_sigmas, velocity_gate_sigmas : float
        A fix whose innovation is further than this many standard deviations is refused.
    glitch_reset_s : float
        Refused positions for this long reset the position to the GPS, s.
    history_s : float
        Accelerations kept to bring a late fix up to now: more than the receiver's delay, s.
    initial_velocity_sigma_m_s : float
        Velocity uncertainty at the first fix.
    """

    accel_sigma_m_s2: float = 0.25
    velocity_walk_m2_s3: float = 0.1
    position_gate_sigmas: float = 5.0
    velocity_gate_sigmas: float = 5.0
    glitch_reset_s: float = 15.0
    history_s: float = 1.0
    initial_velocity_sigma_m_s: float = 1.0


class FusionResult(NamedTuple):
    """What became of one fix: each part accepted or refused, and their normalised innovations."""

    position_accepted: bool
    velocity_accepted: bool
    position_test_ratio: float
    """Innovation over the gate (1 = at the gate), position."""
    velocity_test_ratio: float
    position_reset: bool
    """The position was reset to the GPS after refusals lasting ``glitch_reset_s``."""


class PositionVelocityEstimate(NamedTuple):
    """The estimate now: local position and velocity with their variances (m, m/s, m^2, m^2/s^2)."""

    north_m: float
    east_m: float
    v_north_m_s: float
    v_east_m_s: float
    position_variance_m2: float
    """Per horizontal axis (the larger of the two), including the receiver's own stated error."""
    velocity_variance_m2_s2: float


def horizontal_acceleration_ne(specific_force_m_s2: tuple[float, float, float], roll_rad: float,
                               pitch_rad: float, yaw_rad: float) -> tuple[float, float]:
    """The north and east acceleration, m/s^2, from a body specific force and the attitude.

    a_n = R_nb f_b + (0, 0, g): only the horizontal rows of R_nb are needed (gravity is vertical).
    """
    f_x, f_y, f_z = specific_force_m_s2
    sr, cr = math.sin(roll_rad), math.cos(roll_rad)
    sp, cp = math.sin(pitch_rad), math.cos(pitch_rad)
    sy, cy = math.sin(yaw_rad), math.cos(yaw_rad)
    north = cy * cp * f_x + (cy * sp * sr - sy * cr) * f_y + (cy * sp * cr + sy * sr) * f_z
    east = sy * cp * f_x + (sy * sp * sr + cy * cr) * f_y + (sy * sp * cr - cy * sr) * f_z
    return north, east


class PositionVelocityFilter:
    """The delayed-horizon Kalman filter and its output brought up to now; see the module notes."""

    def __init__(self, tuning: PositionVelocityTuning | None = None) -> None:
        self._tuning = tuning or PositionVelocityTuning()
        self._kf = KalmanFilter(dim_x=4, dim_z=2, dim_u=2)
        self._initialised = False
        self._filter_time_s = 0.0
        self._accelerations: deque[tuple[float, float, float, float]] = deque()
        """(time, dt, a_north, a_east) of every IMU sample after the filter's time."""
        self._output = [0.0, 0.0, 0.0, 0.0]
        self._now_s = 0.0
        self._receiver_variance_m2 = 0.0
        self._refused_since_s: float | None = None

    @property
    def initialised(self) -> bool:
        """True once a fix has placed the filter."""
        return self._initialised

    def predict(self, time_s: float, dt_s: float, accel_ne_m_s2: tuple[float, float]) -> None:
        """Take one IMU sample's horizontal acceleration (over the ``dt_s`` before ``time_s``)."""
        if not self._initialised or not (dt_s > 0.0 and math.isfinite(accel_ne_m_s2[0] + accel_ne_m_s2[1])):
            return
        a_n, a_e = accel_ne_m_s2
        self._accelerations.append((time_s, dt_s, a_n, a_e))
        out = self._output
        coast_s = time_s - dt_s - self._now_s
        if coast_s > 0.0:  # the time from the first fix's data to the first sample after it
            out[0] += out[2] * coast_s
            out[1] += out[3] * coast_s
        out[2] += a_n * dt_s
        out[3] += a_e * dt_s
        out[0] += out[2] * dt_s
        out[1] += out[3] * dt_s
        self._now_s = time_s
        horizon = time_s - self._tuning.history_s
        if self._accelerations[0][0] < horizon - 0.1:
            self._advance_filter(horizon)

    def fuse(self, data_time_s: float, position_ne_m: tuple[float, float], velocity_ne_m_s: tuple[float, float],
             position_sigma_m: float, velocity_sigma_m_s: float) -> FusionResult:
        """Fuse one fix whose data are of ``data_time_s`` (its arrival minus the receiver's delay)."""
        tuning = self._tuning
        kf = self._kf
        position_variance = position_sigma_m * position_sigma_m
        velocity_variance = velocity_sigma_m_s * velocity_sigma_m_s
        self._receiver_variance_m2 = position_variance
        if not self._initialised:
            kf.x = np.array([position_ne_m[0], position_ne_m[1], velocity_ne_m_s[0], velocity_ne_m_s[1]])
            initial_v = max(velocity_variance, tuning.initial_velocity_sigma_m_s ** 2)
            kf.P = np.diag([position_variance, position_variance, initial_v, initial_v])
            self._initialised = True
            self._filter_time_s = self._now_s = data_time_s
            self._output = kf.x.tolist()
            return FusionResult(True, True, 0.0, 0.0, False)
        self._advance_filter(data_time_s)
        position = np.array(position_ne_m, dtype=float)
        velocity = np.array(velocity_ne_m_s, dtype=float)
        velocity_ratio = self._test_ratio(velocity, _H_VELOCITY, velocity_variance, tuning.velocity_gate_sigmas)
        velocity_ok = velocity_ratio <= 1.0
        if velocity_ok:
            kf.update(velocity, R=np.eye(2) * velocity_variance, H=_H_VELOCITY)
        position_ratio = self._test_ratio(position, _H_POSITION, position_variance, tuning.position_gate_sigmas)
        position_ok = position_ratio <= 1.0
        reset = False
        if position_ok:
            kf.update(position, R=np.eye(2) * position_variance, H=_H_POSITION)
            self._refused_since_s = None
        elif self._refused_since_s is None:
            self._refused_since_s = data_time_s
        elif data_time_s - self._refused_since_s >= tuning.glitch_reset_s:
            kf.x[0:2] = position
            kf.P[0:2, :] = 0.0
            kf.P[:, 0:2] = 0.0
            kf.P[0, 0] = kf.P[1, 1] = position_variance
            self._refused_since_s = None
            reset = True
        self._bring_output_up_to_now()
        return FusionResult(position_ok, velocity_ok, position_ratio, velocity_ratio, reset)

    @property
    def velocity_ne_m_s(self) -> tuple[float, float]:
        """The output velocity (north, east) at the latest IMU sample, m/s."""
        return self._output[2], self._output[3]

    @property
    def refusing_position(self) -> bool:
        """True while the latest fixes' positions are being refused (a glitch)."""
        return self._refused_since_s is not None

    def estimate(self, now_s: float) -> PositionVelocityEstimate | None:
        """The output at the latest IMU sample, with the variances grown to ``now_s``; None before a fix."""
        if not self._initialised:
            return None
        dt = max(0.0, now_s - self._filter_time_s)
        P = self._kf.P
        q = self._tuning.accel_sigma_m_s2 ** 2
        walk = self._tuning.velocity_walk_m2_s3
        position_var = max(P[0, 0] + 2.0 * dt * P[0, 2] + dt * dt * P[2, 2],
                           P[1, 1] + 2.0 * dt * P[1, 3] + dt * dt * P[3, 3]) + q * dt ** 4 / 4.0 + walk * dt ** 3 / 3.0
        velocity_var = max(P[2, 2], P[3, 3]) + q * dt * dt + walk * dt
        north, east, v_north, v_east = self._output
        return PositionVelocityEstimate(north, east, v_north, v_east, position_var + self._receiver_variance_m2,
                                        velocity_var)

    def _test_ratio(self, measured: np.ndarray, H: np.ndarray, variance: float, gate_sigmas: float) -> float:
        kf = self._kf
        innovation = measured - H @ kf.x
        S = H @ kf.P @ H.T + np.eye(2) * variance
        nis = float(innovation @ np.linalg.solve(S, innovation))
        return math.sqrt(nis / 2.0) / gate_sigmas

    def _advance_filter(self, until_s: float) -> None:
        """Predict the filter through the held accelerations up to ``until_s``, in one step."""
        accelerations = self._accelerations
        span = 0.0
        sum_n = sum_e = 0.0
        while accelerations and accelerations[0][0] <= until_s + 1e-9:
            _, dt, a_n, a_e = accelerations.popleft()
            span += dt
            sum_n += a_n * dt
            sum_e += a_e * dt
        gap = until_s - self._filter_time_s
        if gap <= 0.0:
            return
        # the part of the gap no IMU sample covered (a pause, or a fix ahead of the IMU) coasts
        span = max(span, gap)
        u = np.array([sum_n / span, sum_e / span])
        dt = gap
        kf = self._kf
        kf.F = np.array([[1.0, 0.0, dt, 0.0], [0.0, 1.0, 0.0, dt], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        B = np.array([[0.5 * dt * dt, 0.0], [0.0, 0.5 * dt * dt], [dt, 0.0], [0.0, dt]])
        kf.B = B
        walk = self._tuning.velocity_walk_m2_s3 * dt
        kf.Q = B @ B.T * (self._tuning.accel_sigma_m_s2 ** 2) + np.diag([walk * dt * dt / 3.0, walk * dt * dt / 3.0,
                                                                          walk, walk])
        kf.predict(u=u)
        self._filter_time_s = until_s

    def _bring_output_up_to_now(self) -> None:
        north, east, v_north, v_east = self._kf.x.tolist()
        for _, dt, a_n, a_e in self._accelerations:
            v_north += a_n * dt
            v_east += a_e * dt
            north += v_north * dt
            east += v_east * dt
        self._output = [north, east, v_north, v_east]
