"""A position for guidance: predicted from the ground velocity, pulled towards each new fix.

A standalone GPS puts 0.3 m of white noise on every fix; fed straight to a line-of-sight
law with a 3 m look-ahead, that is a 6 deg heading jitter at 10 Hz, all of it rudder
activity. The Doppler velocity is ten times quieter (0.07 m/s), so between fixes the
position is dead-reckoned with it and each new fix corrects it by 1 - exp(-T_fix / tau):
a first-order complementary filter, white noise reduced by about sqrt(T_fix / (2 tau)),
with no lag on a steady velocity. The slow wander of the fix is not touched: it is the
position estimate's to remove (and a guidance smoother must not hide it either).
"""

from __future__ import annotations

import math

from mavboat.state import NavState

FIX_PERIOD_S = 0.1
"""The GPS fix period the correction gain is computed for (10 Hz)."""


class PositionSmoother:
    """North/east position in the caller's local frame, smoothed with the ground velocity."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Start again from the next fix (a new frame)."""
        self._north_m: float | None = None
        self._east_m = 0.0
        self._last_fix: tuple[float, float] | None = None

    def update(self, north_m: float, east_m: float, nav: NavState, dt_s: float,
               time_constant_s: float) -> tuple[float, float]:
        """Advance by ``dt_s`` with the velocity of ``nav``; correct with (north, east) when it is a new fix."""
        fix = (nav.lat_deg, nav.lon_deg)
        if self._north_m is None or time_constant_s <= 0.0:
            self._north_m, self._east_m, self._last_fix = north_m, east_m, fix
            return north_m, east_m
        self._north_m += nav.vel_ned_m_s[0] * dt_s
        self._east_m += nav.vel_ned_m_s[1] * dt_s
        if fix != self._last_fix:
            self._last_fix = fix
            gain = 1.0 - math.exp(-FIX_PERIOD_S / time_constant_s)
            self._north_m += gain * (north_m - self._north_m)
            self._east_m += gain * (east_m - self._east_m)
        return self._north_m, self._east_m
