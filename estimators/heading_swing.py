"""Whether the compass saw the boat swing while it was meant to be still.

A boat afloat before it is armed may swing to the wind at a degree or two per second; the yaw
gyro's mean rate is then its bias plus that swing, and taken as the bias it would turn every
heading after by the swing's rate. The compass sees the swing: the least-squares slope of its
headings against time, with the standard error from their scatter about the line. A slope
beyond three standard errors, and faster than the rate that matters to the caller, is a swing.
"""

from __future__ import annotations

import math

from estimators.angles import wrap_angle_rad

_SIGNIFICANT_SLOPE_SE = 3.0


class HeadingSwing:
    """Running sums of compass headings against time (O(1) per sample)."""

    def __init__(self) -> None:
        self._first_rad: float | None = None
        self._last_rad = 0.0
        self._n = 0
        self._t = self._h = self._tt = self._th = self._hh = 0.0

    def add(self, time_s: float, heading_rad: float) -> None:
        """One compass heading (any reference) at ``time_s``."""
        if self._first_rad is None:
            self._first_rad = self._last_rad = heading_rad
        # unwrapped, relative to the first: a swing through north stays continuous
        heading = self._last_rad + wrap_angle_rad(heading_rad - self._last_rad)
        self._last_rad = heading
        h = heading - self._first_rad
        self._n += 1
        self._t += time_s
        self._h += h
        self._tt += time_s * time_s
        self._th += time_s * h
        self._hh += h * h

    def rate(self) -> tuple[float, float]:
        """(slope, its standard error), rad/s; (0, inf) for fewer than three headings or no time spread."""
        n = self._n
        spread_t = self._tt - self._t * self._t / n if n else 0.0
        if n < 3 or spread_t <= 0.0:
            return 0.0, math.inf
        slope = (self._th - self._t * self._h / n) / spread_t
        spread_h = self._hh - self._h * self._h / n
        residual = max(0.0, spread_h - slope * slope * spread_t) / (n - 2)
        return slope, math.sqrt(residual / spread_t)

    def swung(self, min_rate_rad_s: float) -> bool:
        """The slope is beyond three standard errors of zero and faster than ``min_rate_rad_s``."""
        slope, standard_error = self.rate()
        return abs(slope) > max(_SIGNIFICANT_SLOPE_SE * standard_error, min_rate_rad_s)
