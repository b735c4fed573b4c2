"""``mavboat tune LOG``: the hull identified from a run's state log, and the gains it implies.

Uses only what the boat itself logs (commands, the estimator's yaw rate and velocity), so a
real boat's log works as a simulated one's. Per yaw record: Nomoto K, T (and a dead time,
and a yaw-rate offset for what the gyro bias estimate and rudder trim leave) by an
output-error fit; per straight run after a throttle change: the speed's step response,
whose final value is the steady speed. The steady speeds give the throttle map, made at
the battery voltage of those runs (MOT_BAT_VOLT_MAX: the speed controller scales the
throttle by it over the voltage it sees).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mavboat.control.speed import PARAMS as SPEED_PARAMS
from mavboat.control.steering import RUDDER_MAX_RAD
from mavboat.logs.run_folder import find_run_files
from mavboat.logs.state_log import read_state_log
from mavboat.tuning.first_order import FirstOrderFit, fit_first_order
from mavboat.tuning.gains import TunedParameters, fit_throttle_map, heading_gains, nomoto_at_speed
from mavboat.tuning.segments import Segment, TuningRecord, find_segments

MIN_YAW_R_SQUARED = 0.6
"""A yaw fit explaining less of the yaw rate than this is not trusted (waves, a pilot's hand)."""
SETTLED_TIME_CONSTANTS = 3.0
"""A straight run counts for the map only if it lasted this many surge time constants (95 %)."""
MIN_SPEED_M_S = 0.1
MAX_DELAY_SAMPLES = 3


class TuningError(ValueError):
    """A log from which no tuning can be had; the message says what is missing."""


@dataclass(frozen=True)
class YawFit:
    """Nomoto K and T from one yaw record."""

    throttle: float
    speed_m_s: float
    gain_per_s: float
    time_constant_s: float
    delay_s: float
    offset_rad_s: float
    rms_residual_rad_s: float
    r_squared: float
    duration_s: float


@dataclass(frozen=True)
class SpeedPoint:
    """The steady speed at one throttle, from the step response after the throttle changed."""

    throttle: float
    speed_m_s: float
    time_constant_s: float
    r_squared: float
    duration_s: float
    battery_voltage_v: float
    """Median over the run (NaN: not logged)."""


@dataclass(frozen=True)
class TuningResult:
    """Everything ``mavboat tune`` found in one log."""

    source: Path
    yaw_fits: tuple[YawFit, ...]
    speed_points: tuple[SpeedPoint, ...]
    rejected: tuple[str, ...]
    """Segments found but not used, with the reason."""
    cruise_gain_per_s: float
    cruise_time_constant_s: float
    gains: TunedParameters


def record_from_log(path: Path) -> TuningRecord:
    """The columns the identification needs, from the state log that ``path`` names."""
    files = find_run_files(path)
    if not files.state_logs:
        raise TuningError(f"{path}: no state log (.statelog) here; mavboat tune needs the vehicle's state log")
    log = read_state_log(files.state_logs)
    missing = [name for name in ("time_s", "mode", "armed", "out_rudder", "out_throttle", "est_yaw_rate_rad_s",
                                 "est_vel_north_m_s", "est_vel_east_m_s", "est_yaw_rad") if not log.has(name)]
    if missing:
        raise TuningError(f"{path}: the state log has no column {', '.join(missing)}")
    yaw = log.column("est_yaw_rad")
    north, east = log.column("est_vel_north_m_s"), log.column("est_vel_east_m_s")
    along = north * np.cos(yaw) + east * np.sin(yaw)
    voltage = log.column("batt_voltage_v") if log.has("batt_voltage_v") else np.full(len(yaw), np.nan)
    return TuningRecord(time_s=log.column("time_s"), mode=log.column("mode"), armed=log.column("armed"),
                        rudder=log.column("out_rudder"), throttle=log.column("out_throttle"),
                        yaw_rate_rad_s=log.column("est_yaw_rate_rad_s"),
                        speed_m_s=np.copysign(np.hypot(north, east), along), battery_voltage_v=voltage)


def fit_yaw(record: TuningRecord, segment: Segment, rudder_travel_rad: float) -> YawFit:
    """Nomoto fit of one yaw record: rudder angle in, yaw rate out."""
    rows = slice(segment.start, segment.stop)
    time_s = record.time_s[rows]
    fit: FirstOrderFit = fit_first_order(time_s, record.rudder[rows] * rudder_travel_rad,
                                         record.yaw_rate_rad_s[rows], MAX_DELAY_SAMPLES)
    return YawFit(throttle=segment.throttle, speed_m_s=float(np.mean(record.speed_m_s[rows])), gain_per_s=fit.gain,
                  time_constant_s=fit.time_constant_s, delay_s=fit.delay_s, offset_rad_s=fit.offset,
                  rms_residual_rad_s=fit.rms_residual, r_squared=fit.r_squared,
                  duration_s=float(time_s[-1] - time_s[0]))


def fit_speed(record: TuningRecord, segment: Segment) -> SpeedPoint:
    """The speed's step response over a straight run: its final value and time constant."""
    rows = slice(segment.start, segment.stop)
    time_s = record.time_s[rows]
    fit = fit_first_order(time_s, np.ones(len(time_s)), record.speed_m_s[rows], 0, with_offset=False)
    voltage = record.battery_voltage_v[rows]
    voltage = voltage[np.isfinite(voltage)]
    return SpeedPoint(throttle=segment.throttle, speed_m_s=fit.gain, time_constant_s=fit.time_constant_s,
                      r_squared=fit.r_squared, duration_s=float(time_s[-1] - time_s[0]),
                      battery_voltage_v=float(np.median(voltage)) if len(voltage) else float("nan"))


def tune_record(record: TuningRecord, cruise_speed_m_s: float, source: Path = Path("-"),
                rudder_travel_rad: float = RUDDER_MAX_RAD) -> TuningResult:
    """Identify the hull in ``record`` and derive the gains at ``cruise_speed_m_s``.

    Raises
    ------
    TuningError
        When the record has no usable yaw record or fewer than two usable steady speeds.
    """
    segments = find_segments(record, rudder_travel_rad)
    rejected: list[str] = []
    yaw_fits: list[YawFit] = []
    for segment in segments.yaw:
        fit = fit_yaw(record, segment, rudder_travel_rad)
        if fit.r_squared < MIN_YAW_R_SQUARED or fit.gain_per_s <= 0.0:
            rejected.append(f"yaw record at {100 * fit.throttle:.0f} % from t = {record.time_s[segment.start]:.1f} s:"
                            f" fit explains {fit.r_squared:.0%} of the yaw rate (K {fit.gain_per_s:.2f} /s)")
        else:
            yaw_fits.append(fit)
    speed_points: list[SpeedPoint] = []
    for segment in segments.straight:
        point = fit_speed(record, segment)
        where = f"straight run at {100 * point.throttle:.0f} % from t = {record.time_s[segment.start]:.1f} s"
        if point.duration_s < SETTLED_TIME_CONSTANTS * point.time_constant_s:
            rejected.append(f"{where}: {point.duration_s:.1f} s is less than {SETTLED_TIME_CONSTANTS:g} time"
                            f" constants ({point.time_constant_s:.1f} s): not settled")
        elif point.speed_m_s < MIN_SPEED_M_S:
            rejected.append(f"{where}: {point.speed_m_s:.2f} m/s, the boat hardly moves")
        else:
            speed_points.append(point)
    _refuse_unless_enough(segments.holds, yaw_fits, speed_points, rejected)
    gain, time_constant = nomoto_at_speed([f.speed_m_s for f in yaw_fits], [f.gain_per_s for f in yaw_fits],
                                          [f.time_constant_s for f in yaw_fits], cruise_speed_m_s)
    try:
        throttle_map = fit_throttle_map([p.throttle for p in speed_points], [p.speed_m_s for p in speed_points])
    except ValueError as exc:
        raise TuningError(f"throttle map: {exc}") from None
    voltages = [p.battery_voltage_v for p in speed_points if np.isfinite(p.battery_voltage_v)]
    map_voltage = float(np.median(voltages)) if voltages else None
    gains = TunedParameters(heading_gains(gain, time_constant), throttle_map, cruise_speed_m_s, map_voltage)
    return TuningResult(source, tuple(yaw_fits), tuple(speed_points), tuple(rejected), gain, time_constant, gains)


def _refuse_unless_enough(holds: int, yaw_fits: list[YawFit], speed_points: list[SpeedPoint],
                          rejected: list[str]) -> None:
    problems = []
    if holds == 0:
        problems.append("no throttle held steady while armed in MANUAL: is this a tuning run"
                        " ('mavboat tune --connect URL' drives one)?")
    else:
        if not yaw_fits:
            problems.append("no usable yaw record (rudder moved while the throttle was held, for 5 s or more)")
        if len({round(p.throttle, 3) for p in speed_points}) < 2:
            problems.append("fewer than two throttles with a settled straight run (4 s or more, rudder centred)")
    if problems:
        details = "".join(f"\n  not used: {text}" for text in rejected)
        raise TuningError(f"{holds} MANUAL throttle holds found; " + "; ".join(problems) + details)


def default_cruise_speed_m_s() -> float:
    """CRUISE_SPEED's default: the speed the gains are derived for unless told otherwise."""
    return next(float(spec.default) for spec in SPEED_PARAMS if spec.name == "CRUISE_SPEED")


def tune_log(path: Path, cruise_speed_m_s: float | None = None) -> TuningResult:
    """``tune_record`` on the state log that ``path`` names (a run folder, a .statelog, a state dir)."""
    cruise = default_cruise_speed_m_s() if cruise_speed_m_s is None else cruise_speed_m_s
    return tune_record(record_from_log(path), cruise, path)
