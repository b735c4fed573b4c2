"""Speed control: the desired speed over ground to a throttle command (forward-only ESC).

Default (NAV_TYPE 0): feed-forward throttle from the CRUISE_SPEED / CRUISE_THROTTLE pair
(steady speed is close to linear in propeller speed for this hull, research section 1.3)
plus PI on the GPS ground speed with anti-windup, as ArduPilot's speed controller does.

Seed (NAV_TYPE 1): the thesis' speed PID on GPS speed in km/h with output in servo units
0..90 above the ESC's neutral, every 50 ms, integral clamped to +-SEED_SPD_IMAX; with
SEED_SPD_ON = 0 it holds a fixed throttle instead, as the thesis did while tuning the rudder.
"""

from __future__ import annotations

from dataclasses import dataclass

from mavboat.control.pid import Pid, PidGains, PidTerms, SampleHold
from mavboat.control.steering import SEED_SAMPLE_TIME_S
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

PARAMS = (
    ParamSpec("CRUISE_SPEED", ParamType.REAL32, 1.67, 0.1, 5.0, "m/s", "Speed reached at CRUISE_THROTTLE (feed-forward)"),
    # 59 % gives 1.67 m/s in flat water on the simulated catamaran (python -m sitl.identify).
    ParamSpec("CRUISE_THROTTLE", ParamType.REAL32, 59.0, 1.0, 100.0, "%", "Throttle that gives CRUISE_SPEED"),
    ParamSpec("SPEED_P", ParamType.REAL32, 0.2, 0.0, 5.0, "1/(m/s)", "Speed error to throttle gain"),
    ParamSpec("SPEED_I", ParamType.REAL32, 0.2, 0.0, 5.0, "1/m", "Speed error integral gain"),
    # 10 % covers the battery's sag (about 7 % more throttle at 20 % charge) without the 26 %
    # overshoot that 30 % gave after every waypoint (measured in the closed loop).
    ParamSpec("SPEED_IMAX", ParamType.REAL32, 10.0, 0.0, 100.0, "%", "Limit of the speed integral term"),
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


class SpeedController:
    """The default speed controller."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params
        self._pid = Pid(self._gains())

    def _gains(self) -> PidGains:
        p = self._params
        return PidGains(kp=p["SPEED_P"], ki=p["SPEED_I"], output_min=0.0, output_max=1.0,
                        integral_limit=p["SPEED_IMAX"] / 100.0)

    def reset(self) -> None:
        self._pid.reset()

    def update(self, desired_m_s: float, nav: NavState, dt_s: float, now_s: float) -> SpeedOutput:
        """Throttle to make good ``desired_m_s``; zero demand stops the motor outright."""
        self._pid.gains = self._gains()
        speed_m_s = nav.ground_speed_m_s
        if desired_m_s <= 0.0:
            self._pid.reset()
            return SpeedOutput(0.0, self._pid.update(0.0, speed_m_s, 0.0, setpoint=0.0))
        feed_forward = self._params["CRUISE_THROTTLE"] / 100.0 * desired_m_s / self._params["CRUISE_SPEED"]
        terms = self._pid.update(desired_m_s - speed_m_s, speed_m_s, dt_s, feed_forward, setpoint=desired_m_s)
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
