"""A tuning run made up from known answers: the plan's commands through a Nomoto hull and a
first-order surge, with white noise on the yaw rate and the speed, at the log's 20 Hz."""

from __future__ import annotations

import math

import numpy as np

from mavboat.modes.base import ModeNumber
from mavboat.tuning.plan import TuningPlan, command_at, duration_s, schedule
from mavboat.tuning.segments import TuningRecord

STEP_S = 0.05
SPEED_PER_THROTTLE = 3.1
"""Steady speed = 3.1 m/s x (throttle - 0.06): the line through (6 %, 0)."""
ZERO_THROTTLE = 0.06
SURGE_TC_S = 1.5
K_PER_U = 1.4
"""K = 1.4 /m x U, T = 0.45 m / U: K ~ U and T ~ 1 / U exactly."""
T_TIMES_U = 0.45
YAW_RATE_OFFSET = 0.004
"""rad/s the gyro bias estimate leaves."""


def steady_speed(throttle: float) -> float:
    """The made-up hull's steady speed at ``throttle``."""
    return max(0.0, SPEED_PER_THROTTLE * (throttle - ZERO_THROTTLE))


def synthetic_record(plan: TuningPlan = TuningPlan(), yaw_noise: float = 0.01, speed_noise: float = 0.05,
                     seed: int = 0, lead_s: float = 5.0, voltage_v: float = math.nan) -> TuningRecord:
    """The plan sailed by the made-up hull; ``lead_s`` of disarmed HOLD before it starts."""
    rng = np.random.default_rng(seed)
    holds = schedule(plan)
    count = round((lead_s + duration_s(plan)) / STEP_S)
    time_s = STEP_S * np.arange(count)
    rudder = np.zeros(count)
    throttle = np.zeros(count)
    speed = np.zeros(count)
    rate = np.zeros(count)
    for k in range(count):
        hold = command_at(holds, time_s[k] - lead_s)
        if hold is not None:
            rudder[k], throttle[k] = hold.rudder, hold.throttle
    for k in range(count - 1):
        a = math.exp(-STEP_S / SURGE_TC_S)
        speed[k + 1] = a * speed[k] + (1.0 - a) * steady_speed(throttle[k])
        u = max(speed[k], 0.05)
        gain, time_constant = K_PER_U * u, T_TIMES_U / u
        b = math.exp(-STEP_S / time_constant)
        rate[k + 1] = b * rate[k] + (1.0 - b) * (gain * rudder[k] * plan.rudder_travel_rad + YAW_RATE_OFFSET)
    armed = (time_s >= lead_s).astype(float)
    mode = np.where(armed > 0, int(ModeNumber.MANUAL), int(ModeNumber.HOLD)).astype(float)
    return TuningRecord(time_s=time_s, mode=mode, armed=armed, rudder=rudder, throttle=throttle,
                        yaw_rate_rad_s=rate + rng.normal(0.0, yaw_noise, count),
                        speed_m_s=speed + rng.normal(0.0, speed_noise, count),
                        battery_voltage_v=np.full(count, voltage_v) - 0.2 * throttle)
