"""The water current, learnt from how the boat slips sideways on each heading it sails.

On a straight run the boat's own velocity through the water is along its bow, so the ground
velocity across the bow is the current's component across it: z = v_g . n(psi) = c . n(psi),
n = (-sin psi, cos psi). One heading sees one component; the legs of a mission, sailed on
different headings, see the whole current vector c (north, east). A recursive least-squares
estimate with a slow random walk (the current drifts, the wind veers) gathers them. From it,
the crab angle a new leg needs is known before the boat has sailed it:

    beta = asin(c_perp / u_w),  c_perp = c . n(pi_p),  u_w = U - c . t(pi_p)   (through the water)

with t the path's direction: what the boat must point up-current so that its track is the
path. The navigator adds what this leaves (compass bias, model error) from its own filter.
"""

from __future__ import annotations

import math

INITIAL_VARIANCE_M2_S2 = 0.1
"""Prior variance of each current component: (0.3 m/s)^2, a brisk lake current."""
MEASUREMENT_VARIANCE_M2_S2 = 0.1**2
"""Variance of one cross-bow measurement: Doppler noise (0.07 m/s) and the hull's own sway."""
DRIFT_VARIANCE_M2_S3 = 1e-5
"""Random-walk rate of the current (variance per second): it may change by 0.1 m/s in ~15 min."""
MIN_WATER_SPEED_M_S = 0.3
"""The speed through the water assumed at least, when turning a current into a crab angle."""


def crab_for_path(current_ne: tuple[float, float], path_rad: float, speed_m_s: float) -> float:
    """Crab angle (course minus heading) that keeps a boat making ``speed_m_s`` on ``path_rad``."""
    north, east = current_ne
    across = -north * math.sin(path_rad) + east * math.cos(path_rad)
    along = north * math.cos(path_rad) + east * math.sin(path_rad)
    water_speed = max(MIN_WATER_SPEED_M_S, speed_m_s - along)
    return math.asin(max(-1.0, min(1.0, across / water_speed)))


class CurrentEstimator:
    """Recursive least-squares estimate of the current (north, east, m/s) from cross-bow slip."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Back to no knowledge: zero current, the prior variance."""
        self.current_ne = (0.0, 0.0)
        self._p = [[INITIAL_VARIANCE_M2_S2, 0.0], [0.0, INITIAL_VARIANCE_M2_S2]]

    def update(self, heading_rad: float, ground_velocity_ne: tuple[float, float], dt_s: float) -> None:
        """One straight-run measurement: the ground velocity across the bow at ``heading_rad``."""
        p = self._p
        drift = DRIFT_VARIANCE_M2_S3 * max(dt_s, 0.0)
        p[0][0] += drift
        p[1][1] += drift
        h = (-math.sin(heading_rad), math.cos(heading_rad))
        z = h[0] * ground_velocity_ne[0] + h[1] * ground_velocity_ne[1]
        ph = (p[0][0] * h[0] + p[0][1] * h[1], p[1][0] * h[0] + p[1][1] * h[1])
        s = h[0] * ph[0] + h[1] * ph[1] + MEASUREMENT_VARIANCE_M2_S2
        gain = (ph[0] / s, ph[1] / s)
        north, east = self.current_ne
        innovation = z - (h[0] * north + h[1] * east)
        self.current_ne = (north + gain[0] * innovation, east + gain[1] * innovation)
        self._p = [[p[0][0] - gain[0] * ph[0], p[0][1] - gain[0] * ph[1]],
                   [p[1][0] - gain[1] * ph[0], p[1][1] - gain[1] * ph[1]]]
