"""Arming and health: the pre-arm checks, arm and disarm, and SYS_STATUS's sensor health.

The checks are ArduPilot's for a boat: a healthy IMU and attitude, a GPS fix and a home, a
plausible compass field, a battery above critical, and the boat inside its fence. Arming
with ARMING_CHECK 0 or the force code skips them; a mode that may not be armed in (RTL)
refuses whatever the code. Home moves to where the boat is armed unless it was placed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from mavboat.estimation import MILLIGAUSS_TO_TESLA, StateEstimator
from mavboat.failsafe import Failsafe, Failsafes
from mavboat.fence_check import FenceCheck
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.pilot import PilotInput
from mavboat.services.statustext import StatusText
from mavboat.state import ActuatorCommand, Home, SensorHealth
from mavboat.vehicle_state import VehicleState

PARAMS = (
    ParamSpec("ARMING_CHECK", ParamType.INT8, 1, 0, 1, "", "1: refuse to arm when a pre-arm check fails"),
)

MAG_FIELD_MIN_MG = 185.0
"""A magnetometer reading below this is not the Earth's field (ArduPilot's pre-arm bound)."""
MAG_FIELD_MAX_MG = 875.0
"""A magnetometer reading above this is not the Earth's field (ArduPilot's pre-arm bound)."""
IMU_TIMEOUT_S = 0.5
"""An IMU silent this long is not healthy."""


@dataclass(frozen=True)
class ArmingContext:
    """What arming reads (state, estimate, pilot, failsafes, fence) and what it may do."""

    state: VehicleState
    params: ParamRegistry
    estimator: Callable[[], StateEstimator]
    pilot: PilotInput
    failsafes: Failsafes
    fence: FenceCheck
    status: StatusText
    set_home: Callable[[Home, str], None]
    send_heartbeat: Callable[[], object]


class Arming:
    """Arms and disarms the boat; judges its health at 10 Hz."""

    def __init__(self, ctx: ArmingContext) -> None:
        self._ctx = ctx

    def prearm_failures(self) -> list[str]:
        """Reasons the boat is not ready to arm (empty when it is)."""
        state, params = self._ctx.state, self._ctx.params
        health = state.health
        failures = []
        if not (health.gyro and health.accel):
            failures.append("IMU not healthy")
        if not health.ahrs:
            failures.append("attitude estimate not healthy")
        if not health.gps:
            failures.append("no GPS fix")
        if state.home is None:
            failures.append("home not set")
        if state.last_imu is not None:
            field_mg = math.hypot(*state.last_imu.mag_t) / MILLIGAUSS_TO_TESLA
            if not MAG_FIELD_MIN_MG <= field_mg <= MAG_FIELD_MAX_MG:
                failures.append(f"compass field {field_mg:.0f} mG implausible")
        battery = state.battery
        critical_v = params["BATT_CRT_VOLT"]
        if battery is not None and critical_v > 0 and battery.voltage_v < critical_v:
            failures.append(f"battery {battery.voltage_v:.1f} V below critical")
        if state.position_ok and self._ctx.fence.excludes(state.position):
            failures.append("outside the fence")
        return failures

    def arm(self, force: bool = False) -> str | None:
        """Arm; None on success, else the reason (pre-arm failure or a mode that may not be armed in)."""
        ctx = self._ctx
        state = ctx.state
        if state.armed:
            return None
        if not state.mode.can_arm_in:
            return f"cannot arm in {state.mode.name}"
        if ctx.params["ARMING_CHECK"] and not force:
            failures = self.prearm_failures()
            if failures:
                return "Arm: " + failures[0]
        if not state.home_set_explicitly and state.position_ok:
            # as ArduPilot: home is where the boat is armed, unless someone put it elsewhere
            ctx.set_home(Home(state.nav.lat_deg, state.nav.lon_deg, state.nav.alt_m), "armed here")
        state.armed = True
        ctx.status.info("Throttle armed")
        ctx.send_heartbeat()
        return None

    def disarm(self, reason: str) -> None:
        """Disarm: outputs go safe at once."""
        state = self._ctx.state
        if not state.armed:
            return
        state.armed = False
        state.actuators = ActuatorCommand.safe()
        self._ctx.status.info(f"Throttle disarmed ({reason})")
        self._ctx.send_heartbeat()

    def update_health(self, now_s: float) -> None:
        """Judge each sensor and the pre-arm checks for SYS_STATUS (the verdict kept in the state)."""
        ctx = self._ctx
        state = ctx.state
        imu = state.last_imu
        imu_fresh = imu is not None and now_s - imu.time_s <= IMU_TIMEOUT_S
        estimator = ctx.estimator()
        est = estimator.attitude
        battery_failing = {Failsafe.BATTERY_LOW, Failsafe.BATTERY_CRITICAL} & ctx.failsafes.active
        health = SensorHealth(
            gyro=imu_fresh and bool(all(math.isfinite(v) for v in imu.gyro_rad_s)),
            accel=imu_fresh and bool(all(math.isfinite(v) for v in imu.accel_m_s2)),
            mag=imu_fresh and est is not None and bool(est.mag_accepted),
            gps=estimator.position_ok(now_s),
            ahrs=est is not None and bool(est.healthy),
            rc=ctx.pilot.rc_fresh(now_s),
            battery=state.battery is not None and not battery_failing,
            prearm=state.health.prearm,  # the last verdict, replaced below only when it changes
        )
        state.health = health
        prearm = not self.prearm_failures()
        if prearm != health.prearm:
            state.health = dataclasses.replace(health, prearm=prearm)
