"""The default navigator: integral line-of-sight path following along the leg.

Following Fossen's ILOS law (Fossen 2021, Handbook of Marine Craft Hydrodynamics, ch. 12;
Børhaug, Pavlov and Pettersen 2008): with the path angle pi_p of origin -> target and the
cross-track error y_e (positive to starboard of the path),

    psi_d = pi_p - atan((y_e + kappa * y_int) / Delta),
    d(y_int)/dt = Delta * y_e / (Delta^2 + (y_e + kappa * y_int)^2),

which steers the boat onto the straight leg and, through the integral, removes the steady
offset a beam current would leave (the seed aimed at the point and was pushed off the leg).
Arrival is the mission's radius-or-finish-line test. Geometry in a local north/east frame
at the leg's origin, WGS-84 radii (no raw degree differences).
"""

from __future__ import annotations

import math

from mission.geodesy import GeoPoint, LocalFrame, wrap_pi
from mission.legs import Leg, reached_radius_or_line
from mavboat.navigation.base import Guidance
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

PARAMS = (
    ParamSpec("NAV_LOS_DIST", ParamType.REAL32, 3.0, 0.5, 50.0, "m",
              "Line-of-sight look-ahead distance (about 3-4 hull lengths)"),
    ParamSpec("NAV_LOS_KI", ParamType.REAL32, 0.05, 0.0, 1.0, "",
              "Integral line-of-sight gain (rejects a steady current)"),
    ParamSpec("NAV_LOS_IMAX", ParamType.REAL32, 5.0, 0.0, 50.0, "m",
              "Limit of the integral cross-track state"),
    ParamSpec("NAV_SLOW_DIST", ParamType.REAL32, 4.0, 0.0, 50.0, "m",
              "Distance before a stopping point where speed starts to drop"),
)


class LineOfSightNavigator:
    """ILOS guidance along origin -> target; slows down before a point where it must stop."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._leg_key: tuple | None = None
        self._frame: LocalFrame | None = None
        self._path_rad = 0.0
        self._integral_m = 0.0

    def reset(self) -> None:
        self._leg_key = None
        self._integral_m = 0.0

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        return reached_radius_or_line(leg, position)

    def guide(self, leg: Leg, nav: NavState, dt_s: float) -> Guidance:
        key = (leg.seq, leg.origin, leg.target)
        if key != self._leg_key:
            self._start_leg(leg, key)
        frame = self._frame
        north_m, east_m = frame.to_ne(nav.lat_deg, nav.lon_deg)
        target_n, target_e = frame.to_ne(leg.target.lat_deg, leg.target.lon_deg)
        to_target_n, to_target_e = target_n - north_m, target_e - east_m
        distance_m = math.hypot(to_target_n, to_target_e)
        bearing = math.atan2(to_target_e, to_target_n)
        lookahead = float(self._params["NAV_LOS_DIST"])
        if math.hypot(target_n, target_e) < 1e-6:
            return Guidance(bearing, self._speed(leg, distance_m), distance_m, 0.0, bearing)
        cos_p, sin_p = math.cos(self._path_rad), math.sin(self._path_rad)
        cross_track = -north_m * sin_p + east_m * cos_p
        kappa = float(self._params["NAV_LOS_KI"])
        shifted = cross_track + kappa * self._integral_m
        self._integral_m += dt_s * lookahead * cross_track / (lookahead**2 + shifted**2)
        limit = float(self._params["NAV_LOS_IMAX"])
        self._integral_m = max(-limit, min(limit, self._integral_m))
        heading = wrap_pi(self._path_rad - math.atan((cross_track + kappa * self._integral_m) / lookahead))
        return Guidance(heading, self._speed(leg, distance_m), distance_m, cross_track, bearing)

    def _start_leg(self, leg: Leg, key: tuple) -> None:
        self._leg_key = key
        self._integral_m = 0.0
        self._frame = LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg)
        target_n, target_e = self._frame.to_ne(leg.target.lat_deg, leg.target.lon_deg)
        self._path_rad = math.atan2(target_e, target_n)

    def _speed(self, leg: Leg, distance_m: float) -> float:
        """Leg speed, ramped down over NAV_SLOW_DIST before a point with a hold."""
        slow = float(self._params["NAV_SLOW_DIST"])
        if leg.hold_time_s <= 0 or slow <= 0:
            return leg.speed_m_s
        floor = 0.3 * leg.speed_m_s
        return max(floor, min(leg.speed_m_s, leg.speed_m_s * distance_m / slow))
