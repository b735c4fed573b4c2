"""From the identified hull to the controllers' parameters (docs/control.md has the derivation).

Heading: pole placement on the first-order Nomoto model at CRUISE_SPEED,
Kp = T w^2 / K, Kd = (2 zeta w T - 1) / K (never below zero: a hull that damps itself
enough needs no derivative), Ki = w Kp / 10. K and T measured at several speeds are
interpolated to CRUISE_SPEED (``nomoto_at_speed``); away from it the controller's gain
schedule takes over, with K ~ U and T ~ 1 / U.
Speed: the throttle map is the line through (SPEED_THR_MIN, 0) and (CRUISE_THROTTLE,
CRUISE_SPEED), fitted to the steady speeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

OMEGA_N_RAD_S = 2.5
ZETA = 1.0


@dataclass(frozen=True)
class HeadingGains:
    """STR_ANG_P (rad/rad), STR_ANG_I (1/s), STR_RATE_D (s) and STR_NOMOTO_K (1/s)."""

    kp: float
    ki: float
    kd: float
    nomoto_k_per_s: float


@dataclass(frozen=True)
class ThrottleMap:
    """The line speed = slope (throttle - zero_throttle), throttles as fractions, and its fit."""

    slope_m_s: float
    """Speed gained per unit of throttle (m/s for 0 -> 1)."""
    zero_throttle: float
    r_squared: float
    rms_residual_m_s: float
    points: int

    def throttle_for(self, speed_m_s: float) -> float:
        """The throttle whose steady speed the line says is ``speed_m_s``."""
        return self.zero_throttle + speed_m_s / self.slope_m_s


@dataclass(frozen=True)
class TunedParameters:
    """What the tuning implies, in the parameters' own units."""

    heading: HeadingGains
    throttle_map: ThrottleMap
    cruise_speed_m_s: float
    map_voltage_v: float | None = None
    """The battery voltage the map was measured at (None: not logged)."""

    def params(self) -> dict[str, float]:
        """Parameter name -> value (percent for throttles, as the registry holds them)."""
        voltage = {} if self.map_voltage_v is None else {"MOT_BAT_VOLT_MAX": round(self.map_voltage_v, 2)}
        return {
            "STR_ANG_P": round(self.heading.kp, 3), "STR_ANG_I": round(self.heading.ki, 3),
            "STR_RATE_D": round(self.heading.kd, 3), "STR_NOMOTO_K": round(self.heading.nomoto_k_per_s, 3),
            "CRUISE_SPEED": round(self.cruise_speed_m_s, 3),
            "CRUISE_THROTTLE": round(100.0 * self.throttle_map.throttle_for(self.cruise_speed_m_s), 1),
            "SPEED_THR_MIN": round(100.0 * self.throttle_map.zero_throttle, 1),
        } | voltage


def heading_gains(nomoto_k_per_s: float, time_constant_s: float, omega_n_rad_s: float = OMEGA_N_RAD_S,
                  zeta: float = ZETA) -> HeadingGains:
    """Pole placement at omega_n and zeta for T r' + r = K delta."""
    if nomoto_k_per_s <= 0.0 or time_constant_s <= 0.0:
        raise ValueError(f"K {nomoto_k_per_s:g} /s, T {time_constant_s:g} s: both must be positive")
    kp = time_constant_s * omega_n_rad_s**2 / nomoto_k_per_s
    kd = max(0.0, (2.0 * zeta * omega_n_rad_s * time_constant_s - 1.0) / nomoto_k_per_s)
    return HeadingGains(kp=kp, ki=omega_n_rad_s * kp / 10.0, kd=kd, nomoto_k_per_s=nomoto_k_per_s)


def nomoto_at_speed(speeds_m_s: Sequence[float], gains_per_s: Sequence[float], time_constants_s: Sequence[float],
                    speed_m_s: float) -> tuple[float, float]:
    """(K, T) at ``speed_m_s`` from fits at other speeds.

    From two speeds or more, K = a U + b and T = c / U + d by least squares: close to the fits
    where they are, since K' and T' of a real hull drift with speed; from one speed, K ~ U and
    T ~ 1 / U.
    """
    u = np.asarray(speeds_m_s, dtype=float)
    k = np.asarray(gains_per_s, dtype=float)
    t = np.asarray(time_constants_s, dtype=float)
    if len(u) == 0 or np.any(u <= 0.0):
        raise ValueError("Nomoto fits need positive speeds")
    if len(np.unique(np.round(u, 2))) < 2:
        return float(np.mean(k / u)) * speed_m_s, float(np.mean(t * u)) / speed_m_s
    gain_line = np.polyfit(u, k, 1)
    time_line = np.polyfit(1.0 / u, t, 1)
    return float(np.polyval(gain_line, speed_m_s)), float(np.polyval(time_line, 1.0 / speed_m_s))


def fit_throttle_map(throttles: Sequence[float], speeds_m_s: Sequence[float]) -> ThrottleMap:
    """The least-squares line through the steady (throttle, speed) points.

    Raises
    ------
    ValueError
        With fewer than two distinct throttles, or a speed that does not rise with throttle.
    """
    x = np.asarray(throttles, dtype=float)
    y = np.asarray(speeds_m_s, dtype=float)
    if len(np.unique(np.round(x, 3))) < 2:
        raise ValueError("the throttle map needs steady runs at two throttles or more")
    slope, intercept = np.polyfit(x, y, 1)
    if slope <= 0.0:
        raise ValueError(f"the steady speed falls as the throttle rises ({slope:.2f} m/s per unit)")
    residual = y - (slope * x + intercept)
    spread = float(np.sum((y - y.mean()) ** 2))
    return ThrottleMap(slope_m_s=float(slope), zero_throttle=float(-intercept / slope),
                       r_squared=1.0 - float(residual @ residual) / spread if spread > 0 else 0.0,
                       rms_residual_m_s=math.sqrt(float(np.mean(residual**2))), points=len(x))
