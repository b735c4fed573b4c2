"""The figures of merit of a run, computed in one place so a number means the same everywhere.

``compute_metrics(run)`` takes a ``RunData`` (``mavboat.logs.run_data.load_run`` reads one
from a log); the pure functions below it take plain arrays, for benchmarks that have
their own. Definitions (SI units; conversions to degrees, percent and Wh only in
``metric_lines``):

- Tracking: the instants when the boat followed a leg (guidance active; from a tlog, a
  leg in AUTO or RTL, holds included). Heading, speed and cross-track figures use these.
- Position: the simulator's truth when the log has it, else the vehicle's estimate.
- Cross-track error: signed distance of the position from the leg's line origin -> target,
  positive to the right (starboard) of the direction of travel, on the north/east plane
  tangent at the origin (as the navigator computes it). RMS and largest absolute value.
- Heading error: desired minus estimated heading, wrapped to (-pi, pi] (what the heading
  controller sees); the true heading error uses the true heading instead.
- Speed error: speed set point minus estimated speed over ground; its mean, RMS, and the
  RMS as a fraction of the mean set point (the seed's "about 5 percent").
- Estimator error: estimated minus true heading (wrapped) and horizontal distance between
  estimated and true position, over the whole run; the estimate is interpolated linearly
  to the truth's instants (angles, longitude included, the short way round).
- Waypoint visit: each leg the run left before it ended; its closest approach is the
  smallest distance between the position and the leg's target while on the leg; a miss is
  a closest approach outside the acceptance radius (whatever ended the leg).
- Energy: the integral of battery voltage times current over the run, each reading held
  until the next; distance sailed is the length of the position track.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mission.geodesy import GeoPoint, meridian_radius_m, prime_vertical_radius_m
from mavboat.logs.run_data import LegSpan, RunData, Series, Track

_MAX_GAP_S = 1.0
"""Samples further apart than this are not interpolated between."""
_JOULES_PER_WH = 3600.0
_SECONDS_PER_HOUR = 3600.0


def wrap_angle_rad(angle_rad: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi] rad."""
    wrapped = np.remainder(np.asarray(angle_rad, dtype=np.float64) + math.pi, 2.0 * math.pi) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def rms(values: np.ndarray) -> float:
    """Root mean square of the finite values (NaN when there are none)."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    return float(np.sqrt(np.mean(finite * finite))) if len(finite) else math.nan


def max_abs(values: np.ndarray) -> float:
    """Largest absolute finite value (NaN when there are none)."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    return float(np.max(np.abs(finite))) if len(finite) else math.nan


def north_east_m(lat_deg: np.ndarray, lon_deg: np.ndarray, origin: GeoPoint) -> tuple[np.ndarray, np.ndarray]:
    """North and east metres of positions from ``origin``, on the WGS-84 plane tangent there.

    north = dlat M(lat0), east = dlon N(lat0) cos(lat0), with M and N the radii of curvature
    (``mission.geodesy.LocalFrame``, vectorised); longitude differences wrapped to (-180, 180].
    """
    lat0 = math.radians(origin.lat_deg)
    dlat = np.radians(np.asarray(lat_deg, dtype=np.float64) - origin.lat_deg)
    dlon = np.radians(np.remainder(np.asarray(lon_deg, dtype=np.float64) - origin.lon_deg + 180.0, 360.0) - 180.0)
    return dlat * meridian_radius_m(lat0), dlon * prime_vertical_radius_m(lat0) * math.cos(lat0)


def cross_track_m(lat_deg: np.ndarray, lon_deg: np.ndarray, origin: GeoPoint, target: GeoPoint) -> np.ndarray:
    """Signed distance (m) of positions from the line origin -> target, positive to its right.

    With the track angle psi = atan2(east_target, north_target) in the plane at the origin,
    cross-track = -north sin(psi) + east cos(psi). NaN for a leg of zero length.
    """
    target_north, target_east = north_east_m(np.array([target.lat_deg]), np.array([target.lon_deg]), origin)
    length = math.hypot(float(target_north[0]), float(target_east[0]))
    north, east = north_east_m(lat_deg, lon_deg, origin)
    if length < 1e-6:
        return np.full(len(north), math.nan)
    return (-north * float(target_east[0]) + east * float(target_north[0])) / length


def distance_to_m(lat_deg: np.ndarray, lon_deg: np.ndarray, point: GeoPoint) -> np.ndarray:
    """Distances (m) of positions from ``point`` on the plane tangent at the point."""
    north, east = north_east_m(lat_deg, lon_deg, point)
    return np.hypot(north, east)


def path_length_m(lat_deg: np.ndarray, lon_deg: np.ndarray) -> float:
    """Length (m) of the polyline through the finite positions, in the plane at the first of them."""
    keep = np.isfinite(lat_deg) & np.isfinite(lon_deg)
    lat, lon = np.asarray(lat_deg)[keep], np.asarray(lon_deg)[keep]
    if len(lat) < 2:
        return 0.0
    north, east = north_east_m(lat, lon, GeoPoint(float(lat[0]), float(lon[0])))
    return float(np.sum(np.hypot(np.diff(north), np.diff(east))))


def energy_j(time_s: np.ndarray, voltage_v: np.ndarray, current_a: np.ndarray) -> float:
    """Energy drawn (J): sum of V I over each interval, the reading at its start held until the next.

    Readings with a NaN voltage or current contribute nothing.
    """
    power = np.asarray(voltage_v, dtype=np.float64) * np.asarray(current_a, dtype=np.float64)
    if len(power) < 2:
        return 0.0
    held = power[:-1]
    durations = np.diff(np.asarray(time_s, dtype=np.float64))
    usable = np.isfinite(held)
    return float(np.sum(held[usable] * durations[usable]))


def charge_mah(time_s: np.ndarray, current_a: np.ndarray) -> float:
    """Charge drawn (mAh): the current integrated as ``energy_j`` integrates power."""
    return energy_j(time_s, np.ones(len(current_a)), current_a) * 1000.0 / _SECONDS_PER_HOUR


def in_intervals(time_s: np.ndarray, intervals: Sequence[tuple[float, float]]) -> np.ndarray:
    """Mask of the instants inside any half-open interval [start, end)."""
    mask = np.zeros(len(time_s), dtype=bool)
    for start, end in intervals:
        mask |= (time_s >= start) & (time_s < end)
    return mask


def resample(series: Series, time_s: np.ndarray, angular: bool = False, hold: bool = False,
             max_gap_s: float = _MAX_GAP_S) -> np.ndarray:
    """``series`` at the instants ``time_s``: linear interpolation (angles on the unwrapped
    circle, then wrapped), or with ``hold`` the latest sample at or before each instant.
    NaN outside the series, across gaps longer than ``max_gap_s``, and next to NaN samples.
    """
    source = series.finite()
    out = np.full(len(time_s), math.nan)
    if len(source) == 0:
        return out
    t, v = source.time_s, source.values
    after = np.searchsorted(t, time_s, side="right")
    before = after - 1
    valid = before >= 0
    if hold:
        age = np.where(valid, time_s - t[np.clip(before, 0, None)], np.inf)
        ok = valid & (age <= max_gap_s)
        out[ok] = v[before[ok]]
        return out
    unwrapped = np.unwrap(v) if angular else v
    nxt = np.clip(after, 0, len(t) - 1)
    prv = np.clip(before, 0, len(t) - 1)
    exact = valid & (t[prv] == time_s)
    inside = valid & (after < len(t)) & (t[nxt] - t[prv] <= max_gap_s)
    ok = inside | exact
    values = np.interp(time_s, t, unwrapped)
    out[ok] = values[ok]
    return wrap_angle_rad(out) if angular else out


def resample_track(track: Track, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude of ``track`` at the instants ``time_s``, as ``resample`` gives them;
    longitude on the circle, so that a track across the 180th meridian stays on it."""
    lat = resample(Series(track.time_s, track.lat_deg), time_s)
    lon = np.degrees(resample(Series(track.time_s, np.radians(track.lon_deg)), time_s, angular=True))
    return lat, lon


@dataclass(frozen=True)
class WaypointVisit:
    """One leg left behind: its target and how close the boat came (m)."""

    seq: int
    target: GeoPoint
    acceptance_radius_m: float
    closest_m: float
    closest_time_s: float

    @property
    def missed(self) -> bool:
        """True when the boat never came inside the acceptance radius."""
        return not self.closest_m <= self.acceptance_radius_m


@dataclass(frozen=True)
class Metrics:
    """Figures of merit of one run (SI units; NaN where the log cannot give one)."""

    position_source: str
    duration_s: float
    tracking_time_s: float
    cross_track_rms_m: float
    cross_track_max_m: float
    heading_error_rms_rad: float
    heading_error_max_rad: float
    true_heading_error_rms_rad: float
    speed_error_mean_m_s: float
    speed_error_rms_m_s: float
    speed_error_rms_fraction: float
    heading_estimate_error_rms_rad: float
    heading_estimate_error_max_rad: float
    position_estimate_error_rms_m: float
    waypoint_visits: tuple[WaypointVisit, ...]
    distance_m: float
    energy_j: float
    charge_mah: float

    @property
    def waypoint_misses(self) -> int:
        """How many visits missed their acceptance circle."""
        return sum(1 for visit in self.waypoint_visits if visit.missed)

    @property
    def energy_wh(self) -> float:
        """Energy drawn, Wh."""
        return self.energy_j / _JOULES_PER_WH

    @property
    def energy_per_km_wh(self) -> float:
        """Energy per kilometre sailed, Wh/km (NaN when the boat did not move)."""
        return self.energy_wh / (self.distance_m / 1000.0) if self.distance_m > 1.0 else math.nan


def _position_track(run: RunData) -> tuple[Track | None, str]:
    if run.has_truth:
        return run.track_true, "truth"
    if run.track_estimated is not None and len(run.track_estimated):
        return run.track_estimated, "estimate"
    return None, "none"


def leg_cross_track_m(track: Track, legs: Sequence[LegSpan], mask: np.ndarray) -> np.ndarray:
    """Cross-track error of each track sample against the leg being sailed (NaN off the legs or the mask)."""
    out = np.full(len(track), math.nan)
    for leg in legs:
        on_leg = mask & (track.time_s >= leg.start_s) & (track.time_s < leg.end_s)
        if np.any(on_leg):
            out[on_leg] = cross_track_m(track.lat_deg[on_leg], track.lon_deg[on_leg], leg.origin, leg.target)
    return out


def waypoint_visits(track: Track, legs: Sequence[LegSpan]) -> tuple[WaypointVisit, ...]:
    """A visit for each leg left before the run ended, with its closest approach."""
    visits = []
    for leg in legs:
        if not leg.ended:
            continue
        on_leg = (track.time_s >= leg.start_s) & (track.time_s < leg.end_s)
        if not np.any(on_leg):
            continue
        distances = distance_to_m(track.lat_deg[on_leg], track.lon_deg[on_leg], leg.target)
        if not np.any(np.isfinite(distances)):
            continue
        nearest = int(np.nanargmin(distances))
        visits.append(WaypointVisit(leg.seq, leg.target, leg.acceptance_radius_m, float(distances[nearest]),
                                    float(track.time_s[on_leg][nearest])))
    return tuple(visits)


def compute_metrics(run: RunData) -> Metrics:
    """Every figure of merit of ``run`` (see the module notes for the definitions)."""
    nan = math.nan
    track, source = _position_track(run)
    tracking_time_s = float(sum(end - start for start, end in run.tracking))

    cross_track = np.empty(0)
    visits: tuple[WaypointVisit, ...] = ()
    distance = 0.0
    if track is not None:
        cross_track = leg_cross_track_m(track, run.legs, in_intervals(track.time_s, run.tracking))
        visits = waypoint_visits(track, run.legs)
        distance = path_length_m(track.lat_deg, track.lon_deg)
    if not np.any(np.isfinite(cross_track)) and run.cross_track_reported is not None:
        reported = run.cross_track_reported
        cross_track = np.where(in_intervals(reported.time_s, run.tracking), reported.values, nan)
        source = f"{source}; cross-track as reported by the vehicle"

    heading_error = true_heading_error = speed_error = np.empty(0)
    speed_fraction = nan
    if run.heading_desired is not None:
        desired = run.heading_desired
        on = in_intervals(desired.time_s, run.tracking)
        if run.heading_estimated is not None:
            estimated = resample(run.heading_estimated, desired.time_s, angular=True)
            heading_error = wrap_angle_rad(desired.values - estimated)[on]
        if run.heading_true is not None:
            true_at = resample(run.heading_true, desired.time_s, angular=True)
            true_heading_error = wrap_angle_rad(desired.values - true_at)[on]
    if run.speed_setpoint is not None and run.speed_estimated is not None:
        setpoint = run.speed_setpoint
        on = in_intervals(setpoint.time_s, run.tracking) & np.isfinite(setpoint.values)
        speed_error = (setpoint.values - resample(run.speed_estimated, setpoint.time_s))[on]
        mean_setpoint = float(np.mean(setpoint.values[on])) if np.any(on) else nan
        speed_fraction = rms(speed_error) / mean_setpoint if mean_setpoint > 0 else nan

    heading_estimate_error = position_error = np.empty(0)
    if run.has_truth:
        truth_t = run.track_true.time_s
        if run.heading_estimated is not None and run.heading_true is not None:
            heading_estimate_error = wrap_angle_rad(
                resample(run.heading_estimated, run.heading_true.time_s, angular=True) - run.heading_true.values)
        if run.track_estimated is not None and len(run.track_estimated):
            lat, lon = resample_track(run.track_estimated, truth_t)
            north, east = north_east_m(lat, lon, GeoPoint(float(run.track_true.lat_deg[0]),
                                                          float(run.track_true.lon_deg[0])))
            true_north, true_east = north_east_m(run.track_true.lat_deg, run.track_true.lon_deg,
                                                 GeoPoint(float(run.track_true.lat_deg[0]),
                                                          float(run.track_true.lon_deg[0])))
            position_error = np.hypot(north - true_north, east - true_east)

    energy = charge = 0.0
    if run.voltage is not None and run.current is not None:
        current = resample(run.current, run.voltage.time_s, hold=True)
        energy = energy_j(run.voltage.time_s, run.voltage.values, current)
        charge = charge_mah(run.current.time_s, run.current.values)

    speed_error_finite = speed_error[np.isfinite(speed_error)]
    return Metrics(
        position_source=source, duration_s=run.duration_s, tracking_time_s=tracking_time_s,
        cross_track_rms_m=rms(cross_track), cross_track_max_m=max_abs(cross_track),
        heading_error_rms_rad=rms(heading_error), heading_error_max_rad=max_abs(heading_error),
        true_heading_error_rms_rad=rms(true_heading_error),
        speed_error_mean_m_s=float(np.mean(speed_error_finite)) if len(speed_error_finite) else nan,
        speed_error_rms_m_s=rms(speed_error), speed_error_rms_fraction=speed_fraction,
        heading_estimate_error_rms_rad=rms(heading_estimate_error),
        heading_estimate_error_max_rad=max_abs(heading_estimate_error),
        position_estimate_error_rms_m=rms(position_error),
        waypoint_visits=visits, distance_m=distance, energy_j=energy, charge_mah=charge,
    )


def metric_lines(metrics: Metrics) -> list[tuple[str, str]]:
    """(label, value) pairs for a summary, in display units (degrees, percent, Wh)."""

    def number(value: float, unit: str, digits: int = 2) -> str:
        return "n/a" if not math.isfinite(value) else f"{value:.{digits}f} {unit}".rstrip()

    def degrees(value_rad: float) -> str:
        return number(math.degrees(value_rad), "deg") if math.isfinite(value_rad) else "n/a"

    visits = metrics.waypoint_visits
    closest = [v.closest_m for v in visits]
    lines = [
        ("position from", metrics.position_source),
        ("duration", number(metrics.duration_s, "s", 1)),
        ("time following legs", number(metrics.tracking_time_s, "s", 1)),
        ("cross-track error RMS", number(metrics.cross_track_rms_m, "m")),
        ("cross-track error max", number(metrics.cross_track_max_m, "m")),
        ("heading error RMS (desired - estimated)", degrees(metrics.heading_error_rms_rad)),
        ("heading error max", degrees(metrics.heading_error_max_rad)),
        ("heading error RMS (desired - true)", degrees(metrics.true_heading_error_rms_rad)),
        ("speed error mean (set point - estimate)", number(metrics.speed_error_mean_m_s, "m/s", 3)),
        ("speed error RMS", number(metrics.speed_error_rms_m_s, "m/s", 3)),
        ("speed error RMS / mean set point", number(100.0 * metrics.speed_error_rms_fraction, "%", 1)),
        ("heading estimate error RMS (vs truth)", degrees(metrics.heading_estimate_error_rms_rad)),
        ("heading estimate error max", degrees(metrics.heading_estimate_error_max_rad)),
        ("position estimate error RMS (vs truth)", number(metrics.position_estimate_error_rms_m, "m")),
        ("waypoints visited", str(len(visits))),
        ("waypoint misses", f"{metrics.waypoint_misses} of {len(visits)}"),
        ("closest approach, mean / worst", f"{np.mean(closest):.2f} / {np.max(closest):.2f} m" if closest else "n/a"),
        ("distance sailed", number(metrics.distance_m, "m", 1)),
        ("energy drawn", number(metrics.energy_wh, "Wh", 3)),
        ("charge drawn", number(metrics.charge_mah, "mAh", 1)),
        ("energy per km", number(metrics.energy_per_km_wh, "Wh/km", 2)),
    ]
    return lines
