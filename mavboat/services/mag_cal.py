"""Onboard compass calibration as ground stations drive it, done by driving circles on the water.

Unlike ArduPilot's, it may run armed: a boat turns only under power (an uncalibrated compass
fails the pre-arm checks, so the boat is armed with them skipped, or forced, for it).

MAV_CMD_DO_START_MAG_CAL starts collecting the raw field (param3 = 1 saves the result at once,
as ArduPilot's autosave); MAG_CAL_PROGRESS reports the share of headings covered (36 sectors of
10 deg, each seen twice: two full circles) at 4 Hz; when they are covered the level fit of
``estimators.level_calibration`` runs against the World Magnetic Model's field at the boat, and
MAG_CAL_REPORT gives the offsets (of the field with the motor's compensated, COMPASS_MOT), the soft-iron terms and the fitness in mGauss (success when it
is within COMPASS_CAL_FIT). MAV_CMD_DO_ACCEPT_MAG_CAL saves COMPASS_OFS_*, COMPASS_DIA_*,
COMPASS_ODI_*; MAV_CMD_DO_CANCEL_MAG_CAL drops it. Level circles cannot see the vertical
terms: DIA_Z = 1, ODI_Y = ODI_Z = 0 and OFS_Z makes the vertical field the model's (see
``estimators.level_calibration``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone

import numpy as np

from estimators.declination import decimal_year, geomagnetic_field
from estimators.level_calibration import LevelCalibration, fit_level_calibration
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.vehicle_state import VehicleState

PARAMS = (
    ParamSpec("COMPASS_CAL_FIT", ParamType.REAL32, 16.0, 4.0, 32.0, "mGauss",
              "Largest RMS misfit of an onboard compass calibration that is accepted"),
)

MILLIGAUSS_T = 1e-7
SECTORS = 36
SIGHTINGS_PER_SECTOR = 2
PROGRESS_PERIOD_S = 0.25
MAX_SAMPLES = 20000


@dataclass(frozen=True)
class MagCalContext:
    """What the calibration reads and writes: the raw field, the boat's place, the parameters."""

    state: VehicleState
    params: ParamRegistry
    router: Router
    commands: CommandService
    announce: Callable[[str], None]


class MagCalService:
    """The calibration's state machine: idle, collecting, then a result waiting to be accepted."""

    def __init__(self, ctx: MagCalContext) -> None:
        self._ctx = ctx
        self._status = mavlink.MAG_CAL_NOT_STARTED
        self._samples: list[tuple[float, float, float]] = []
        self._sightings = [0] * SECTORS
        self._last_sector = -1
        self._autosave = False
        self._last_progress_s = -math.inf
        self._result: LevelCalibration | None = None
        register = ctx.commands.register
        register(mavlink.MAV_CMD_DO_START_MAG_CAL, self._start)
        register(mavlink.MAV_CMD_DO_ACCEPT_MAG_CAL, self._accept)
        register(mavlink.MAV_CMD_DO_CANCEL_MAG_CAL, self._cancel)

    @property
    def status(self) -> int:
        """The MAG_CAL_STATUS now."""
        return self._status

    def update(self, now_s: float) -> None:
        """Take the newest raw field while collecting; report progress; fit once the circles are done."""
        if self._status != mavlink.MAG_CAL_RUNNING_STEP_ONE:
            return
        imu = self._ctx.state.last_imu
        if imu is not None and len(self._samples) < MAX_SAMPLES:
            field_t = self._without_motor(imu.mag_t)
            self._samples.append(field_t)
            self._sight(field_t)
        if now_s - self._last_progress_s >= PROGRESS_PERIOD_S:
            self._last_progress_s = now_s
            self._ctx.router.broadcast(self._progress())
        if min(self._sightings) >= SIGHTINGS_PER_SECTOR:
            self._finish()

    def _without_motor(self, raw_t: tuple[float, float, float]) -> tuple[float, float, float]:
        """The raw field with the motor's compensated (COMPASS_MOTCT = 2): the circles are driven
        under power, and the offsets must not keep the current of that moment."""
        params, battery = self._ctx.params, self._ctx.state.battery
        if int(params["COMPASS_MOTCT"]) != 2 or battery is None or not math.isfinite(battery.current_a):
            return raw_t
        current = battery.current_a
        return tuple(value + params[f"COMPASS_MOT_{axis}"] * MILLIGAUSS_T * current
                     for value, axis in zip(raw_t, "XYZ"))

    def _sight(self, field_t: tuple[float, float, float]) -> None:
        """Count the heading sector of a sample, about the middle of the field's range so far."""
        xs = [s[0] for s in self._samples[-2000:]]
        ys = [s[1] for s in self._samples[-2000:]]
        centre_x, centre_y = (max(xs) + min(xs)) / 2.0, (max(ys) + min(ys)) / 2.0
        angle = math.atan2(field_t[1] - centre_y, field_t[0] - centre_x)
        sector = int((angle + math.pi) / (2.0 * math.pi) * SECTORS) % SECTORS
        # counted on entering a sector (each circle adds one to each), once the centre means something
        if len(self._samples) > 50 and sector != self._last_sector:
            self._sightings[sector] += 1
        self._last_sector = sector

    def _finish(self) -> None:
        ctx = self._ctx
        gps = ctx.state.gps
        if gps is None or not gps.has_fix:
            self._fail(mavlink.MAG_CAL_FAILED, "compass calibration: no GPS fix for the field model")
            return
        year = decimal_year(datetime.now(timezone.utc))
        north, east, down = geomagnetic_field(gps.lat_deg, gps.lon_deg, gps.alt_m, year).field_ned_t
        try:
            result = fit_level_calibration(np.array(self._samples), math.hypot(north, east), down)
        except ValueError as problem:
            self._fail(mavlink.MAG_CAL_FAILED_RADIUS, f"compass calibration: {problem}"[:50])
            return
        fitness_mg = result.fitness_t / MILLIGAUSS_T
        if fitness_mg > ctx.params["COMPASS_CAL_FIT"] or not all(0.8 <= d <= 1.2 for d in result.diagonal):
            self._result = result
            self._fail(mavlink.MAG_CAL_FAILED_RESIDUALS_HIGH, f"compass calibration failed: fit {fitness_mg:.1f} mG")
            return
        self._result = result
        self._status = mavlink.MAG_CAL_SUCCESS
        if self._autosave:
            self._save()
        ctx.router.broadcast(self._report())
        ctx.announce(f"compass calibration done: fit {fitness_mg:.1f} mG")

    def _fail(self, status: int, text: str) -> None:
        self._status = status
        self._ctx.router.broadcast(self._report())
        self._ctx.announce(text)

    def _save(self) -> None:
        result, params = self._result, self._ctx.params
        for axis, offset, diagonal, off_diagonal in zip("XYZ", result.offsets_t, result.diagonal, result.off_diagonal):
            params.set(f"COMPASS_OFS_{axis}", offset / MILLIGAUSS_T)
            params.set(f"COMPASS_DIA_{axis}", diagonal)
            params.set(f"COMPASS_ODI_{axis}", off_diagonal)

    def _progress(self) -> mavlink.MAVLink_message:
        covered = sum(min(count, SIGHTINGS_PER_SECTOR) for count in self._sightings)
        percent = round(100 * covered / (SECTORS * SIGHTINGS_PER_SECTOR))
        mask = bytearray(10)
        for sector, count in enumerate(self._sightings):
            if count:
                mask[sector // 8] |= 1 << (sector % 8)
        return mavlink.MAVLink_mag_cal_progress_message(0, 1, self._status, 1, percent, list(mask), 0.0, 0.0, 0.0)

    def _report(self) -> mavlink.MAVLink_message:
        result = self._result
        if result is None:
            ofs, dia, odi, fitness = (0.0,) * 3, (1.0,) * 3, (0.0,) * 3, 0.0
        else:
            ofs = tuple(v / MILLIGAUSS_T for v in result.offsets_t)
            dia, odi, fitness = result.diagonal, result.off_diagonal, result.fitness_t / MILLIGAUSS_T
        saved = int(self._status == mavlink.MAG_CAL_SUCCESS and self._autosave)
        return mavlink.MAVLink_mag_cal_report_message(0, 1, self._status, saved, fitness, *ofs, *dia, *odi,
                                                      0.0, 0, 0, 1.0)

    def _start(self, request: CommandRequest) -> CommandResult:
        if request.param(1, 0.0) not in (0.0, 1.0):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "compass calibration: only compass 1 (mask 0 or 1)")
        self._samples, self._sightings, self._result = [], [0] * SECTORS, None
        self._last_sector = -1
        self._autosave = bool(request.param(3, 0.0))
        self._status = mavlink.MAG_CAL_RUNNING_STEP_ONE
        self._last_progress_s = -math.inf
        self._ctx.announce("compass calibration: drive two full circles")
        return ACCEPTED

    def _accept(self, request: CommandRequest) -> CommandResult:
        if self._status != mavlink.MAG_CAL_SUCCESS or self._result is None:
            return CommandResult(mavlink.MAV_RESULT_FAILED, "compass calibration: nothing to accept")
        if not self._autosave:
            self._save()
        self._status = mavlink.MAG_CAL_NOT_STARTED
        self._ctx.announce("compass calibration saved")
        return ACCEPTED

    def _cancel(self, request: CommandRequest) -> CommandResult:
        self._status = mavlink.MAG_CAL_NOT_STARTED
        self._samples, self._result = [], None
        return ACCEPTED
