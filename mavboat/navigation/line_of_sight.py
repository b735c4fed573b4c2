"""The default navigator: integral line-of-sight path following along the leg, crab-compensated.

Following Fossen's ILOS law (Fossen 2021, Handbook of Marine Craft Hydrodynamics, ch. 12;
Børhaug, Pavlov and Pettersen 2008): with the path angle pi_p of origin -> target and the
cross-track error y_e (positive to starboard of the path),

    chi_d = pi_p - atan((y_e + kappa * y_int) / Delta),
    d(y_int)/dt = Delta * y_e / (Delta^2 + (y_e + kappa * y_int)^2),

is the course that brings the boat onto the straight leg. Three additions make it hold the
line in a current on a small, slow boat:

- the look-ahead Delta grows with speed, Delta = max(NAV_LOS_DIST, NAV_LOS_TIME * U): a
  constant time to reach the line rather than a constant distance;
- the heading asked for is that course minus the crab angle beta (course over ground -
  heading) the leg needs. A beam current of V_c at speed U needs beta = asin(V_c / U), 12 deg
  at 0.3 m/s and 5 km/h. The current itself is learnt (``CurrentEstimator``: the slip across
  the bow on every heading sailed), so each new leg starts with the crab angle its direction
  needs; what that model leaves of the measured crab angle (compass bias, model error) is
  low-passed (NAV_CRAB_TC) and added. Both learn only while the boat makes way on a steady
  course, and the integral is left only the remainder;
- the position fed to the law is smoothed (``PositionSmoother``): predicted from the ground
  velocity (Doppler, 0.07 m/s noise) and pulled towards each new fix with the time constant
  NAV_XTE_TC, so what noise the position estimate leaves does not reach the rudder as heading
  jitter. The fused estimate is smooth already: 1 s keeps the rudder activity of the 3 s used
  on raw fixes (0.15 full travels/s on the diamond) and halves the lag (steady cross-track
  0.14 -> 0.11 m); with none the rudder works 25 % more.

Turns at a waypoint passed without a hold are planned when the mode gives the next target
(``plan_turn``): R tan(theta / 2) before the waypoint (R = NAV_TURN_RADIUS, theta the change of
path angle, planned as at most 120 deg; at most half of either leg) the boat is steered onto
the next leg's line already, so that it rounds the corner on a circle of about R instead of
overshooting the next leg by its turning circle, and the waypoint counts as reached there
(as well as within its radius or past its finish line).

The crab angle is the one for the speed being made: the slower speed planned before a hold,
or, getting under way, at least CRAB_MIN_SPEED_SHARE of the leg speed (a slow boat needs more
crab for the same current); ``crab_for`` gives it for any course and speed (AUTO's hold on the
next leg's line asks it for its creep speed).

Speed is the leg's, ramped down over NAV_SLOW_DIST before a point with a hold, and reduced
while the heading is far from the one asked for (a sharp turn out of a hold): at 90 deg of
error the boat turns at NAV_TURN_SPEED of the leg speed. That is off (1) by default: this
hull's turning circle does not shrink when it slows (2.6 m at 0.8 m/s, 2.0 m at 1.39 m/s,
python -m sitl.identify), so slowing in a turn only lengthens the time spent off the line. Arrival is the mission's
radius-or-finish-line test. Geometry in a local north/east frame at the leg's origin,
WGS-84 radii (no raw degree differences).
"""

from __future__ import annotations

import math

from mission.geodesy import GeoPoint, LocalFrame, wrap_pi
from mission.legs import Leg, reached_radius_or_line
from mavboat.navigation.base import Guidance
from mavboat.navigation.current_estimate import CurrentEstimator, crab_for_path
from mavboat.navigation.position_smoother import PositionSmoother
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

PARAMS = (
    ParamSpec("NAV_LOS_DIST", ParamType.REAL32, 3.0, 0.5, 50.0, "m",
              "Line-of-sight look-ahead distance at least (about 4 hull lengths)"),
    ParamSpec("NAV_LOS_TIME", ParamType.REAL32, 2.0, 0.0, 20.0, "s",
              "Look-ahead in seconds of the leg speed, when longer than NAV_LOS_DIST"),
    ParamSpec("NAV_LOS_KI", ParamType.REAL32, 0.1, 0.0, 2.0, "",
              "Integral line-of-sight gain kappa (removes what the crab angle leaves)"),
    ParamSpec("NAV_LOS_IZONE", ParamType.REAL32, 1.0, 0.0, 50.0, "m",
              "The integral grows only within this cross-track error (not while capturing the line)"),
    ParamSpec("NAV_LOS_IMAX", ParamType.REAL32, 5.0, 0.0, 50.0, "m",
              "Limit of the integral cross-track state"),
    ParamSpec("NAV_CRAB_TC", ParamType.REAL32, 4.0, 0.0, 30.0, "s",
              "Time constant of the crab-angle residual filter; 0 = no crab compensation (nor current model)"),
    ParamSpec("NAV_XTE_TC", ParamType.REAL32, 1.0, 0.0, 10.0, "s",
              "Time constant pulling the smoothed guidance position to each new fix; 0 = raw fixes"),
    ParamSpec("NAV_TURN_RADIUS", ParamType.REAL32, 1.5, 0.0, 50.0, "m",
              "Turn radius planned at a waypoint passed without a hold (0 = turn at the waypoint)"),
    ParamSpec("NAV_SLOW_DIST", ParamType.REAL32, 4.0, 0.0, 50.0, "m",
              "Distance before a stopping point where speed starts to drop"),
    ParamSpec("NAV_TURN_SPEED", ParamType.REAL32, 1.0, 0.1, 1.0, "",
              "Share of the leg speed kept while the heading is 90 deg or more off"),
)

CRAB_MAX_RAD = math.radians(35.0)
"""A measured crab angle beyond this is a turn, not a current: it is not learnt."""
CRAB_MIN_SPEED_SHARE = 0.6
"""The crab angle is learnt only at this share of the leg speed or more (COG is noise when slow)..."""
CRAB_MAX_TURN_RATE_RAD_S = math.radians(10.0)
"""... and not while turning faster than this (COG lags the heading in a turn)."""
INTEGRATE_HEADING_RAD = math.radians(20.0)
"""... and only with the bow within this angle of the crab-corrected path (not in a turn)."""
PLANNED_TURN_MAX_RAD = math.radians(120.0)
"""Sharper turns are planned as this one: beyond it the turn cannot keep to both lines."""
STOP_SPEED_SHARE = 0.3
"""Speed at the point, as a share of the leg speed, when it has a hold."""


def lookahead_m(min_distance_m: float, time_s: float, speed_m_s: float) -> float:
    """Delta: ``time_s`` of travel at ``speed_m_s``, at least ``min_distance_m``."""
    return max(min_distance_m, time_s * speed_m_s)


def ilos_course_rad(path_rad: float, cross_track_m: float, integral_m: float, kappa: float,
                    lookahead: float) -> float:
    """chi_d = pi_p - atan((y + kappa y_int) / Delta)."""
    return wrap_pi(path_rad - math.atan((cross_track_m + kappa * integral_m) / lookahead))


def ilos_integral_rate(cross_track_m: float, integral_m: float, kappa: float, lookahead: float) -> float:
    """d(y_int)/dt = Delta y / (Delta^2 + (y + kappa y_int)^2)."""
    shifted = cross_track_m + kappa * integral_m
    return lookahead * cross_track_m / (lookahead**2 + shifted**2)


def turn_start_distance_m(path_rad: float, next_path_rad: float, radius_m: float) -> float:
    """How far before the waypoint a turn of ``radius_m`` onto the next path begins: R tan(theta / 2)."""
    turn = min(abs(wrap_pi(next_path_rad - path_rad)), PLANNED_TURN_MAX_RAD)
    return radius_m * math.tan(turn / 2.0)


def first_order_gain(dt_s: float, time_constant_s: float) -> float:
    """Share of the way a first-order filter of ``time_constant_s`` moves in ``dt_s`` (1 when 0)."""
    return 1.0 if time_constant_s <= 0.0 else 1.0 - math.exp(-dt_s / time_constant_s)


def turn_speed_share(heading_error_rad: float, slowest_share: float) -> float:
    """Speed share in a turn: 1 on course, falling as cos to ``slowest_share`` at 90 deg and beyond."""
    return slowest_share + (1.0 - slowest_share) * max(0.0, math.cos(heading_error_rad))


class LineOfSightNavigator:
    """ILOS guidance along origin -> target: crab-compensated, on a smoothed position, turns planned."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._leg_key: tuple | None = None
        self._frame: LocalFrame | None = None
        self._path_rad = 0.0
        self._integral_m = 0.0
        self._smoother = PositionSmoother()
        self._upcoming: GeoPoint | None = None
        self.current = CurrentEstimator()
        """The water current learnt so far, kept from leg to leg."""
        self.crab_residual_rad = 0.0
        """What the current model leaves of the measured crab angle (compass bias, model error)."""
        self.crab_rad = 0.0
        """The crab angle (course over ground minus heading) applied on the leg being sailed."""

    def reset(self) -> None:
        self._leg_key = None
        self._integral_m = 0.0
        self.current.reset()
        self.crab_residual_rad = 0.0
        self.crab_rad = 0.0

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        """Within the radius, past the finish line, or where the planned turn onto the next leg begins."""
        if reached_radius_or_line(leg, position):
            return True
        frame = LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg)
        target_n, target_e = frame.to_ne(leg.target.lat_deg, leg.target.lon_deg)
        turn_start = self._turn_start_m(leg, frame, target_n, target_e)
        if turn_start is None:
            return False
        north_m, east_m = frame.to_ne(position.lat_deg, position.lon_deg)
        path = math.atan2(target_e, target_n)
        return (target_n - north_m) * math.cos(path) + (target_e - east_m) * math.sin(path) <= turn_start

    def crab_for(self, path_rad: float, speed_m_s: float) -> float:
        """The crab angle (course minus heading) a course of ``path_rad`` at ``speed_m_s`` needs now."""
        return crab_for_path(self.current.current_ne, path_rad, speed_m_s) + self.crab_residual_rad

    def plan_turn(self, upcoming: GeoPoint | None) -> None:
        """The target after this leg's (the mode gives it before each guidance step)."""
        self._upcoming = upcoming

    def guide(self, leg: Leg, nav: NavState, dt_s: float) -> Guidance:
        key = (leg.seq, leg.origin, leg.target)
        if key != self._leg_key:
            self._start_leg(leg, key)
        p = self._params
        north_m, east_m = self._smoother.update(*self._frame.to_ne(nav.lat_deg, nav.lon_deg), nav, dt_s,
                                                float(p["NAV_XTE_TC"]))
        target_n, target_e = self._frame.to_ne(leg.target.lat_deg, leg.target.lon_deg)
        distance_m = math.hypot(target_n - north_m, target_e - east_m)
        bearing = math.atan2(target_e - east_m, target_n - north_m)
        if math.hypot(target_n, target_e) < 1e-6:
            return Guidance(bearing, self._speed(leg, distance_m, 0.0), distance_m, 0.0, bearing)
        cross_track = -north_m * math.sin(self._path_rad) + east_m * math.cos(self._path_rad)
        self._learn_crab(leg, nav, dt_s)
        planned = self._speed(leg, distance_m, 0.0)
        making = min(planned, max(nav.ground_speed_m_s, CRAB_MIN_SPEED_SHARE * leg.speed_m_s))
        self.crab_rad = self.crab_for(self._path_rad, making)
        lookahead = lookahead_m(float(p["NAV_LOS_DIST"]), float(p["NAV_LOS_TIME"]), leg.speed_m_s)
        kappa = float(p["NAV_LOS_KI"])
        limit = float(p["NAV_LOS_IMAX"])
        on_course = abs(wrap_pi(self._path_rad - self.crab_rad - nav.yaw_rad)) <= INTEGRATE_HEADING_RAD
        if abs(cross_track) <= float(p["NAV_LOS_IZONE"]) and on_course:
            self._integral_m += dt_s * ilos_integral_rate(cross_track, self._integral_m, kappa, lookahead)
        self._integral_m = max(-limit, min(limit, self._integral_m))
        course = ilos_course_rad(self._path_rad, cross_track, self._integral_m, kappa, lookahead)
        turn_start = self._turn_start_m(leg, self._frame, target_n, target_e)
        if turn_start is not None:
            along_to_go = ((target_n - north_m) * math.cos(self._path_rad)
                           + (target_e - east_m) * math.sin(self._path_rad))
            if along_to_go <= turn_start:
                next_path = self._next_path_rad(self._frame, target_n, target_e)
                next_cross = -(north_m - target_n) * math.sin(next_path) + (east_m - target_e) * math.cos(next_path)
                course = ilos_course_rad(next_path, next_cross, 0.0, 0.0, lookahead)
        heading = wrap_pi(course - self.crab_rad)
        speed = self._speed(leg, distance_m, wrap_pi(heading - nav.yaw_rad))
        return Guidance(heading, speed, distance_m, cross_track, bearing)

    def _start_leg(self, leg: Leg, key: tuple) -> None:
        self._leg_key = key
        self._integral_m = 0.0
        self._smoother.reset()
        self._frame = LocalFrame(leg.origin.lat_deg, leg.origin.lon_deg)
        target_n, target_e = self._frame.to_ne(leg.target.lat_deg, leg.target.lon_deg)
        self._path_rad = math.atan2(target_e, target_n)

    def _next_path_rad(self, frame: LocalFrame, target_n: float, target_e: float) -> float:
        """Path angle of the leg from the target to the upcoming point, in ``frame``."""
        next_n, next_e = frame.to_ne(self._upcoming.lat_deg, self._upcoming.lon_deg)
        return math.atan2(next_e - target_e, next_n - target_n)

    def _turn_start_m(self, leg: Leg, frame: LocalFrame, target_n: float, target_e: float) -> float | None:
        """Distance before the target where the planned turn begins, or None when none is planned
        (a hold there, no next point, no radius): R tan(theta / 2), at most half of either leg."""
        radius = float(self._params["NAV_TURN_RADIUS"])
        if self._upcoming is None or leg.hold_time_s > 0 or radius <= 0:
            return None
        next_n, next_e = frame.to_ne(self._upcoming.lat_deg, self._upcoming.lon_deg)
        next_length = math.hypot(next_n - target_n, next_e - target_e)
        length = math.hypot(target_n, target_e)
        if next_length < 1e-6 or length < 1e-6:
            return None
        path = math.atan2(target_e, target_n)
        start = turn_start_distance_m(path, self._next_path_rad(frame, target_n, target_e), radius)
        return min(start, 0.5 * length, 0.5 * next_length)

    def _learn_crab(self, leg: Leg, nav: NavState, dt_s: float) -> None:
        """Learn the current and the crab residual while the boat makes way on a steady course."""
        time_constant = float(self._params["NAV_CRAB_TC"])
        if time_constant <= 0.0:
            self.current.reset()
            self.crab_residual_rad = 0.0
            return
        speed = nav.ground_speed_m_s
        if speed < CRAB_MIN_SPEED_SHARE * leg.speed_m_s:
            return
        velocity = (nav.vel_ned_m_s[0], nav.vel_ned_m_s[1])
        course = math.atan2(velocity[1], velocity[0])
        measured = wrap_pi(course - nav.yaw_rad)
        if abs(measured) > CRAB_MAX_RAD or abs(nav.rates_rad_s[2]) > CRAB_MAX_TURN_RATE_RAD_S:
            return
        self.current.update(nav.yaw_rad, velocity, dt_s)
        residual = measured - crab_for_path(self.current.current_ne, course, speed)
        self.crab_residual_rad += first_order_gain(dt_s, time_constant) * (residual - self.crab_residual_rad)

    def _speed(self, leg: Leg, distance_m: float, heading_error_rad: float) -> float:
        """Leg speed, ramped down over NAV_SLOW_DIST before a hold and slowed in sharp turns."""
        speed = leg.speed_m_s * turn_speed_share(heading_error_rad, float(self._params["NAV_TURN_SPEED"]))
        slow = float(self._params["NAV_SLOW_DIST"])
        if leg.hold_time_s <= 0 or slow <= 0:
            return speed
        floor = STOP_SPEED_SHARE * leg.speed_m_s
        return max(floor, min(speed, leg.speed_m_s * distance_m / slow))
