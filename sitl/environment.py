"""Water current and wind acting on the boat.

Current: constant and irrotational (Fossen 2021, ch. 10), entering the hull model as the
relative velocity nu_r = nu - nu_c. Wind: mean speed plus a gust along the mean direction
modelled as first-order filtered white noise (the VRX wind plugin's form), and windage
forces in the VRX/Isherwood form X = q A_F C_X u|u|, Y = q A_L C_Y v|v|,
N = -2 q A_L L C_N u v with q = rho_air / 2 and (u, v) the relative wind in body axes.
"""

import math
from dataclasses import dataclass

from sitl.constants import AIR_DENSITY_KG_M3


@dataclass(frozen=True)
class Current:
    """A uniform water current: speed (m/s) and the direction it flows toward."""

    speed_m_s: float = 0.0
    toward_rad: float = 0.0
    """Direction of flow, 0 = toward north, clockwise."""

    @property
    def velocity_ned_m_s(self) -> tuple[float, float]:
        """(north, east) velocity of the water (m/s)."""
        return self.speed_m_s * math.cos(self.toward_rad), self.speed_m_s * math.sin(self.toward_rad)


@dataclass(frozen=True)
class Wind:
    """Mean wind and gustiness at deck height."""

    speed_m_s: float = 0.0
    from_rad: float = 0.0
    """Direction the wind blows from, 0 = from north, clockwise (meteorological)."""
    gust_m_s: float = 0.0
    """Standard deviation of the gust speed along the mean direction."""


@dataclass(frozen=True)
class WindageParams:
    """Above-water areas and force coefficients of the seed catamaran."""

    frontal_area_m2: float = 0.04
    """A_F: 0.30 m beam x about 0.08 m freeboard, plus the electronics box."""
    lateral_area_m2: float = 0.08
    """A_L: 0.70 m x about 0.1 m side profile (research: 0.05-0.1 m^2)."""
    surge_coefficient: float = 0.5
    """C_X, VRX default."""
    sway_coefficient: float = 0.85
    """C_Y, research 0.8-0.9."""
    yaw_coefficient: float = 0.06
    """C_N: peak yaw coefficient of Isherwood-type fits, 0.05-0.1 [mem]; the VRX sign makes
    the bow fall off downwind."""
    gust_time_constant_s: float = 5.0
    """tau of the gust process, VRX default."""


class GustProcess:
    """Gust speed g(t): Ornstein-Uhlenbeck, std gust_m_s, time constant tau.

    Exact discretisation g_{k+1} = a g_k + sigma sqrt(1 - a^2) w_k, a = exp(-dt / tau).
    """

    def __init__(self, sigma_m_s: float, time_constant_s: float, dt_s: float, initial_m_s: float) -> None:
        self._decay = math.exp(-dt_s / time_constant_s)
        self._drive = sigma_m_s * math.sqrt(1.0 - self._decay**2)
        self._gust_m_s = initial_m_s

    def step(self, standard_normal: float) -> float:
        """Advance one dt with one N(0, 1) draw and return the new gust speed."""
        self._gust_m_s = self._decay * self._gust_m_s + self._drive * standard_normal
        return self._gust_m_s


def wind_forces(
    params: WindageParams, length_m: float, relative_surge_m_s: float, relative_sway_m_s: float
) -> tuple[float, float, float]:
    """Windage surge force, sway force (N) and yaw moment (N m) on the hull.

    relative_surge_m_s and relative_sway_m_s are the air velocity relative to the boat in
    body axes (air moving toward +x, +y is positive): wind velocity minus ground velocity.
    """
    u, v = relative_surge_m_s, relative_sway_m_s
    dynamic = 0.5 * AIR_DENSITY_KG_M3
    return (
        dynamic * params.frontal_area_m2 * params.surge_coefficient * u * abs(u),
        dynamic * params.lateral_area_m2 * params.sway_coefficient * v * abs(v),
        -2.0 * dynamic * params.lateral_area_m2 * length_m * params.yaw_coefficient * u * v,
    )
