"""A discrete PID with the switches the seed's tuning relied on, and the terms it exposes for logs.

Forward Euler at a fixed sample time; the integrator is clamped to +-``integral_limit``
(anti-windup) and frozen while the output saturates in the direction it would grow;
``derivative_on_measurement`` takes the derivative of the measurement instead of the
error (the seed's "inner loop" switch), so a set-point step gives no derivative kick.
Units are whatever the caller uses consistently (SI in mavboat).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Generic, NamedTuple, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class PidGains:
    """Gains and limits of one PID."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    output_min: float = -math.inf
    output_max: float = math.inf
    integral_limit: float = math.inf
    derivative_on_measurement: bool = False


class PidTerms(NamedTuple):
    """One step's terms, for the state log and PID_TUNING."""

    setpoint: float
    measurement: float
    error: float
    p: float
    i: float
    d: float
    ff: float
    output: float
    saturated: bool


class Pid:
    """PID on an error given by the caller (so angle errors can be wrapped before)."""

    def __init__(self, gains: PidGains) -> None:
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        """Forget the integrator and the derivative's memory."""
        self._integral = 0.0
        self._last_error: float | None = None
        self._last_measurement: float | None = None

    @property
    def integral(self) -> float:
        """The integral term as it stands (output units)."""
        return self._integral

    def update(self, error: float, measurement: float, dt_s: float, feed_forward: float = 0.0,
               setpoint: float = math.nan, measurement_rate: float | None = None) -> PidTerms:
        """Advance by ``dt_s`` with ``error`` (= setpoint - measurement, already wrapped if angular).

        ``measurement_rate``, when a sensor gives it (a gyro for heading), is used for the
        derivative on the measurement instead of a finite difference.
        """
        g = self.gains
        p = g.kp * error
        if measurement_rate is not None:
            d = -g.kd * measurement_rate
        elif dt_s > 0 and self._last_error is not None:
            if g.derivative_on_measurement:
                d = -g.kd * (measurement - self._last_measurement) / dt_s
            else:
                d = g.kd * (error - self._last_error) / dt_s
        else:
            d = 0.0
        candidate = self._integral + g.ki * error * dt_s
        candidate = max(-g.integral_limit, min(g.integral_limit, candidate))
        unclamped = p + candidate + d + feed_forward
        growing_out = (unclamped > g.output_max and candidate > self._integral) or (
            unclamped < g.output_min and candidate < self._integral
        )
        if not growing_out:
            self._integral = candidate
        raw = p + self._integral + d + feed_forward
        output = max(g.output_min, min(g.output_max, raw))
        self._last_error = error
        self._last_measurement = measurement
        return PidTerms(setpoint, measurement, error, p, self._integral, d, feed_forward, output, output != raw)


class SampleHold(Generic[T]):
    """A fixed sample time on a faster loop: recompute once per period, hold the output between.

    The seed's PIDs ran every 50 ms on top of a 7-8 ms Arduino loop; its baseline does the same.
    """

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.reset()

    def reset(self) -> None:
        """Recompute at the next call."""
        self.held: T | None = None
        self._next_s: float | None = None

    def due(self, now_s: float) -> bool:
        """True when a new sample is due at ``now_s`` (and the next one is then scheduled)."""
        if self.held is not None and self._next_s is not None and now_s + 1e-9 < self._next_s:
            return False
        self._next_s = now_s + self.period_s
        return True
