"""A run as the analysis sees it: named time series, the legs sailed, and what was missing.

Built from a state log (everything, at the control rate) or from a ``.tlog`` alone (what
its messages carry: a real boat's, another autopilot's, or a SITL run's with the truth
stream). A mavboat SITL run's truth comes from the simulator's log in its folder, put
beside either on the simulation clock that both share. Times are seconds from the first
record; angles rad, speeds m/s, positions deg.
A series that the log cannot give is None; a value missing at one instant is NaN.

From a tlog: the vehicle is the first system whose HEARTBEAT is not a ground station's;
its ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD, NAV_CONTROLLER_OUTPUT (desired heading,
cross-track), HIL_ACTUATOR_CONTROLS or SERVO_OUTPUT_RAW (rudder on servo 1, throttle on
servo 3, 1500 us = centre/stop, 500 us = full), BATTERY_STATUS or SYS_STATUS are read.
Legs come from the mission items in the log (an upload or a download), MISSION_CURRENT,
HOME_POSITION and the modes (AUTO, RTL) while armed; holds at a waypoint cannot be told
apart from sailing there, and there is no speed set point. Truth is HIL_STATE_QUATERNION,
SIM_STATE or SIMSTATE from any system.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from mission.geodesy import GeoPoint
from mavboat.logs.run_folder import RunFiles, find_run_files
from mavboat.logs.state_log import StateLog, read_state_log
from mavboat.logs.tlog_reader import ProgressCallback, iter_tlogs
from mavboat.logs.tlog_rows import (HeartbeatRow, MissionCurrentRow, MissionItemRow, TlogRow, WaypointRadiusRow,
                                    columns, row_of)
from mavboat.logs.truth import TRUTH_MESSAGE_TYPES
from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.pilot import PWM_CENTRE_US, PWM_HALF_RANGE_US

DEFAULT_WP_RADIUS_M = 2.0
"""Acceptance radius assumed from a tlog when neither the item nor a WP_RADIUS parameter gives one."""
_MAX_TLOG_GAP_S = 3.0
"""A tlog value older than this no longer describes the present (a gap in the telemetry)."""
_NAV_COMMANDS_WITH_POSITION = {
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
    mavlink.MAV_CMD_NAV_LOITER_TIME,
}


@dataclass(frozen=True)
class Series:
    """Samples of one quantity: ``values[i]`` at ``time_s[i]`` (increasing), NaN where absent."""

    time_s: np.ndarray
    values: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)

    def finite(self) -> "Series":
        """The samples whose value is a number."""
        keep = np.isfinite(self.values)
        return Series(self.time_s[keep], self.values[keep])


@dataclass(frozen=True)
class Track:
    """Positions over time, degrees."""

    time_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)


@dataclass(frozen=True)
class LegSpan:
    """One leg as sailed: followed from ``start_s`` until ``end_s`` (exclusive).

    ``ended`` is True when the run went on after it (the leg was left: reached, skipped or
    interrupted), False when the log ends on it.
    """

    seq: int
    origin: GeoPoint
    target: GeoPoint
    acceptance_radius_m: float
    start_s: float
    end_s: float
    ended: bool


@dataclass(frozen=True)
class Waypoint:
    """A mission point for the map: its item number, where, and its acceptance radius (m)."""

    seq: int
    position: GeoPoint
    acceptance_radius_m: float


@dataclass(frozen=True)
class RunData:
    """Everything the plots and the figures of merit read from one run."""

    name: str
    source: str
    duration_s: float
    heading_desired: Series | None = None
    heading_estimated: Series | None = None
    heading_true: Series | None = None
    heading_variance: Series | None = None
    roll_estimated: Series | None = None
    pitch_estimated: Series | None = None
    roll_true: Series | None = None
    pitch_true: Series | None = None
    speed_setpoint: Series | None = None
    speed_estimated: Series | None = None
    speed_true: Series | None = None
    cross_track_reported: Series | None = None
    track_estimated: Track | None = None
    track_true: Track | None = None
    rudder: Series | None = None
    throttle: Series | None = None
    steering_terms: dict[str, Series] | None = None
    speed_terms: dict[str, Series] | None = None
    voltage: Series | None = None
    current: Series | None = None
    tracking: tuple[tuple[float, float], ...] = ()
    legs: tuple[LegSpan, ...] = ()
    waypoints: tuple[Waypoint, ...] = ()
    home: GeoPoint | None = None
    problems: tuple[str, ...] = ()

    @property
    def has_truth(self) -> bool:
        """True when the log carries the simulator's ground truth."""
        return self.track_true is not None and len(self.track_true) > 0


def load_run(path: Path, progress: ProgressCallback | None = None) -> RunData:
    """The run that ``path`` names (see ``find_run_files``): its state log if it has one, else its tlog.

    Raises
    ------
    LogNotFoundError
        When there is no log there.
    StateLogError
        When a state log is not readable at all.
    """
    return load_run_files(find_run_files(path), progress)


def load_run_files(files: RunFiles, progress: ProgressCallback | None = None) -> RunData:
    """The run in ``files``: from its state log when it has one, else from its tlog."""
    if files.state_logs:
        return run_from_state_log(read_state_log(files.state_logs), files.name, files.simulator_logs)
    return run_from_tlog(files.tlogs + files.simulator_logs, files.name, progress)


# --------------------------------------------------------------------------------------------- state log
def intervals_from_mask(time_s: np.ndarray, mask: np.ndarray, end_s: float) -> tuple[tuple[float, float], ...]:
    """Half-open intervals [start, end) where ``mask`` holds, each sample lasting until the next one."""
    if len(time_s) == 0:
        return ()
    padded = np.concatenate(([False], mask.astype(bool), [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    following = np.append(time_s, end_s)
    return tuple((float(time_s[start]), float(following[stop])) for start, stop in zip(edges[::2], edges[1::2]))


def _legs_from_rows(time_s: np.ndarray, log: StateLog, end_s: float) -> tuple[LegSpan, ...]:
    names = ("leg_seq", "leg_origin_lat_deg", "leg_origin_lon_deg", "leg_target_lat_deg", "leg_target_lon_deg",
             "leg_radius_m")
    if len(time_s) == 0 or not all(log.has(name) for name in names):
        return ()
    seq = log.rows["leg_seq"].astype(np.int64)
    keys = np.column_stack([seq] + [log.column(name) for name in names[1:5]])
    changed = np.ones(len(keys), dtype=bool)
    changed[1:] = np.any((keys[1:] != keys[:-1]) & ~(np.isnan(keys[1:]) & np.isnan(keys[:-1])), axis=1)
    starts = np.flatnonzero(changed)
    stops = np.append(starts[1:], len(keys))
    radius = log.column("leg_radius_m")
    following = np.append(time_s, end_s)
    return tuple(
        LegSpan(seq=int(seq[start]), origin=GeoPoint(float(keys[start, 1]), float(keys[start, 2])),
                target=GeoPoint(float(keys[start, 3]), float(keys[start, 4])),
                acceptance_radius_m=float(radius[start]), start_s=float(time_s[start]),
                end_s=float(following[stop]), ended=bool(stop < len(keys)))
        for start, stop in zip(starts, stops) if seq[start] >= 0
    )


def _waypoints_from_legs(legs: Sequence[LegSpan]) -> tuple[Waypoint, ...]:
    seen: dict[tuple[int, float, float], Waypoint] = {}
    for leg in legs:
        key = (leg.seq, leg.target.lat_deg, leg.target.lon_deg)
        if leg.seq > 0 and key not in seen:
            seen[key] = Waypoint(leg.seq, leg.target, leg.acceptance_radius_m)
    return tuple(sorted(seen.values(), key=lambda w: w.seq))


def run_from_state_log(log: StateLog, name: str, simulator_logs: Sequence[Path] = ()) -> RunData:
    """A RunData from a state log read back (``read_state_log``); columns it lacks give None.

    The truth comes from the log's own ``truth_*`` columns when it has them (a replay's
    output), else from ``simulator_logs`` (the simulator's HIL_STATE_QUATERNION, whose
    time_usec is on the clock of the state log's time_s).
    """
    if len(log.rows) == 0:
        return RunData(name=name, source="state log", duration_s=0.0, problems=log.problems)
    t0 = float(log.rows["time_s"][0])
    t = log.column("time_s") - t0
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
    end_s = float(t[-1]) + period

    def column(name: str) -> np.ndarray | None:
        return log.column(name) if log.has(name) else None

    def series(values: np.ndarray | None) -> Series | None:
        return None if values is None else Series(t, values)

    def speed(north: np.ndarray | None, east: np.ndarray | None) -> np.ndarray | None:
        return None if north is None or east is None else np.hypot(north, east)

    guidance_heading = column("guid_heading_rad")
    tracking = intervals_from_mask(t, np.isfinite(guidance_heading), end_s) if guidance_heading is not None else ()
    legs = _legs_from_rows(t, log, end_s)
    home = None
    home_lat, home_lon = column("home_lat_deg"), column("home_lon_deg")
    if home_lat is not None and home_lon is not None:
        known = np.flatnonzero(np.isfinite(home_lat))
        home = GeoPoint(float(home_lat[known[-1]]), float(home_lon[known[-1]])) if len(known) else None
    track_estimated = None
    est_lat, est_lon = column("est_lat_deg"), column("est_lon_deg")
    if est_lat is not None and est_lon is not None:
        fixed = np.isfinite(est_lat) & np.isfinite(est_lon)
        if log.has("est_position_ok"):
            fixed &= log.rows["est_position_ok"].astype(bool)
        track_estimated = Track(t[fixed], est_lat[fixed], est_lon[fixed])

    problems = list(log.problems)
    truth = _truth_from_columns(log, t0) or _truth_from_simulator_logs(simulator_logs, t0, problems)

    def terms(prefix: str) -> dict[str, Series] | None:
        found = {term: series(column(f"{prefix}_{term}")) for term in ("p", "i", "d", "ff", "output")}
        return {term: value for term, value in found.items() if value is not None} or None

    return RunData(
        name=name, source="state log", duration_s=end_s,
        heading_desired=series(column("sp_heading_rad")), heading_estimated=series(column("est_yaw_rad")),
        heading_variance=series(column("est_yaw_var_rad2")),
        roll_estimated=series(column("est_roll_rad")), pitch_estimated=series(column("est_pitch_rad")),
        speed_setpoint=series(column("sp_speed_m_s")),
        speed_estimated=series(speed(column("est_vel_north_m_s"), column("est_vel_east_m_s"))),
        cross_track_reported=series(column("guid_cross_track_m")), track_estimated=track_estimated,
        rudder=series(column("out_rudder")), throttle=series(column("out_throttle")),
        steering_terms=terms("steer_pid"), speed_terms=terms("speed_pid"),
        voltage=series(column("batt_voltage_v")), current=series(column("batt_current_a")),
        tracking=tracking, legs=legs, waypoints=_waypoints_from_legs(legs), home=home,
        problems=tuple(problems), **truth,
    )


_TRUTH_FIELDS = ("lat_deg", "lon_deg", "roll_rad", "pitch_rad", "yaw_rad", "vel_north_m_s", "vel_east_m_s")
"""What the RunData truth is made of: ``TruthSample`` fields, and a state log's ``truth_*`` columns."""


def _truth_from_columns(log: StateLog, t0: float) -> dict:
    """heading, roll, pitch, speed and track truth from ``truth_*`` columns, each sample once."""
    if not log.has("truth_time_s"):
        return {}
    truth_time = log.column("truth_time_s")
    finite = np.flatnonzero(np.isfinite(truth_time))
    if not len(finite):
        return {}
    _, first = np.unique(truth_time[finite], return_index=True)
    rows = finite[np.sort(first)]
    t = truth_time[rows] - t0

    return _truth_series({"time_s": t, **{name: log.column(f"truth_{name}")[rows] for name in _TRUTH_FIELDS}})


def _truth_from_simulator_logs(paths: Sequence[Path], t0: float, problems: list[str]) -> dict:
    """heading, roll, pitch, speed and track truth from mavboat simulator logs, on the state log's times."""
    rows: list[TlogRow] = []
    last_usec = -1
    for record in iter_tlogs(paths, ("HIL_STATE_QUATERNION",), problems):
        msg = record.msg
        if msg.time_usec > last_usec:
            last_usec = msg.time_usec
            rows.append(row_of(msg, msg.time_usec * 1e-6 - t0))
    return _truth_series(columns(rows)) if rows else {}


def _truth_series(truth: dict[str, np.ndarray]) -> dict:
    """The RunData truth fields of truth columns: time_s and ``_TRUTH_FIELDS`` (degrees, rad, m/s over ground)."""
    t = truth["time_s"]
    return dict(heading_true=Series(t, truth["yaw_rad"]), roll_true=Series(t, truth["roll_rad"]),
                pitch_true=Series(t, truth["pitch_rad"]),
                speed_true=Series(t, np.hypot(truth["vel_north_m_s"], truth["vel_east_m_s"])),
                track_true=Track(t, truth["lat_deg"], truth["lon_deg"]))


# --------------------------------------------------------------------------------------------- tlog
_TLOG_TYPES = (
    "HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "NAV_CONTROLLER_OUTPUT", "SERVO_OUTPUT_RAW",
    "HIL_ACTUATOR_CONTROLS", "BATTERY_STATUS", "SYS_STATUS", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_CURRENT",
    "HOME_POSITION", "PARAM_VALUE",
) + TRUTH_MESSAGE_TYPES


def _vehicle_source(heartbeats: dict[tuple[int, int], list[HeartbeatRow]]) -> tuple[int, int] | None:
    """The (sysid, compid) whose first HEARTBEAT came earliest among non-ground-station ones."""
    candidates = [(rows[0].time_s, source) for source, rows in heartbeats.items()
                  if rows and rows[0].vehicle_type != mavlink.MAV_TYPE_GCS
                  and rows[0].autopilot != mavlink.MAV_AUTOPILOT_INVALID]
    return min(candidates)[1] if candidates else None


def _step_value(times: np.ndarray, values: np.ndarray, at_s: float) -> float:
    index = int(np.searchsorted(times, at_s, side="right")) - 1
    return float(values[index]) if index >= 0 else math.nan


def run_from_tlog(paths: Sequence[Path], name: str, progress: ProgressCallback | None = None) -> RunData:
    """A RunData from tlogs alone: a run's segments, and the simulator's log beside them (merged in time)."""
    problems: list[str] = []
    by_source: dict[tuple[str, tuple[int, int]], list[TlogRow]] = defaultdict(list)
    truth_rows: dict[str, list[TlogRow]] = defaultdict(list)
    mission: dict[int, MissionItemRow] = {}
    wp_radius = DEFAULT_WP_RADIUS_M
    t0: float | None = None
    last_s = 0.0
    for record in iter_tlogs(paths, _TLOG_TYPES, problems, progress):
        msg = record.msg
        if t0 is None:
            t0 = record.unix_time_s
        t = record.unix_time_s - t0
        last_s = max(last_s, t)
        row = row_of(msg, t)
        if row is None:
            continue
        kind = msg.get_type()
        if kind in TRUTH_MESSAGE_TYPES:
            truth_rows[kind].append(row)
        elif isinstance(row, MissionItemRow):
            mission[row.seq] = row
        elif isinstance(row, WaypointRadiusRow):
            wp_radius = float(row.radius_m)
        else:
            by_source[(kind, (msg.get_srcSystem(), msg.get_srcComponent()))].append(row)
    heartbeats = {source: rows for (kind, source), rows in by_source.items() if kind == "HEARTBEAT"}
    vehicle = _vehicle_source(heartbeats)
    if vehicle is None:
        problems.append("no vehicle HEARTBEAT in the tlog: nothing to analyse")
        return RunData(name=name, source="tlog", duration_s=last_s, problems=tuple(problems))

    def rows_of(kind: str) -> list:
        return by_source.get((kind, vehicle), [])

    def series_of(kind: str, field: str, transform=None) -> Series | None:
        rows = rows_of(kind)
        if not rows:
            return None
        table = columns(rows)
        values = table[field] if transform is None else transform(table[field])
        return Series(table["time_s"], values)

    data: dict = {}
    if rows_of("ATTITUDE"):
        attitude = columns(rows_of("ATTITUDE"))
        t = attitude["time_s"]
        data.update(heading_estimated=Series(t, attitude["yaw_rad"]), roll_estimated=Series(t, attitude["roll_rad"]),
                    pitch_estimated=Series(t, attitude["pitch_rad"]))
    if rows_of("GLOBAL_POSITION_INT"):
        position = columns(rows_of("GLOBAL_POSITION_INT"))
        data["track_estimated"] = Track(position["time_s"], position["lat_deg"], position["lon_deg"])
    data["speed_estimated"] = series_of("VFR_HUD", "ground_speed_m_s")
    if rows_of("NAV_CONTROLLER_OUTPUT"):
        navigation = columns(rows_of("NAV_CONTROLLER_OUTPUT"))
        t = navigation["time_s"]
        data.update(heading_desired=Series(t, np.angle(np.exp(1j * navigation["bearing_rad"]))),
                    cross_track_reported=Series(t, navigation["cross_track_m"]))
    if rows_of("HIL_ACTUATOR_CONTROLS"):
        data["rudder"] = series_of("HIL_ACTUATOR_CONTROLS", "rudder")
        data["throttle"] = series_of("HIL_ACTUATOR_CONTROLS", "throttle")
    elif rows_of("SERVO_OUTPUT_RAW"):
        def to_unit(pwm: np.ndarray) -> np.ndarray:
            return np.where(pwm > 0, (pwm - PWM_CENTRE_US) / PWM_HALF_RANGE_US, np.nan)

        data["rudder"] = series_of("SERVO_OUTPUT_RAW", "rudder_pwm_us", to_unit)
        data["throttle"] = series_of("SERVO_OUTPUT_RAW", "throttle_pwm_us", to_unit)
    battery_kind = "BATTERY_STATUS" if rows_of("BATTERY_STATUS") else "SYS_STATUS"
    data["voltage"] = series_of(battery_kind, "voltage_v")
    data["current"] = series_of(battery_kind, "current_a")
    truth_kind = next((kind for kind in TRUTH_MESSAGE_TYPES if truth_rows.get(kind)), None)
    if truth_kind is not None:  # one kind only: mavboat's simulator sends two messages per truth sample
        data.update(_truth_series(columns(truth_rows[truth_kind])))

    homes = rows_of("HOME_POSITION")
    home = GeoPoint(homes[-1].lat_deg, homes[-1].lon_deg) if homes else None
    if home is None and 0 in mission and (mission[0].lat_deg or mission[0].lon_deg):
        home = GeoPoint(mission[0].lat_deg, mission[0].lon_deg)
    legs = _legs_from_tlog(heartbeats[vehicle], rows_of("MISSION_CURRENT"), mission, home,
                           data.get("track_estimated"), wp_radius, last_s)
    waypoints = tuple(
        Waypoint(seq, GeoPoint(item.lat_deg, item.lon_deg), _radius_m(item, wp_radius))
        for seq, item in sorted(mission.items()) if seq > 0 and item.command in _NAV_COMMANDS_WITH_POSITION
    )
    return RunData(name=name, source="tlog", duration_s=last_s, tracking=tuple((l.start_s, l.end_s) for l in legs),
                   legs=legs, waypoints=waypoints, home=home, problems=tuple(problems),
                   **{k: v for k, v in data.items() if v is not None})


def _radius_m(item: MissionItemRow, wp_radius_m: float) -> float:
    """The item's acceptance radius, or ``wp_radius_m`` when it gives none."""
    return item.acceptance_radius_m if item.acceptance_radius_m > 0 else wp_radius_m


def _legs_from_tlog(heartbeats: list[HeartbeatRow], currents: list[MissionCurrentRow],
                    mission: dict[int, MissionItemRow], home: GeoPoint | None, track: Track | None,
                    wp_radius_m: float, end_s: float) -> tuple[LegSpan, ...]:
    """Legs from the modes (AUTO, RTL while armed), MISSION_CURRENT and the mission items."""
    hb_t = np.array([row.time_s for row in heartbeats])
    hb_mode = np.array([row.custom_mode for row in heartbeats])
    hb_armed = np.array([int(row.base_mode) & mavlink.MAV_MODE_FLAG_SAFETY_ARMED != 0 for row in heartbeats])
    cur_t = np.array([row.time_s for row in currents]) if currents else np.empty(0)
    cur_seq = np.array([row.seq for row in currents]) if currents else np.empty(0)
    instants = sorted(set(hb_t.tolist()) | set(cur_t.tolist()))

    def target_at(at_s: float) -> tuple[int, GeoPoint, float] | None:
        index = int(np.searchsorted(hb_t, at_s, side="right")) - 1
        if index < 0 or not hb_armed[index]:
            return None
        mode = int(hb_mode[index])
        if mode == ModeNumber.RTL:
            return (0, home, wp_radius_m) if home is not None else None
        if mode != ModeNumber.AUTO:
            return None
        seq = _step_value(cur_t, cur_seq, at_s)
        item = mission.get(int(seq)) if math.isfinite(seq) else None
        if item is None:
            return None
        if item.command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return (int(seq), home, wp_radius_m) if home is not None else None
        if item.command not in _NAV_COMMANDS_WITH_POSITION:
            return None
        return int(seq), GeoPoint(item.lat_deg, item.lon_deg), _radius_m(item, wp_radius_m)

    spans: list[list] = []  # [target, start, follows another leg, end]
    current = None
    for at_s in instants:
        target = target_at(at_s)
        if target == current:
            continue
        if current is not None:
            spans[-1][3] = at_s
        if target is not None:
            spans.append([target, at_s, current is not None, end_s])
        current = target
    legs: list[LegSpan] = []
    for target, start_s, follows, stop_s in spans:
        seq, point, radius = target
        origin = point
        if follows and legs and legs[-1].end_s == start_s:
            origin = legs[-1].target
        elif track is not None and len(track):
            lat = _step_value(track.time_s, track.lat_deg, start_s)
            lon = _step_value(track.time_s, track.lon_deg, start_s)
            if math.isfinite(lat) and math.isfinite(lon):
                origin = GeoPoint(lat, lon)
        legs.append(LegSpan(seq, origin, point, float(radius), float(start_s), float(stop_s), stop_s < end_s))
    return tuple(legs)
