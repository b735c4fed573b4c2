"""Speed control: the desired speed over ground to a throttle command (forward-only ESC).

Default (NAV_TYPE 0), as ArduPilot's speed controller with what a slow boat needs:

- the set point is rate-limited to SPEED_ACCEL (m/s^2, up and down), starting from the
  speed the boat has: out of a hold the boat is asked for a speed it can reach, so the
  integral does not wind up during the acceleration and nothing overshoots;
- feed-forward from the throttle-to-speed map, a straight line through
  (SPEED_THR_MIN %, 0) and (CRUISE_THROTTLE %, CRUISE_SPEED): the simulated catamaran's
  steady speed is within 2 % of such a line from 1.6 to 8 km/h (python -m sitl.identify);
- a demand of zero or less stops the motor, the integral kept for the next demand;
- PI on the speed over ground along the bow (negative when the boat is pushed backwards,
  as it is when station keeping in a current), low-passed with SPEED_FILT; the integral
  grows only once the ramp has reached the demand, within SPEED_I_ERR of it and while the
  throttle is not saturated in that direction, up to SPEED_IMAX: enough for a current from
  ahead or a battery at 20 %. (Integrating the boat's lag behind the ramp overshot every
  speed step by 10 %.) Unwinding towards zero is always allowed: a boat coasting into a
  hold faster than asked wound it negative, and frozen there it held the next leg 25 % slow.

Seed (NAV_TYPE 1): the thesis' speed PID on GPS speed in km/h with output in servo units
0..90 above the ESC's neutral, every 50 ms, integral clamped to +-SEED_SPD_IMAX; with
SEED_SPD_ON = 0 it holds a fixed throttle instead, as the thesis did while tuning the rudder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavboat.control.pid import Pid, PidGains, PidTerms, SampleHold
from mavboat.control.steering import SEED_SAMPLE_TIME_S
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

PARAMS = (
    ParamSpec("CRUISE_SPEED", ParamType.REAL32, 1.67, 0.1, 5.0, "m/s", "Speed reached at CRUISE_THROTTLE (feed-forward)"),
    # 59 % gives 1.67 m/s in flat water on the simulated catamaran (python -m sitl.identify).
    ParamSpec("CRUISE_THROTTLE", ParamType.REAL32, 59.0, 1.0, 100.0, "%", "Throttle that gives CRUISE_SPEED"),
    # The identified map extrapolates to 0 m/s at 6 % (0.44 m/s at 20 %, 1.69 at 60 %).
    ParamSpec("SPEED_THR_MIN", ParamType.REAL32, 6.0, 0.0, 50.0, "%", "Throttle at which the boat starts to move (map offset)"),
    ParamSpec("SPEED_P", ParamType.REAL32, 0.2, 0.0, 5.0, "1/(m/s)", "Speed error to throttle gain"),
    ParamSpec("SPEED_I", ParamType.REAL32, 0.3, 0.0, 5.0, "1/m", "Speed error integral gain"),
    ParamSpec("SPEED_IMAX", ParamType.REAL32, 30.0, 0.0, 100.0, "%", "Limit of the speed integral term"),
    ParamSpec("SPEED_I_ERR", ParamType.REAL32, 0.3, 0.0, 5.0, "m/s", "The speed integral grows only within this error"),
    ParamSpec("SPEED_ACCEL", ParamType.REAL32, 0.5, 0.05, 10.0, "m/s/s", "Largest rate of change of the speed set point"),
    ParamSpec("SPEED_FILT", ParamType.REAL32, 0.3, 0.0, 5.0, "s", "Time constant of the speed measurement filter"),
    ParamSpec("SEED_SPD_P", ParamType.REAL32, 5.0, 0.0, 100.0, "unit/(km/h)", "Seed speed PID: gain, ESC servo units per km/h"),
    ParamSpec("SEED_SPD_I", ParamType.REAL32, 0.0, 0.0, 100.0, "unit/km", "Seed speed PID: integral gain"),
    ParamSpec("SEED_SPD_D", ParamType.REAL32, 0.0, 0.0, 100.0, "unit*h/km", "Seed speed PID: derivative gain"),
    ParamSpec("SEED_SPD_IMAX", ParamType.REAL32, 20.0, 0.0, 90.0, "unit", "Seed speed PID: anti-windup limit (servo units)"),
    ParamSpec("SEED_SPD_ON", ParamType.INT8, 1, 0, 1, "", "Seed speed PID on (1) or a fixed throttle SEED_THR_FIX (0)"),
    ParamSpec("SEED_THR_FIX", ParamType.REAL32, 30.0, 0.0, 100.0, "%", "Seed: fixed throttle when the speed PID is off"),
)

KMH_PER_M_S = 3.6
SEED_SERVO_RANGE = 90.0  # ESC servo value 90 (stopped) .. 180 (full), as in the thesis


@dataclass(frozen=True)
class SpeedOutput:
    """Throttle 0..1 and the PID terms behind it."""

    throttle: float
    terms: PidTerms


def map_throttle(speed_m_s: float, cruise_m_s: float, cruise_throttle: float, zero_throttle: float) -> float:
    """Throttle (0..1) for a steady ``speed_m_s`` on the line through (0, zero) and (cruise, cruise_throttle)."""
    return zero_throttle + (cruise_throttle - zero_throttle) * speed_m_s / cruise_m_s


def speed_along_bow(nav: NavState) -> float:
    """Speed over ground, negative when the ground velocity points behind the beam."""
    north, east = nav.vel_ned_m_s[0], nav.vel_ned_m_s[1]
    along = north * math.cos(nav.yaw_rad) + east * math.sin(nav.yaw_rad)
    return math.copysign(math.hypot(north, east), along)


def ramp_towards(current: float, target: float, max_rate: float, dt_s: float) -> float:
    """``current`` moved towards ``target`` by at most ``max_rate * dt_s``."""
    step = max_rate * max(dt_s, 0.0)
    return max(current - step, min(current + step, target))


class SpeedController:
    """The default speed controller."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains(integrate=True))
        self.reset()

    def _gains(self, integrate: bool) -> PidGains:
        p = self._params
        return PidGains(kp=p["SPEED_P"], ki=p["SPEED_I"] if integrate else 0.0, output_min=0.0, output_max=1.0,
                        integral_limit=p["SPEED_IMAX"] / 100.0)

    def reset(self) -> None:
        self._pid.reset()
        self._setpoint_m_s: float | None = None
        self._speed_m_s: float | None = None

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float) -> SpeedOutput:
        """Throttle to make good ``desired_m_s``; a demand of zero or less stops the motor.

        The integral is kept while stopped (station keeping asks for less than nothing each time
        the current has pushed it past the spot, and needs the same thrust a moment later); it
        is forgotten on ``reset``.
        """
        p = self._params
        measured = speed_along_bow(nav)
        if self._speed_m_s is None:
            self._speed_m_s = measured
        else:
            filter_s = float(p["SPEED_FILT"])
            share = 1.0 if filter_s <= 0 else 1.0 - math.exp(-max(dt_s, 0.0) / filter_s)
            self._speed_m_s += share * (measured - self._speed_m_s)
        speed = self._speed_m_s
        if desired_m_s <= 0.0:
            self._setpoint_m_s = None
            terms = self._pid.update(0.0, speed, 0.0, setpoint=desired_m_s)
            return SpeedOutput(0.0, terms._replace(output=0.0, saturated=terms.output != 0.0))
        if self._setpoint_m_s is None:
            self._setpoint_m_s = min(desired_m_s, max(speed, 0.0))
        self._setpoint_m_s = ramp_towards(self._setpoint_m_s, desired_m_s, float(p["SPEED_ACCEL"]), dt_s)
        setpoint = self._setpoint_m_s
        error = setpoint - speed
        ramping = abs(setpoint - desired_m_s) > 1e-9
        unwinding = error * self._pid.integral < 0.0
        self._pid.gains = self._gains(integrate=unwinding or (not ramping and abs(error) <= float(p["SPEED_I_ERR"])))
        feed_forward = map_throttle(setpoint, float(p["CRUISE_SPEED"]), p["CRUISE_THROTTLE"] / 100.0,
                                    p["SPEED_THR_MIN"] / 100.0)
        terms = self._pid.update(error, speed, dt_s, feed_forward, setpoint=setpoint)
        return SpeedOutput(terms.output, terms)


class SeedSpeedPid:
    """The thesis' speed PID, in km/h and ESC servo units at the edges, every 50 ms."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains())
        self._sample: SampleHold[SpeedOutput] = SampleHold(SEED_SAMPLE_TIME_S)

    def _gains(self) -> PidGains:
        p = self._params
        per_unit = KMH_PER_M_S / SEED_SERVO_RANGE  # (servo units per km/h) -> (throttle per m/s)
        return PidGains(
            kp=p["SEED_SPD_P"] * per_unit, ki=p["SEED_SPD_I"] * per_unit, kd=p["SEED_SPD_D"] * per_unit,
            output_min=0.0, output_max=1.0, integral_limit=p["SEED_SPD_IMAX"] / SEED_SERVO_RANGE,
            derivative_on_measurement=bool(p["SEED_INNER"]),
        )

    def reset(self) -> None:
        self._pid.reset()
        self._sample.reset()

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float) -> SpeedOutput:
        """Recompute every 50 ms on the GPS speed; between samples the last output holds."""
        if not self._sample.due(now_s):
            return self._sample.held
        self._pid.gains = self._gains()
        speed_m_s = nav.ground_speed_m_s
        if not self._params["SEED_SPD_ON"]:
            self._pid.reset()  # the thesis wrote the fixed throttle straight to the ESC
            fixed = self._params["SEED_THR_FIX"] / 100.0
            terms = self._pid.update(0.0, speed_m_s, 0.0, feed_forward=fixed, setpoint=desired_m_s)
        else:
            terms = self._pid.update(desired_m_s - speed_m_s, speed_m_s, SEED_SAMPLE_TIME_S, setpoint=desired_m_s)
        self._sample.held = SpeedOutput(terms.output if desired_m_s > 0 else 0.0, terms)
        return self._sample.held
