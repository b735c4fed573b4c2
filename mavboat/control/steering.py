"""Heading control: the desired heading to a rudder command.

Default (NAV_TYPE 0): PI on the wrapped heading error with yaw-rate damping, gains scaled
with speed because rudder authority grows with the square of the water speed (Nomoto
K ~ U^2; research section 4.3). The design values come from pole placement on the
first-order Nomoto model T r' + r = K delta (Fossen 2021, section 15.3):
Kp = omega_n^2 T / K, Kd = (2 zeta omega_n T - 1) / K.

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
    ParamSpec("STR_ANG_P", ParamType.REAL32, 0.9, 0.0, 10.0, "rad/rad", "Heading error to rudder angle gain at CRUISE_SPEED"),
    ParamSpec("STR_ANG_I", ParamType.REAL32, 0.1, 0.0, 5.0, "1/s", "Heading error integral gain"),
    ParamSpec("STR_ANG_IMAX", ParamType.REAL32, 10.0, 0.0, 45.0, "deg", "Limit of the heading integral term (rudder)"),
    ParamSpec("STR_RATE_D", ParamType.REAL32, 0.2, 0.0, 5.0, "s", "Yaw-rate damping: rudder angle per rad/s of turn rate"),
    ParamSpec("STR_SPD_SCALE", ParamType.INT8, 1, 0, 1, "", "1: scale steering gains with (CRUISE_SPEED / speed)^2"),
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


@dataclass(frozen=True)
class SteeringOutput:
    """Rudder command (-1..1, + to starboard) and the PID terms behind it."""

    rudder: float
    terms: PidTerms


class HeadingController:
    """The default heading controller."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains(1.0))

    def reset(self) -> None:
        self._pid.reset()

    def _gains(self, scale: float) -> PidGains:
        p = self._params
        return PidGains(
            kp=p["STR_ANG_P"] * scale, ki=p["STR_ANG_I"] * scale, kd=p["STR_RATE_D"] * scale,
            output_min=-RUDDER_MAX_RAD, output_max=RUDDER_MAX_RAD,
            integral_limit=math.radians(p["STR_ANG_IMAX"]), derivative_on_measurement=True,
        )

    def update(self, desired_rad: float, nav: NavState, dt_s: float, now_s: float) -> SteeringOutput:
        """Rudder for ``desired_rad`` from the heading in ``nav``; damping from the measured yaw rate."""
        scale = 1.0
        if self._params["STR_SPD_SCALE"]:
            cruise = float(self._params["CRUISE_SPEED"])
            scale = min(_MAX_GAIN_SCALE, (cruise / max(nav.ground_speed_m_s, _MIN_SCALING_SPEED_M_S)) ** 2)
        self._pid.gains = self._gains(scale)
        heading_rad = nav.yaw_rad
        error = wrap_pi(desired_rad - heading_rad)
        terms = self._pid.update(error, heading_rad, dt_s, setpoint=desired_rad, measurement_rate=nav.rates_rad_s[2])
        return SteeringOutput(terms.output / RUDDER_MAX_RAD, terms)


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
