"""The helm: the mode's set point through the selected controllers to rudder and throttle.

Runs at the control rate. A mode that steers by position without a trusted one drifts;
disarmed, the outputs are held safe and nothing winds up. The guidance step of the
leg being followed is kept for NAV_CONTROLLER_OUTPUT and the state log.
"""

from __future__ import annotations

import math
from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.algorithms import Algorithms
from mavboat.control.pid import PidTerms
from mavboat.control.speed import SpeedConditions
from mavboat.navigation.base import Guidance, LearnsCurrent, Navigator, TurnPlanner
from mavboat.navigation.station import DRIFT
from mavboat.state import ActuatorCommand, Setpoint
from mavboat.vehicle_state import VehicleState

CONTROL_RATE_HZ = 50.0
"""Rate of guidance, control, parameters and telemetry (ArduPilot Rover's 50 Hz loop). They run
at most once per sensor frame, so at SITL's default 50 ms lockstep frame they run at 20 Hz: the
seed's PID period, and every command computed is one the simulator applies."""
SERVO_CHANNELS = 16


def _clamp(value: float, low: float) -> float:
    """``value`` within [low, 1]; a non-finite command is no command (0), never full deflection."""
    if not math.isfinite(value):
        return 0.0
    return max(low, min(1.0, value))


class Helm:
    """Turns set points into actuator commands with the algorithms NAV_TYPE selects."""

    def __init__(self, state: VehicleState, algorithms: Algorithms) -> None:
        self._state = state
        self._algorithms = algorithms
        self.guidance: Guidance | None = None
        self.setpoint = Setpoint()
        self.steering_terms: PidTerms | None = None
        self.speed_terms: PidTerms | None = None
        self.servo_pwm_us: dict[int, int] = {}
        self.control_dt_s = 1.0 / CONTROL_RATE_HZ
        """Time since the last control step, as guidance integrates it."""
        self._last_control_s: float | None = None
        self._at_rest = True

    @property
    def navigator(self) -> Navigator:
        """The navigator NAV_TYPE selects."""
        return self._algorithms.guidance_control.navigator

    @property
    def keeps_station_at_holds(self) -> bool:
        """True when a hold at a waypoint keeps station; False when the motor stops (the thesis)."""
        return self._algorithms.guidance_control.keeps_station_at_holds

    def guide(self, leg: Leg, upcoming: GeoPoint | None = None) -> Guidance:
        """One guidance step along ``leg`` from the current estimate (kept for telemetry).

        ``upcoming``, the target after this leg's, lets a navigator that plans turns begin its
        turn before the waypoint.
        """
        navigator = self.navigator
        if isinstance(navigator, TurnPlanner):
            navigator.plan_turn(upcoming)
        self.guidance = navigator.guide(leg, self._state.nav, self.control_dt_s)
        return self.guidance

    def set_servo(self, channel: int, pwm_us: int) -> None:
        """Hold an auxiliary servo output (bait release and the like) at ``pwm_us``."""
        self.servo_pwm_us[channel] = pwm_us

    def step(self, now_s: float) -> None:
        """One control step: the mode's set point, the controllers, the outputs."""
        state = self._state
        dt = self.control_dt_s = (now_s - self._last_control_s if self._last_control_s is not None
                                  else 1.0 / CONTROL_RATE_HZ)
        self._last_control_s = now_s
        self.guidance = None
        mode = state.mode
        if mode.needs_position and not state.position_ok:
            setpoint = DRIFT  # never steer on a stale position, whatever the failsafe settings
        else:
            setpoint = mode.update(now_s)
        rudder = setpoint.rudder if setpoint.rudder is not None else 0.0
        throttle = setpoint.throttle if setpoint.throttle is not None else 0.0
        nav = state.nav
        controllers = self._algorithms.guidance_control
        self.setpoint = setpoint
        self.steering_terms = self.speed_terms = None
        if setpoint.heading_rad is not None and nav is not None:
            self._at_rest = False
            steering = controllers.heading.update(setpoint.heading_rad, nav, dt, now_s)
            rudder, self.steering_terms = steering.rudder, steering.terms
        holding_speed = setpoint.speed_m_s is not None and nav is not None
        if holding_speed:
            self._at_rest = False
            speed = controllers.speed.update(setpoint.speed_m_s, nav, dt, now_s, self._speed_conditions(rudder))
            throttle, self.speed_terms = speed.throttle, speed.terms
        else:
            self.reset_controllers()
        if not state.armed:
            state.actuators = ActuatorCommand.safe()
            if holding_speed:  # otherwise just reset above; nothing winds up while the outputs are held safe
                self.reset_controllers()
        else:
            state.actuators = ActuatorCommand(
                rudder=_clamp(rudder, -1.0), throttle=_clamp(throttle, 0.0),
                servo_pwm_us=tuple(self.servo_pwm_us.get(ch, 0) for ch in range(1, SERVO_CHANNELS + 1)),
            )

    def _speed_conditions(self, rudder: float) -> SpeedConditions:
        """The current the navigator has learnt, the battery's voltage and ``rudder``, for the speed feed-forward."""
        navigator = self.navigator
        battery = self._state.battery
        return SpeedConditions(
            current_ne_m_s=navigator.current.current_ne if isinstance(navigator, LearnsCurrent) else None,
            battery_voltage_v=battery.voltage_v if battery is not None else None, rudder=_clamp(rudder, -1.0))

    def reset_controllers(self) -> None:
        """Forget the controllers' integrators (a new mode, or nothing to hold)."""
        if self._at_rest:
            return  # nothing has run since the last reset (MANUAL and HOLD ask at every step)
        controllers = self._algorithms.guidance_control
        controllers.heading.reset()
        controllers.speed.reset()
        self._at_rest = True
