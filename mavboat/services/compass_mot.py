"""COMPASS_MOT measured on the water, as ArduPilot's compassmot: MAV_CMD_PREFLIGHT_CALIBRATION param6 = 1.

Moored, or held straight on a calm lake with the rudder centred, the pilot raises the throttle
from stopped to full and back: the Earth's field in body axes stays put, so what changes with
the battery current is the motor's. The raw field is sampled against the current at 10 Hz and
fitted by ``estimators.compass_correction.motor_compensation_t_per_a``; COMPASSMOT_STATUS
reports the throttle, the current, the interference at the highest current (percent of the
field) and the compensation so far. Once the throttle is back to zero after a ramp of at least
MOT_MIN_RANGE_A, COMPASS_MOT_X/Y/Z are saved and COMPASS_MOTCT set to 2 (by current).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from estimators.compass_correction import motor_compensation_t_per_a
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.params import ParamRegistry
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.vehicle_state import VehicleState

MILLIGAUSS_T = 1e-7
MOT_MIN_RANGE_A = 1.0
STOPPED_THROTTLE = 0.02
MOTCT_CURRENT = 2


@dataclass(frozen=True)
class CompassMotContext:
    """What the measurement reads (the raw field, the current, the throttle) and writes (parameters)."""

    state: VehicleState
    params: ParamRegistry
    router: Router
    commands: CommandService
    announce: Callable[[str], None]


class CompassMotService:
    """Collects (field, current) while running; fits and saves when the throttle is back to zero."""

    def __init__(self, ctx: CompassMotContext) -> None:
        self._ctx = ctx
        self.running = False
        self._fields: list[tuple[float, float, float]] = []
        self._currents: list[float] = []
        ctx.commands.register(mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, self._calibrate)

    def update(self, now_s: float) -> None:
        """Take one sample; report; finish once a ramp is done and the throttle is back to zero."""
        if not self.running:
            return
        state = self._ctx.state
        imu, battery = state.last_imu, state.battery
        if imu is None or battery is None or not math.isfinite(battery.current_a):
            return
        self._fields.append(imu.mag_t)
        self._currents.append(battery.current_a)
        compensation = self._fit()
        self._ctx.router.broadcast(self._status(state.actuators.throttle, battery.current_a, compensation))
        ramped = compensation is not None and max(self._currents) - min(self._currents) >= MOT_MIN_RANGE_A
        if ramped and state.actuators.throttle <= STOPPED_THROTTLE:
            self._save(compensation)

    def _fit(self) -> tuple[float, float, float] | None:
        try:
            compensation, _ = motor_compensation_t_per_a(np.array(self._fields), np.array(self._currents))
        except ValueError:
            return None
        return compensation

    def _status(self, throttle: float, current_a: float,
                compensation: tuple[float, float, float] | None) -> mavlink.MAVLink_message:
        per_ampere_mg = tuple(v / MILLIGAUSS_T for v in compensation) if compensation else (0.0, 0.0, 0.0)
        field_mg = float(np.linalg.norm(np.mean(self._fields, axis=0))) / MILLIGAUSS_T
        interference = math.hypot(*per_ampere_mg) * max(self._currents) / field_mg * 100.0 if field_mg else 0.0
        return mavlink.MAVLink_compassmot_status_message(
            round(min(1.0, max(0.0, throttle)) * 1000), current_a, min(65535, round(interference)), *per_ampere_mg)

    def _save(self, compensation: tuple[float, float, float]) -> None:
        params = self._ctx.params
        for axis, value in zip("XYZ", compensation):
            params.set(f"COMPASS_MOT_{axis}", value / MILLIGAUSS_T)
        params.set("COMPASS_MOTCT", MOTCT_CURRENT)
        self.running = False
        x, y, z = (value / MILLIGAUSS_T for value in compensation)
        self._ctx.announce(f"compassmot saved: {x:.2f} {y:.2f} {z:.2f} mG/A")

    def _calibrate(self, request: CommandRequest) -> CommandResult:
        if request.param(6, 0.0) != 1.0:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED, "calibration: only compassmot (param6 = 1)")
        self._fields, self._currents = [], []
        self.running = True
        self._ctx.announce("compassmot: rudder centred, raise the throttle to full, then back to zero")
        return ACCEPTED
