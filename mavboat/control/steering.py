"""Heading control: the desired heading to a rudder command.

Default (NAV_TYPE 0): a PID designed on the first-order Nomoto model T r' + r = K delta of
the hull (docs/control.md has the derivation, the bandwidth and the damping):

    delta = s_p (Kp e + Ki int(e)) - s_d Kd (r - r_d) + r_d / K(U),  e = wrap(psi_d - psi),

- the derivative acts on the measured yaw rate r (the gyro), relative to the desired turn
  rate r_d (the filtered rate of change of psi_d, limited to STR_TURN_MAX), so a new heading
  gives no kick;
- r_d / K(U) is the rudder that holds that turn rate in steady state (feed-forward), with
  K(U) = STR_NOMOTO_K * U / CRUISE_SPEED (K grows with speed, K' = K L / U is constant);
- conditional integration: the integral grows only within STR_I_ERR of the set point, at
  0.5 m/s or more (slower, the rudder has little authority and a slow turn while station
  keeping would wind it up for the next leg), and while the rudder is not saturated in the
  direction it would grow; it is clamped to STR_ANG_IMAX; unwinding towards zero is always
  allowed;
- gains scheduled with speed: with K ~ U and T ~ 1/U, pole placement at a fixed omega_n and
  zeta gives Kp, Ki ~ 1 / U^2 (s_p = (CRUISE_SPEED / U)^2) and Kd about ~ 1 / U (s_d), capped
  at 4 times and 2 times below 0.5 m/s;
- the rudder moves at most STR_SLEW deg/s (inside the servo's 375 deg/s, so the command is
  one the servo follows) and within +-45 deg.

Seed (NAV_TYPE 1): the thesis' rudder PID, faithfully: output = Kp e + I - Kd de/dt (or
on the measurement with the "inner loop" switch), computed every 50 ms, integral clamped to
+-SEED_STR_IMAX, rudder limited to +-45 deg; the error is the shortest turn (unwrapped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.geodesy import wrap_pi
from mavboat.control.pid import Pid, PidGains, PidTerms, SampleHold
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

RUDDER_MAX_RAD = math.radians(45.0)

PARAMS = (
    # Pole placement at CRUISE_SPEED (K 2.3 /s, T 0.23 s): omega_n 2.5 rad/s, zeta 1.0 (docs/control.md).
    ParamSpec("STR_ANG_P", ParamType.REAL32, 0.62, 0.0, 10.0, "rad/rad", "Heading error to rudder angle gain at CRUISE_SPEED"),
    ParamSpec("STR_ANG_I", ParamType.REAL32, 0.15, 0.0, 5.0, "1/s", "Heading error integral gain"),
    ParamSpec("STR_ANG_IMAX", ParamType.REAL32, 10.0, 0.0, 45.0, "deg", "Limit of the heading integral term (rudder)"),
    ParamSpec("STR_I_ERR", ParamType.REAL32, 15.0, 0.0, 180.0, "deg", "The heading integral grows only within this error"),
    ParamSpec("STR_RATE_D", ParamType.REAL32, 0.07, 0.0, 5.0, "s", "Yaw-rate damping: rudder angle per rad/s of turn rate error"),
    ParamSpec("STR_NOMOTO_K", ParamType.REAL32, 2.3, 0.0, 50.0, "1/s", "Nomoto K at CRUISE_SPEED (turn-rate feed-forward); 0 = none"),
    ParamSpec("STR_TURN_MAX", ParamType.REAL32, 30.0, 1.0, 180.0, "deg/s", "Largest desired turn rate fed forward"),
    ParamSpec("STR_SLEW", ParamType.REAL32, 300.0, 10.0, 2000.0, "deg/s", "Rudder command rate limit"),
    ParamSpec("STR_SPD_SCALE", ParamType.INT8, 1, 0, 1, "", "1: schedule the steering gains with speed"),
    ParamSpec("SEED_STR_P", ParamType.REAL32, 2.0, 0.0, 50.0, "deg/deg", "Seed rudder PID: proportional gain"),
    ParamSpec("SEED_STR_I", ParamType.REAL32, 0.0, 0.0, 50.0, "1/s", "Seed rudder PID: integral gain"),
    ParamSpec("SEED_STR_D", ParamType.REAL32, 0.0, 0.0, 50.0, "s", "Seed rudder PID: derivative gain"),
    ParamSpec("SEED_STR_IMAX", ParamType.REAL32, 10.0, 0.0, 45.0, "deg", "Seed rudder PID: anti-windup limit"),
    ParamSpec("SEED_INNER", ParamType.INT8, 0, 0, 1, "", "Seed PIDs: 1 = derivative on the measurement ('inner loop')"),
    ParamSpec("SEED_TRIM", ParamType.REAL32, 0.0, -20.0, 20.0, "deg", "Seed rudder trim added to the PID output"),
)

SEED_SAMPLE_TIME_S = 0.05
_MIN_SCALING_SPEED_M_S = 0.5
_MAX_GAIN_SCALE = 4.0
TURN_RATE_FILTER_S = 0.3
"""Time constant of the filter on the desired turn rate (psi_d moves in GPS-rate steps)."""


@dataclass(frozen=True)
class SteeringOutput:
    """Rudder command (-1..1, + to starboard) and the PID terms behind it."""

    rudder: float
    terms: PidTerms


def speed_schedule(cruise_m_s: float, speed_m_s: float) -> tuple[float, float]:
    """(s_p, s_d): gain scales for Kp, Ki ((U0 / U)^2, at most 4) and Kd (U0 / U, at most 2)."""
    ratio = cruise_m_s / max(speed_m_s, _MIN_SCALING_SPEED_M_S)
    return min(_MAX_GAIN_SCALE, ratio**2), min(math.sqrt(_MAX_GAIN_SCALE), ratio)


def slew_limited(previous: float | None, wanted: float, max_rate: float, dt_s: float) -> float:
    """``wanted`` moved at most ``max_rate * dt_s`` from ``previous`` (None: no limit)."""
    if previous is None:
        return wanted
    step = max_rate * max(dt_s, 0.0)
    return max(previous - step, min(previous + step, wanted))


class HeadingController:
    """The default heading controller."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains(1.0, 1.0, integrate=True))
        self.reset()

    def reset(self) -> None:
        self._pid.reset()
        self._last_desired: float | None = None
        self._turn_rate = 0.0
        self._rudder_rad: float | None = None

    def _gains(self, scale_p: float, scale_d: float, integrate: bool) -> PidGains:
        p = self._params
        return PidGains(
            kp=p["STR_ANG_P"] * scale_p, ki=p["STR_ANG_I"] * scale_p if integrate else 0.0,
            kd=p["STR_RATE_D"] * scale_d, output_min=-RUDDER_MAX_RAD, output_max=RUDDER_MAX_RAD,
            integral_limit=math.radians(p["STR_ANG_IMAX"]), derivative_on_measurement=True,
        )

    def _desired_turn_rate(self, desired_rad: float, dt_s: float) -> float:
        """Filtered d(psi_d)/dt, within +-STR_TURN_MAX."""
        if self._last_desired is not None and dt_s > 0:
            limit = math.radians(self._params["STR_TURN_MAX"])
            raw = max(-limit, min(limit, wrap_pi(desired_rad - self._last_desired) / dt_s))
            self._turn_rate += (1.0 - math.exp(-dt_s / TURN_RATE_FILTER_S)) * (raw - self._turn_rate)
        self._last_desired = desired_rad
        return self._turn_rate

    def update(self, desired_rad: float, nav: NavState, dt_s: float, now_s: float) -> SteeringOutput:
        """Rudder for ``desired_rad`` from the heading in ``nav``; damping from the measured yaw rate."""
        p = self._params
        cruise = float(p["CRUISE_SPEED"])
        speed = nav.ground_speed_m_s
        scale_p, scale_d = speed_schedule(cruise, speed) if p["STR_SPD_SCALE"] else (1.0, 1.0)
        error = wrap_pi(desired_rad - nav.yaw_rad)
        unwinding = error * self._pid.integral < 0.0
        integrate = unwinding or (abs(error) <= math.radians(p["STR_I_ERR"]) and speed >= _MIN_SCALING_SPEED_M_S)
        self._pid.gains = self._gains(scale_p, scale_d, integrate)
        turn_rate = self._desired_turn_rate(desired_rad, dt_s)
        nomoto_k = float(p["STR_NOMOTO_K"]) * max(speed, _MIN_SCALING_SPEED_M_S) / cruise
        feed_forward = turn_rate / nomoto_k if nomoto_k > 0 else 0.0
        terms = self._pid.update(error, nav.yaw_rad, dt_s, feed_forward, setpoint=desired_rad,
                                 measurement_rate=nav.rates_rad_s[2] - turn_rate)
        rudder = slew_limited(self._rudder_rad, terms.output, math.radians(p["STR_SLEW"]), dt_s)
        self._rudder_rad = rudder
        return SteeringOutput(rudder / RUDDER_MAX_RAD, terms)


class SeedRudderPid:
    """The thesis' rudder PID at its 50 ms sample time, in its units (degrees) at the edges."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains())
        self._sample: SampleHold[SteeringOutput] = SampleHold(SEED_SAMPLE_TIME_S)

    def _gains(self) -> PidGains:
        p = self._params
        return PidGains(
            kp=p["SEED_STR_P"], ki=p["SEED_STR_I"], kd=p["SEED_STR_D"],
            output_min=-RUDDER_MAX_RAD, output_max=RUDDER_MAX_RAD,
            integral_limit=math.radians(p["SEED_STR_IMAX"]), derivative_on_measurement=bool(p["SEED_INNER"]),
        )

    def reset(self) -> None:
        self._pid.reset()
        self._sample.reset()

    def update(self, desired_rad: float, nav: NavState, dt_s: float, now_s: float) -> SteeringOutput:
        """Recompute every 50 ms; between samples the last output holds, as on the Arduino."""
        if not self._sample.due(now_s):
            return self._sample.held
        self._pid.gains = self._gains()
        heading_rad = nav.yaw_rad
        error = wrap_pi(desired_rad - heading_rad)  # the seed's shortest-turn unwrapping by 360
        terms = self._pid.update(error, heading_rad, SEED_SAMPLE_TIME_S, setpoint=desired_rad)
        trim = math.radians(self._params["SEED_TRIM"])
        rudder = max(-RUDDER_MAX_RAD, min(RUDDER_MAX_RAD, terms.output + trim))
        self._sample.held = SteeringOutput(rudder / RUDDER_MAX_RAD, terms)
        return self._sample.held
