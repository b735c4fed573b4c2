"""Speed control: the desired speed over ground to a throttle command (forward-only ESC).

Default (NAV_TYPE 0), as ArduPilot's speed controller with what a slow boat needs:

- the set point is rate-limited to SPEED_ACCEL (m/s^2, up and down), starting from the
  speed the boat has: out of a hold the boat is asked for a speed it can reach, so the
  integral does not wind up during the acceleration and nothing overshoots;
- feed-forward from the throttle-to-speed map, a straight line through
  (SPEED_THR_MIN %, 0) and (CRUISE_THROTTLE %, CRUISE_SPEED): the simulated catamaran's
  steady speed is within 2 % of such a line from 1.6 to 8 km/h (python -m sitl.identify);
  the map is read at the speed through the water that makes the set speed over ground in
  the water current the navigator has learnt (``water_speed_for``; the helm passes it), so
  a new leg starts with the thrust its direction needs instead of the integral learning it
  again on each leg; and at that speed times 1 + SPEED_TURN_FF x rudder^2 (rudder -1..1):
  a turn's drag, which at full rudder left the boat 0.82 m/s of its 1.38 (python -m
  sitl.identify: a throttle's straight speed over the speed it keeps in a steady turn is
  1 + (0.53..0.70) rudder^2 from 20 deg to full rudder, at 0.8 and 1.39 m/s);
- the throttle is scaled by MOT_BAT_VOLT_MAX over the filtered battery voltage (clamped at
  MOT_BAT_VOLT_MIN): the ESC's duty times the pack voltage drives the motor, so a sagging
  pack is given the duty a full one needed (off when MOT_BAT_VOLT_MAX is 0 or no voltage is
  known);
- a demand of zero or less stops the motor, the integral kept for the next demand;
- PI on the speed over ground along the bow (negative when the boat is pushed backwards,
  as it is when station keeping in a current), low-passed with SPEED_FILT; the integral
  grows only once the ramp has reached the demand, within SPEED_I_ERR of it and while the
  throttle is not saturated in that direction, the boat is not turning faster than
  TURNING_RATE_RAD_S and not closing the error within CLOSING_HORIZON_S at its present
  acceleration, up to SPEED_IMAX. (Integrating the boat's lag behind the ramp overshot
  every speed step by 10 %; integrating the drag of a sharp turn out of a hold overshot the
  leg after it by 20 %; integrating the lag of a boat still accelerating overshot a
  first-order boat of 0.5 to 3 s lag by 4 to 7.5 %.) Unwinding towards zero is always
  allowed: a boat coasting into a hold faster than asked wound it negative, and frozen
  there it held the next leg 25 % slow.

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
    # sitl.identify's steady turns: straight speed / turning speed = 1 + 0.54..0.62 rudder^2.
    ParamSpec("SPEED_TURN_FF", ParamType.REAL32, 0.6, 0.0, 3.0, "",
              "Turn drag feed-forward: the map is read at the speed times 1 + this x rudder^2"),
    # A full 6S pack under a cruising load reads 25.1-25.2 V (sitl.identify), the map's voltage.
    ParamSpec("MOT_BAT_VOLT_MAX", ParamType.REAL32, 25.2, 0.0, 60.0, "V",
              "Battery voltage the throttle map was made at; 0 = no voltage compensation"),
    ParamSpec("MOT_BAT_VOLT_MIN", ParamType.REAL32, 19.8, 0.0, 60.0, "V",
              "Battery voltage below which the throttle is compensated no further"),
    ParamSpec("SEED_SPD_P", ParamType.REAL32, 5.0, 0.0, 100.0, "unit/(km/h)", "Seed speed PID: gain, ESC servo units per km/h"),
    ParamSpec("SEED_SPD_I", ParamType.REAL32, 0.0, 0.0, 100.0, "unit/km", "Seed speed PID: integral gain"),
    ParamSpec("SEED_SPD_D", ParamType.REAL32, 0.0, 0.0, 100.0, "unit*h/km", "Seed speed PID: derivative gain"),
    ParamSpec("SEED_SPD_IMAX", ParamType.REAL32, 20.0, 0.0, 90.0, "unit", "Seed speed PID: anti-windup limit (servo units)"),
    ParamSpec("SEED_SPD_ON", ParamType.INT8, 1, 0, 1, "", "Seed speed PID on (1) or a fixed throttle SEED_THR_FIX (0)"),
    ParamSpec("SEED_THR_FIX", ParamType.REAL32, 30.0, 0.0, 100.0, "%", "Seed: fixed throttle when the speed PID is off"),
)

KMH_PER_M_S = 3.6
TURNING_RATE_RAD_S = 0.15
"""A yaw rate beyond this (8.6 deg/s) is a turn: its drag is passing, not a model error to integrate."""
CLOSING_HORIZON_S = 2.0
"""A boat whose speed would close its error within this time at its present acceleration is
still converging (lagging behind the ramp out of a hold): that error is not integrated."""
VOLTAGE_FILTER_S = 2.0
"""Time constant of the battery-voltage filter (the sag follows each throttle change at once)."""
SEED_SERVO_RANGE = 90.0  # ESC servo value 90 (stopped) .. 180 (full), as in the thesis


@dataclass(frozen=True)
class SpeedConditions:
    """What the feed-forward takes into account besides the speed: the water current
    (north, east, m/s) and the battery's voltage (V), None where unknown, and this step's
    rudder command (-1..1)."""

    current_ne_m_s: tuple[float, float] | None = None
    battery_voltage_v: float | None = None
    rudder: float = 0.0


UNKNOWN_CONDITIONS = SpeedConditions()


@dataclass(frozen=True)
class SpeedOutput:
    """Throttle 0..1 and the PID terms behind it."""

    throttle: float
    terms: PidTerms


def map_throttle(speed_m_s: float, cruise_m_s: float, cruise_throttle: float, zero_throttle: float) -> float:
    """Throttle (0..1) for a steady ``speed_m_s`` on the line through (0, zero) and (cruise, cruise_throttle)."""
    return zero_throttle + (cruise_throttle - zero_throttle) * speed_m_s / cruise_m_s


def water_speed_for(ground_speed_m_s: float, heading_rad: float, current_ne_m_s: tuple[float, float]) -> float:
    """Speed through the water along the bow that makes ``ground_speed_m_s`` over ground in the current.

    The ground velocity is u b + c (b the bow's unit vector): |u b + c| = V gives
    u = sqrt(V^2 - c_across^2) - c_along; a current across the bow stronger than V leaves
    u = -c_along (as close as the boat can come).
    """
    north, east = current_ne_m_s
    along = north * math.cos(heading_rad) + east * math.sin(heading_rad)
    across = -north * math.sin(heading_rad) + east * math.cos(heading_rad)
    return math.sqrt(max(0.0, ground_speed_m_s**2 - across**2)) - along


def voltage_scale(voltage_v: float | None, reference_v: float, lowest_v: float) -> float:
    """Throttle multiplier reference / voltage, the voltage clamped to [lowest, reference]; 1 when off or unknown."""
    if reference_v <= 0.0 or voltage_v is None or not math.isfinite(voltage_v) or voltage_v <= 0.0:
        return 1.0
    return reference_v / max(min(lowest_v, reference_v), min(voltage_v, reference_v))


def speed_along_bow(nav: NavState) -> float:
    """Speed over ground, negative when the ground velocity points behind the beam."""
    north, east = nav.vel_ned_m_s[0], nav.vel_ned_m_s[1]
    along = north * math.cos(nav.yaw_rad) + east * math.sin(nav.yaw_rad)
    return math.copysign(math.hypot(north, east), along)


def ramp_towards(current: float, target: float, max_rate: float, dt_s: float) -> float:
    """``current`` moved towards ``target`` by at most ``max_rate * dt_s``."""
    step = max_rate * max(dt_s, 0.0)
    return max(current - step, min(current + step, target))


def low_pass(filtered: float | None, sample: float, dt_s: float, time_constant_s: float) -> float:
    """First-order filter step from ``filtered`` towards ``sample`` (``sample`` itself at first or with no lag)."""
    if filtered is None or time_constant_s <= 0.0:
        return sample
    return filtered + (1.0 - math.exp(-max(dt_s, 0.0) / time_constant_s)) * (sample - filtered)


class SpeedController:
    """The default speed controller."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains(integrate=True))
        self.reset()

    def _gains(self, integrate: bool, output_max: float = 1.0) -> PidGains:
        p = self._params
        return PidGains(kp=p["SPEED_P"], ki=p["SPEED_I"] if integrate else 0.0, output_min=0.0,
                        output_max=output_max, integral_limit=p["SPEED_IMAX"] / 100.0)

    def reset(self) -> None:
        self._pid.reset()
        self._setpoint_m_s: float | None = None
        self._speed_m_s: float | None = None
        self._voltage_v: float | None = None

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float,
               conditions: SpeedConditions = UNKNOWN_CONDITIONS) -> SpeedOutput:
        """Throttle to make good ``desired_m_s`` in ``conditions``; a demand of zero or less stops the motor.

        The PID works in the throttle a pack at MOT_BAT_VOLT_MAX would need; the output is
        that scaled to the measured voltage. The integral is kept while stopped (station
        keeping asks for less than nothing each time the current has pushed it past the spot,
        and needs the same thrust a moment later); it is forgotten on ``reset``.
        """
        p = self._params
        previous = self._speed_m_s
        self._speed_m_s = low_pass(self._speed_m_s, speed_along_bow(nav), dt_s, float(p["SPEED_FILT"]))
        speed = self._speed_m_s
        acceleration = (speed - previous) / dt_s if previous is not None and dt_s > 0 else 0.0
        if conditions.battery_voltage_v is not None and math.isfinite(conditions.battery_voltage_v):
            self._voltage_v = low_pass(self._voltage_v, conditions.battery_voltage_v, dt_s, VOLTAGE_FILTER_S)
        scale = voltage_scale(self._voltage_v, float(p["MOT_BAT_VOLT_MAX"]), float(p["MOT_BAT_VOLT_MIN"]))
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
        turning = abs(nav.rates_rad_s[2]) > TURNING_RATE_RAD_S
        unwinding = error * self._pid.integral < 0.0
        closing = error * acceleration > 0.0 and abs(acceleration) * CLOSING_HORIZON_S >= abs(error)
        settled = not (ramping or turning or closing) and abs(error) <= float(p["SPEED_I_ERR"])
        self._pid.gains = self._gains(integrate=unwinding or settled, output_max=1.0 / scale)
        water_speed = (setpoint if conditions.current_ne_m_s is None
                       else water_speed_for(setpoint, nav.yaw_rad, conditions.current_ne_m_s))
        water_speed *= 1.0 + float(p["SPEED_TURN_FF"]) * conditions.rudder**2
        feed_forward = map_throttle(water_speed, float(p["CRUISE_SPEED"]), p["CRUISE_THROTTLE"] / 100.0,
                                    p["SPEED_THR_MIN"] / 100.0)
        terms = self._pid.update(error, speed, dt_s, feed_forward, setpoint=setpoint)
        return SpeedOutput(min(1.0, terms.output * scale), terms)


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

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float,
               conditions: SpeedConditions = UNKNOWN_CONDITIONS) -> SpeedOutput:
        """Recompute every 50 ms on the GPS speed; between samples the last output holds.

        ``conditions`` are not used: the thesis' PID knew neither the current nor the voltage.
        """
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
