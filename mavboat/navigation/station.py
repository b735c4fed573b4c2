"""Station keeping with a forward-only propeller: bow into the current, creep back when pushed.

A boat that can only push forwards holds a spot as a boat at anchor does: bow into the
current (or the wind), with just the thrust that cancels it. The keeper has two states:

- **returning** (beyond LOIT_RADIUS off the bow, beyond twice it anywhere, or on the way
  back): head for the spot at
  min(WP_SPEED, LOIT_SPEED_GAIN * distance), slowed by up to half for a large heading error
  but never below TURN_SPEED_M_S, until within RETURN_SHARE of the radius;
- **holding**: the boat keeps a hold heading psi_h (the heading it first came in on, then
  what holding has taught it: a return keeps it, as the current has not changed) and the spot is
  decomposed along it (a, positive ahead) and across it (c, positive to starboard). The speed
  asked for along the bow is LOIT_SPEED_GAIN * a, negative when the spot is astern (the motor
  stops and the current carries the boat back), so the thrust settles where it cancels the
  current; the heading asked for is psi_h + atan(c / NAV_LOS_DIST), a line-of-sight law onto
  the line through the spot along psi_h, and psi_h itself turns towards that heading with
  the time constant LOIT_HOLD_TC: an integral that swings the bow into a cross current. The
  boat never aims at the spot itself once close, so GPS noise around it cannot make it circle.
  Holding bow-downstream (the spot more than CARRIED_OFF_SHARE of the radius astern and the boat
  still carried ahead with the motor stopped), it turns round at once rather than drifting
  out to the radius first, and takes the opposite hold heading.

A hold at a waypoint before the next leg is kept **on the next leg's line** (``hold_along``):
the hold heading is that leg's direction and stays so (it does not turn into a current), the
look-ahead onto the line is LINE_LOOKAHEAD_M and the bow is crabbed as the caller asks, the
boat is given LINE_TURN_SPEED_M_S while its bow is more than LINE_TURN_RAD off the heading asked
for (a forward-only boat needs water over its rudder to turn: with the motor stopped it turned
about 20 deg of a 104 deg corner in a 5 s hold, and the leg began 80 deg off), and it does not turn
round when it coasts past the spot along that line. So the hold ends with the boat on the
next line, bow along it. Only beyond HOLD_REACH_SHARE of the radius does it return, and then
keeps station as above.

Positions are smoothed with the ground velocity as the navigator's are (NAV_XTE_TC). Used
by LOITER, by RTL and GUIDED at their target, and by AUTO during a hold.
"""

from __future__ import annotations

import math

from mission.geodesy import LocalFrame, wrap_pi
from mavboat.navigation.position_smoother import PositionSmoother
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState, Setpoint

PARAMS = (
    ParamSpec("LOIT_RADIUS", ParamType.REAL32, 2.0, 0.5, 50.0, "m",
              "Station keeping: beyond this distance from the spot the boat turns and returns"),
    ParamSpec("LOIT_SPEED_GAIN", ParamType.REAL32, 0.5, 0.0, 5.0, "1/s",
              "Station keeping: speed asked for per metre to the spot"),
    ParamSpec("LOIT_HOLD_TC", ParamType.REAL32, 8.0, 0.5, 120.0, "s",
              "Station keeping: time constant of the hold heading turning into a cross current"),
)

DRIFT = Setpoint(rudder=0.0, throttle=0.0)
RETURN_SHARE = 0.5
"""Returning, the boat starts holding within this share of LOIT_RADIUS."""
TURN_SPEED_M_S = 0.4
"""Returning, the speed asked for is at least this: the rudder needs water past it to turn."""
CARRIED_OFF_M_S = 0.05
"""Holding with the spot astern and the motor stopped, a boat still moving ahead faster than
this is being carried off by a current from astern: it turns round (returns) at once."""
CARRIED_OFF_SHARE = 0.25
"""... once the spot is this share of LOIT_RADIUS astern."""
AHEAD_HALF_ANGLE_RAD = math.radians(60.0)
"""Holding, a spot beyond LOIT_RADIUS but within this angle of the bow is reached by holding on."""
HOLD_REACH_SHARE = 2.0
"""Beyond this share of LOIT_RADIUS the boat returns whatever the spot's bearing."""
LINE_TURN_RAD = math.radians(20.0)
"""Holding on a line, the bow this far off the heading asked for is still turning: it is given way..."""
LINE_TURN_SPEED_M_S = 0.8
"""... this speed (at most WP_SPEED): a turning circle of 2.6 m at 0.6 rad/s, a 104 deg corner in 3 s."""
LINE_CREEP_SPEED_M_S = 0.4
"""Turned onto the line, the boat creeps along it at this speed until a radius past the spot."""
LINE_LOOKAHEAD_M = 1.5
"""Holding on a line, the line-of-sight look-ahead (NAV_LOS_DIST, 3 m, at 0.4 m/s closed the line
at 0.13 /s: the legs began 0.4 m off it even with RTK; 1.5 m halves that)."""
MAX_STEP_S = 0.5
"""Longest time step integrated at once (the first call after a pause integrates nothing)."""


def spot_in_hold_frame(north_m: float, east_m: float, hold_heading_rad: float) -> tuple[float, float]:
    """(ahead, starboard) metres of a spot at (north, east) from the boat, in the frame of the hold heading."""
    cos_h, sin_h = math.cos(hold_heading_rad), math.sin(hold_heading_rad)
    return north_m * cos_h + east_m * sin_h, -north_m * sin_h + east_m * cos_h


class StationKeeper:
    """Keeps the boat at a point: returns from beyond LOIT_RADIUS, holds bow-on when close."""

    def __init__(self) -> None:
        self._smoother = PositionSmoother()
        self.reset()

    def reset(self) -> None:
        """Forget the hold heading and whether it was returning (a new target)."""
        self.returning = False
        self.hold_heading_rad: float | None = None
        self.line_rad: float | None = None
        """The direction of the line held along (``hold_along``), or None."""
        self._line_crab_rad = 0.0
        self._target: tuple[float, float] | None = None
        self._last_time_s: float | None = None
        self._smoother.reset()

    def hold_along(self, heading_rad: float, crab_rad: float = 0.0) -> None:
        """Hold on the line through the spot along ``heading_rad`` (the next leg's), bow along it
        but for ``crab_rad`` (course minus heading that keeps the line at LINE_CREEP_SPEED_M_S)."""
        self.line_rad = self.hold_heading_rad = heading_rad
        self._line_crab_rad = crab_rad
        self.returning = False

    def setpoint(self, target_lat_deg: float, target_lon_deg: float, nav: NavState, params: ParamRegistry) -> Setpoint:
        """Set point that keeps the boat at the target."""
        if self._target != (target_lat_deg, target_lon_deg):
            preferred = (self.hold_heading_rad, self.line_rad, self._line_crab_rad) if self._target is None \
                else (None, None, 0.0)
            self.reset()
            self._target = (target_lat_deg, target_lon_deg)
            self.hold_heading_rad, self.line_rad, self._line_crab_rad = preferred
        dt_s = 0.0 if self._last_time_s is None else min(MAX_STEP_S, max(0.0, nav.time_s - self._last_time_s))
        self._last_time_s = nav.time_s
        frame = LocalFrame(target_lat_deg, target_lon_deg)
        boat_n, boat_e = self._smoother.update(*frame.to_ne(nav.lat_deg, nav.lon_deg), nav, dt_s,
                                               float(params["NAV_XTE_TC"]))
        to_spot_n, to_spot_e = -boat_n, -boat_e
        distance = math.hypot(to_spot_n, to_spot_e)
        radius = float(params["LOIT_RADIUS"])
        gain = float(params["LOIT_SPEED_GAIN"])
        if self._must_turn_round(to_spot_n, to_spot_e, distance, nav, radius):
            self.returning = True
        elif self.returning and distance <= RETURN_SHARE * radius:
            self.returning = False
        if self.returning:
            self.line_rad = None
            bearing = math.atan2(to_spot_e, to_spot_n)
            speed = min(float(params["WP_SPEED"]), gain * distance)
            heading_error = abs(wrap_pi(bearing - nav.yaw_rad))
            speed *= 1.0 - 0.5 * min(heading_error, math.pi / 2) / (math.pi / 2)
            return Setpoint(heading_rad=bearing, speed_m_s=max(speed, min(TURN_SPEED_M_S, float(params["WP_SPEED"]))))
        if self.hold_heading_rad is None:
            self.hold_heading_rad = nav.yaw_rad
        ahead, starboard = spot_in_hold_frame(to_spot_n, to_spot_e, self.hold_heading_rad)
        lookahead = LINE_LOOKAHEAD_M if self.line_rad is not None else float(params["NAV_LOS_DIST"])
        heading = wrap_pi(self.hold_heading_rad + math.atan(starboard / lookahead))
        speed = min(float(params["WP_SPEED"]), gain * ahead)
        if self.line_rad is not None:
            return self._along_line(heading, ahead, speed, nav, radius, float(params["WP_SPEED"]))
        share = 1.0 - math.exp(-dt_s / float(params["LOIT_HOLD_TC"]))
        self.hold_heading_rad = wrap_pi(self.hold_heading_rad + share * wrap_pi(heading - self.hold_heading_rad))
        return Setpoint(heading_rad=heading, speed_m_s=speed)

    def _along_line(self, heading_rad: float, ahead_m: float, speed_m_s: float, nav: NavState, radius_m: float,
                    top_speed_m_s: float) -> Setpoint:
        """Holding on the next leg's line: turning onto it with way on, then creeping along it
        (crabbed) until a radius past the spot, then as the spot asks (stopped when it is astern)."""
        heading = wrap_pi(heading_rad - self._line_crab_rad)
        if abs(wrap_pi(heading - nav.yaw_rad)) > LINE_TURN_RAD:
            speed_m_s = max(speed_m_s, LINE_TURN_SPEED_M_S)
        elif ahead_m > -radius_m:
            speed_m_s = max(speed_m_s, LINE_CREEP_SPEED_M_S)
        return Setpoint(heading_rad=heading, speed_m_s=min(speed_m_s, top_speed_m_s))

    def _must_turn_round(self, to_spot_n: float, to_spot_e: float, distance: float, nav: NavState,
                         radius: float) -> bool:
        """Holding, the spot is out of reach ahead: beyond the radius off the bow, beyond twice the
        radius anywhere, or astern with the boat still carried ahead (a current from astern)."""
        if self.returning or self.hold_heading_rad is None:
            return distance > radius
        if distance > HOLD_REACH_SHARE * radius:
            return True
        if self.line_rad is not None:
            return False  # along the next leg's line: coasting past the spot is on the way
        off_bow = abs(wrap_pi(math.atan2(to_spot_e, to_spot_n) - nav.yaw_rad))
        if distance > radius and off_bow > AHEAD_HALF_ANGLE_RAD:
            return True
        if abs(wrap_pi(nav.yaw_rad - self.hold_heading_rad)) > AHEAD_HALF_ANGLE_RAD:
            return False  # still turning to the hold heading: "ahead" is not the bow's yet
        ahead, _ = spot_in_hold_frame(to_spot_n, to_spot_e, self.hold_heading_rad)
        along_bow = nav.vel_ned_m_s[0] * math.cos(nav.yaw_rad) + nav.vel_ned_m_s[1] * math.sin(nav.yaw_rad)
        if ahead < -CARRIED_OFF_SHARE * radius and along_bow > CARRIED_OFF_M_S:
            self.hold_heading_rad = wrap_pi(self.hold_heading_rad + math.pi)  # the current is from astern
            return True
        return False
