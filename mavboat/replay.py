"""``mavboat replay``: a recorded run's sensor data through the estimators again.

The simulator's log of a SITL run holds every HIL_SENSOR and HIL_GPS the vehicle received, and
the truth (read beside the run's tlog, on the same clock: ``mavboat.logs.run_folder``); a tlog of
another autopilot holds SCALED_IMU or RAW_IMU (ArduPilot fills RAW_IMU in mG, mrad/s and
mGauss, as SCALED_IMU) and GPS_RAW_INT, usually at a few hertz. They are fed, in the order
they were received, to the vehicle's own ``StateEstimator`` with the parameters the log
reports (PARAM_VALUE), then the overrides asked for, on the date the run was recorded (for
the World Magnetic Model). The result is a state log of the replayed estimates with the
truth of the run beside them, and a comparison with what the boat estimated at the time:
a changed filter is judged on old runs by the same figures of merit.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Iterable

import numpy as np

from mavboat.algorithms import build_estimator
from mavboat.estimation import MILLIGAUSS_TO_TESLA, StateEstimator
from mavboat.hal.sitl import gps_from_hil, imu_from_hil
from mavboat.logs.run_data import RunData, Series, load_run_files, run_from_state_log
from mavboat.logs.run_folder import RunFiles, find_run_files
from mavboat.logs.state_columns import ATTITUDE_COLUMNS, F4, F8, GPS_COLUMNS, NAV_COLUMNS, TIME_COLUMNS
from mavboat.logs.state_log import ColumnSpec, StateLogWriter, read_state_log
from mavboat.logs.tlog_reader import ProgressCallback, iter_tlog, iter_tlogs
from mavboat.logs.truth import TruthSample, truth_from_hil_state
from mavboat.metrics import Metrics, compute_metrics, max_abs, resample, rms, wrap_angle_rad
from mavboat.params import ParamRegistry
from mavboat.state import GpsFix, ImuSample

logger = logging.getLogger(__name__)

GRAVITY_M_S2 = 9.80665
_IMU_TYPES = ("HIL_SENSOR", "SCALED_IMU", "SCALED_IMU2", "RAW_IMU")
_GPS_TYPES = ("HIL_GPS", "GPS_RAW_INT")
_READ_TYPES = _IMU_TYPES + _GPS_TYPES + ("HIL_STATE_QUATERNION", "ATTITUDE")
TRUTH_COLUMNS = (
    ColumnSpec("truth_time_s", F8, "s", "time of the newest truth sample (NaN when the log has none)"),
    ColumnSpec("truth_lat_deg", F8, "deg", "true latitude"),
    ColumnSpec("truth_lon_deg", F8, "deg", "true longitude"),
    ColumnSpec("truth_roll_rad", F4, "rad", "true roll"),
    ColumnSpec("truth_pitch_rad", F4, "rad", "true pitch"),
    ColumnSpec("truth_yaw_rad", F4, "rad", "true heading"),
    ColumnSpec("truth_vel_north_m_s", F4, "m/s", "true velocity over ground, north"),
    ColumnSpec("truth_vel_east_m_s", F4, "m/s", "true velocity over ground, east"),
    ColumnSpec("truth_yaw_rate_rad_s", F4, "rad/s", "true body z rate"),
    ColumnSpec("truth_water_speed_m_s", F4, "m/s", "true speed through the water"),
)
"""The simulator's truth beside each replayed estimate."""
REPLAY_COLUMNS = (TIME_COLUMNS[0],) + NAV_COLUMNS + ATTITUDE_COLUMNS + GPS_COLUMNS + TRUTH_COLUMNS
"""What a replay writes: time, the estimate, the GPS and the truth (a subset of the state log's)."""
_NO_TRUTH = (math.nan,) * len(TRUTH_COLUMNS)


class ReplayError(ValueError):
    """A log that cannot be replayed; the message says what it lacks."""


@dataclass(frozen=True)
class ReplayResult:
    """What a replay did and found.

    ``replayed`` and ``recorded`` are the run as re-estimated and as the boat estimated it;
    ``difference_rms_rad``/``difference_max_rad`` compare their headings at the recorded instants.
    """

    sensor_source: str
    imu_samples: int
    gps_fixes: int
    parameters: dict[str, float]
    output: Path
    replayed: RunData
    recorded: RunData
    replayed_metrics: Metrics
    recorded_metrics: Metrics
    difference_rms_rad: float
    difference_max_rad: float
    problems: tuple[str, ...]


def imu_from_scaled(msg, time_s: float) -> ImuSample:
    """SCALED_IMU / SCALED_IMU2 / ArduPilot's RAW_IMU (mG, mrad/s, mGauss) as an ImuSample in SI."""
    accel_scale = GRAVITY_M_S2 / 1000.0
    return ImuSample(
        time_s=time_s,
        accel_m_s2=(msg.xacc * accel_scale, msg.yacc * accel_scale, msg.zacc * accel_scale),
        gyro_rad_s=(msg.xgyro * 1e-3, msg.ygyro * 1e-3, msg.zgyro * 1e-3),
        mag_t=(msg.xmag * MILLIGAUSS_TO_TESLA, msg.ymag * MILLIGAUSS_TO_TESLA, msg.zmag * MILLIGAUSS_TO_TESLA),
    )


def gps_from_raw(msg, time_s: float) -> GpsFix:
    """GPS_RAW_INT (degE7, mm, cm/s, cdeg) as a GpsFix; the velocity from speed and course."""
    speed = msg.vel * 0.01 if msg.vel != 65535 else 0.0
    course = math.radians(msg.cog * 0.01) if msg.cog != 65535 else 0.0
    return GpsFix(
        time_s=time_s, lat_deg=msg.lat / 1e7, lon_deg=msg.lon / 1e7, alt_m=msg.alt * 1e-3,
        vel_ned_m_s=(speed * math.cos(course), speed * math.sin(course), 0.0), fix_type=msg.fix_type,
        satellites=msg.satellites_visible, eph_m=msg.eph * 0.01 if msg.eph != 65535 else math.inf,
        epv_m=msg.epv * 0.01 if msg.epv != 65535 else math.inf,
    )


def _parameters(overrides: dict[str, float], logged: dict[str, float], problems: list[str]) -> ParamRegistry:
    from mavboat.parameters import declared_params

    params = declared_params()
    known = {name: value for name, value in logged.items() if name in params}
    problems.extend(f"logged parameter refused: {p}" for p in params.set_many(known))
    unknown = [name for name in overrides if name not in params]
    if unknown:
        raise ReplayError(f"--param: unknown parameter {unknown[0]}")
    refused = params.set_many(overrides)
    if refused:
        raise ReplayError(f"--param: {refused[0]}")
    return params


def _logged_parameters(tlogs: Iterable[Path]) -> dict[str, float]:
    values: dict[str, float] = {}
    for path in tlogs:
        for record in iter_tlog(path, ("PARAM_VALUE",)):
            values[record.msg.param_id.rstrip("\0")] = float(record.msg.param_value)
    return values


def _row(time_s: float, estimator: StateEstimator, gps: GpsFix | None, truth: TruthSample | None) -> tuple:
    nav = estimator.nav_state(time_s)
    attitude = estimator.attitude
    bias, variance = attitude.gyro_bias_rad_s, attitude.angle_variances_rad2
    row = (time_s, nav.lat_deg, nav.lon_deg, nav.vel_ned_m_s[0], nav.vel_ned_m_s[1], nav.roll_rad, nav.pitch_rad,
           nav.yaw_rad, *nav.rates_rad_s, int(nav.attitude_ok), int(nav.position_ok),
           *(float(b) for b in bias), *(float(v) for v in variance), int(attitude.mag_accepted))
    row += (0, 0, math.nan, math.nan) if gps is None else (
        gps.fix_type, min(gps.satellites, 255), gps.eph_m, time_s - gps.time_s)
    row += _NO_TRUTH if truth is None else (
        truth.time_s, truth.lat_deg, truth.lon_deg, truth.roll_rad, truth.pitch_rad, truth.yaw_rad,
        truth.vel_north_m_s, truth.vel_east_m_s, truth.yaw_rate_rad_s, truth.water_speed_m_s)
    return row


def replay_run(files: RunFiles, output: Path, overrides: dict[str, float] | None = None,
               progress: ProgressCallback | None = None) -> ReplayResult:
    """Replay the sensor data of ``files``' tlog into a state log in ``output`` and compare.

    Raises
    ------
    ReplayError
        When there is no tlog, no IMU data in it, or an override is refused.
    """
    logs = files.tlogs + files.simulator_logs
    if not logs:
        raise ReplayError(f"{files.folder}: replay needs the run's .tlog (the state log has no raw sensor data)")
    problems: list[str] = []
    params = _parameters(overrides or {}, _logged_parameters(files.tlogs), problems)
    output.mkdir(parents=True, exist_ok=True)
    writer: StateLogWriter | None = None
    estimator: StateEstimator | None = None
    source: str | None = None
    first_unix_s: float | None = None
    last_imu_usec = -1
    gps: GpsFix | None = None
    truth: TruthSample | None = None
    imu_count = gps_count = 0
    attitude_rows: list[tuple[float, float, float]] = []  # (vehicle time, log time, yaw) of ATTITUDE
    try:
        for record in iter_tlogs(logs, _READ_TYPES, problems, progress):
                msg = record.msg
                kind = msg.get_type()
                if first_unix_s is None:
                    first_unix_s = record.unix_time_s
                    estimator = build_estimator(params, date=datetime.fromtimestamp(first_unix_s, timezone.utc))
                log_time_s = record.unix_time_s - first_unix_s
                if kind == "HIL_STATE_QUATERNION":
                    truth = truth_from_hil_state(msg)
                elif kind == "ATTITUDE":
                    attitude_rows.append((msg.time_boot_ms * 1e-3, log_time_s, msg.yaw))
                elif kind in _GPS_TYPES:
                    if source == "HIL_SENSOR" and kind != "HIL_GPS":
                        continue
                    gps = gps_from_hil(msg) if kind == "HIL_GPS" else gps_from_raw(msg, log_time_s)
                    estimator.on_gps(gps)
                    gps_count += 1
                elif kind in _IMU_TYPES:
                    if source is None:
                        source = kind
                    if kind != source:
                        continue
                    if kind == "HIL_SENSOR":
                        if msg.time_usec <= last_imu_usec:
                            continue  # a lockstep frame sent again: the vehicle ignored it too
                        last_imu_usec = msg.time_usec
                        sample = imu_from_hil(msg)
                    else:
                        sample = imu_from_scaled(msg, log_time_s)
                    estimator.on_imu(sample)
                    imu_count += 1
                    if writer is None:
                        writer = StateLogWriter(output, REPLAY_COLUMNS, {
                            "replay_of": str(files.folder), "sensor_source": source,
                            "parameters": {k: v for k, v in (overrides or {}).items()}})
                    writer.append(_row(sample.time_s, estimator, gps, truth))
    finally:
        if writer is not None:
            writer.close()
    if writer is None:
        raise ReplayError(f"{files.name}: no IMU data in the tlog (looked for {', '.join(_IMU_TYPES)})")
    replayed_log = read_state_log(writer.path)
    replayed = run_from_state_log(replayed_log, f"{files.name} (replayed)")
    recorded = load_run_files(files)
    replayed_heading = Series(replayed_log.column("time_s"), replayed_log.column("est_yaw_rad"))
    recorded_heading = _recorded_heading(files, source, attitude_rows)
    difference = wrap_angle_rad(resample(replayed_heading, recorded_heading.time_s, angular=True)
                                - recorded_heading.values)
    return ReplayResult(
        sensor_source=source, imu_samples=imu_count, gps_fixes=gps_count, parameters=dict(overrides or {}),
        output=writer.path, replayed=replayed, recorded=recorded,
        replayed_metrics=compute_metrics(replayed), recorded_metrics=compute_metrics(recorded),
        difference_rms_rad=rms(difference), difference_max_rad=max_abs(difference), problems=tuple(problems),
    )


def _recorded_heading(files: RunFiles, source: str, attitude_rows: list[tuple[float, float, float]]) -> Series:
    """The heading the boat estimated at the time, on the replay's clock.

    HIL_SENSOR replays run on vehicle time: the state log's rows (50 Hz) when there is one,
    else ATTITUDE's time_boot_ms. Other sources run on the log's clock, as ATTITUDE is logged.
    """
    if source == "HIL_SENSOR" and files.state_logs:
        log = read_state_log(files.state_logs)
        return Series(log.column("time_s"), log.column("est_yaw_rad")).finite()
    rows = np.array(attitude_rows, dtype=np.float64).reshape(-1, 3)
    time_s = rows[:, 0] if source == "HIL_SENSOR" else rows[:, 1]
    order = np.argsort(time_s, kind="stable")
    return Series(time_s[order], rows[order, 2])


def replay_log(path: Path, output: Path | None = None, overrides: dict[str, float] | None = None,
               progress: ProgressCallback | None = None) -> ReplayResult:
    """``mavboat replay LOG [-o DIR]``: the run ``path`` names, replayed into DIR (default ``<run>/replay``)."""
    files = find_run_files(path)
    return replay_run(files, output if output is not None else files.folder / "replay", overrides, progress)


def replay_report(result: ReplayResult) -> str:
    """The replay's findings as text: the estimator figures of merit, replayed against recorded."""

    def degrees(value_rad: float) -> str:
        if not math.isfinite(value_rad):
            return "n/a"
        value = math.degrees(value_rad)
        return f"{value:.3f} deg" if value == 0.0 or abs(value) >= 1e-3 else f"{value:.1e} deg"

    def metres(value_m: float) -> str:
        return f"{value_m:.2f} m" if math.isfinite(value_m) else "n/a"

    new, old = result.replayed_metrics, result.recorded_metrics
    overrides = ", ".join(f"{k}={v:g}" for k, v in result.parameters.items()) or "none"
    rows = [
        ("heading estimate error RMS vs truth", degrees(new.heading_estimate_error_rms_rad),
         degrees(old.heading_estimate_error_rms_rad)),
        ("heading estimate error max vs truth", degrees(new.heading_estimate_error_max_rad),
         degrees(old.heading_estimate_error_max_rad)),
        ("position estimate error RMS vs truth", metres(new.position_estimate_error_rms_m),
         metres(old.position_estimate_error_rms_m)),
    ]
    lines = [
        f"replay of {result.recorded.name}: {result.imu_samples} IMU samples ({result.sensor_source}), "
        f"{result.gps_fixes} GPS fixes; parameter overrides: {overrides}",
        "",
        f"  {'':38}  {'replayed':>14}  {'recorded':>14}",
    ]
    lines += [f"  {label:38}  {new_value:>14}  {old_value:>14}" for label, new_value, old_value in rows]
    lines += [
        "",
        f"  replayed - recorded heading: RMS {degrees(result.difference_rms_rad)}, "
        f"max {degrees(result.difference_max_rad)}",
        f"  replayed estimates: {result.output} (mavboat plot {result.output.parent} draws them)",
    ]
    if result.problems:
        lines += ["", "problems:"] + [f"  {p}" for p in result.problems]
    return "\n".join(lines) + "\n"


def parse_param_override(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` of ``--param``; ReplayError when malformed."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise ReplayError(f"--param {text!r}: expected NAME=VALUE")
    try:
        number = float(value)
    except ValueError:
        raise ReplayError(f"--param {text!r}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise ReplayError(f"--param {text!r}: the value must be finite")
    return name.strip().upper(), number
