"""The water's current from GPS velocity and heading, so that a course through the water can be had.

On a straight run a boat moves through the water along its bow (little sideslip), so the part
of its velocity over ground across the bow is the current's part across the bow:
v_g . n(psi) = c . n(psi), n the unit vector to starboard. Each straight fix gives one such
projection; runs on different headings give the whole current by least squares,
c = (sum n n^T)^-1 sum n (v_g . n), forgetting old fixes with a time constant. A constant
heading error d adds u d along n, which rotates with the heading: over headings spread around
it averages out instead of passing for a current, so the course through the water
atan2(v_g - c) can correct the heading without the current's set leaking in.
"""

from __future__ import annotations

import math


class WaterCurrentEstimator:
    """Least squares of the cross-bow velocity over headings, with exponential forgetting.

    ``time_constant_s``: how long a fix counts; ``min_spread``: the smaller eigenvalue the
    information (in fix-equivalents) must reach before the current is told (headings at least
    that far apart).
    """

    def __init__(self, time_constant_s: float = 120.0, min_spread: float = 20.0) -> None:
        self._time_constant_s = time_constant_s
        self._min_spread = min_spread
        self._a = [0.0, 0.0, 0.0]  # information n n^T: (nn, ne, ee)
        self._b = [0.0, 0.0]
        self._last_time_s: float | None = None

    def add(self, time_s: float, velocity_ne_m_s: tuple[float, float], heading_rad: float) -> None:
        """One fix taken on a straight run: the velocity over ground and the heading then."""
        if self._last_time_s is not None:
            keep = math.exp(-max(0.0, time_s - self._last_time_s) / self._time_constant_s)
            self._a = [value * keep for value in self._a]
            self._b = [value * keep for value in self._b]
        self._last_time_s = time_s
        n_north, n_east = -math.sin(heading_rad), math.cos(heading_rad)
        across = velocity_ne_m_s[0] * n_north + velocity_ne_m_s[1] * n_east
        a = self._a
        a[0] += n_north * n_north
        a[1] += n_north * n_east
        a[2] += n_east * n_east
        self._b[0] += n_north * across
        self._b[1] += n_east * across

    @property
    def current_ne_m_s(self) -> tuple[float, float] | None:
        """The current (north, east), m/s, or None until runs on spread headings have told it."""
        nn, ne, ee = self._a
        half_trace = (nn + ee) / 2.0
        smaller = half_trace - math.sqrt(max(0.0, half_trace * half_trace - (nn * ee - ne * ne)))
        if smaller < self._min_spread:
            return None
        determinant = nn * ee - ne * ne
        b_n, b_e = self._b
        return ((ee * b_n - ne * b_e) / determinant, (nn * b_e - ne * b_n) / determinant)
