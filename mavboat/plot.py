"""``mavboat plot``: a run's figures as PNG files and a one-page summary with its figures of merit.

The seed's three figures (heading error against time, the track on the map against the
mission points, speed error against time) and the ones it lacked (rudder and throttle,
controller terms, battery, estimator error against truth), drawn with matplotlib's
object API on the Agg canvas (no display, no global pyplot state). Whatever the log does
not carry is left out: a tlog from another tool gives what its messages hold.
"""

from __future__ import annotations

import html
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mission.geodesy import GeoPoint
from mavboat.logs.run_data import RunData, Series, Track, load_run_files
from mavboat.logs.run_folder import find_run_files
from mavboat.logs.tlog_reader import ProgressCallback
from mavboat.metrics import (
    Metrics, compute_metrics, in_intervals, leg_cross_track_m, metric_lines, north_east_m, resample, resample_track,
    wrap_angle_rad,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

logger = logging.getLogger(__name__)

MAX_POINTS = 20000
"""Longer series are thinned to about this many points before drawing."""
_WIDTH_IN, _HEIGHT_IN, _DPI = 10.0, 6.5, 100
_COLOURS = {"desired": "tab:orange", "estimated": "tab:blue", "true": "black", "error": "tab:red",
            "error_true": "tab:purple"}


@dataclass(frozen=True)
class PlotResult:
    """What ``plot_run`` wrote: figure files by name, the summaries, and the metrics in them."""

    figures: dict[str, Path]
    summary_text: Path
    summary_html: Path
    metrics: Metrics
    text: str


def _figure(rows: int, title: str) -> tuple["Figure", list["Axes"]]:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(_WIDTH_IN, _HEIGHT_IN), dpi=_DPI, layout="constrained")
    axes = figure.subplots(rows, 1, sharex=True, squeeze=False)[:, 0].tolist()
    figure.suptitle(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time since the start of the log (s)")
    return figure, axes


def _thin(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    step = max(1, math.ceil(len(arrays[0]) / MAX_POINTS))
    return tuple(a[::step] for a in arrays)


def _break_gaps(time_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A NaN inserted in every gap longer than 1 s and 5 sampling periods, so no line bridges it."""
    if len(time_s) < 3:
        return time_s, values
    steps = np.diff(time_s)
    gaps = np.flatnonzero(steps > max(1.0, 5.0 * float(np.median(steps)))) + 1
    return np.insert(time_s, gaps, time_s[gaps - 1]), np.insert(values, gaps, math.nan)


def _line(ax: "Axes", series: Series | None, label: str, colour: str, scale: float = 1.0, compass: bool = False,
          **style) -> bool:
    """Draw ``series`` (thinned, broken at gaps); ``compass`` draws radians as 0..360 degrees."""
    if series is None or not np.any(np.isfinite(series.values)):
        return False
    t, v = _thin(series.time_s, series.values)
    if compass:
        v = _compass_deg(v)
    t, v = _break_gaps(t, v)
    ax.plot(t, v * scale, label=label, color=colour, linewidth=style.pop("linewidth", 1.0), **style)
    return True


def _compass_deg(heading_rad: np.ndarray) -> np.ndarray:
    """Heading as compass degrees 0..360, NaN where it wraps so that no line crosses the plot."""
    degrees = np.degrees(np.mod(heading_rad, 2.0 * math.pi))
    jumps = np.flatnonzero(np.abs(np.diff(degrees)) > 180.0) + 1
    degrees[jumps] = math.nan
    return degrees


def _shade_off_leg(ax: "Axes", run: RunData) -> None:
    """Grey background where the boat followed no leg (holds, manual, station keeping)."""
    start = 0.0
    for begin, end in run.tracking:
        if begin > start:
            ax.axvspan(start, begin, color="0.92", zorder=0, linewidth=0)
        start = end
    if start < run.duration_s:
        ax.axvspan(start, run.duration_s, color="0.92", zorder=0, linewidth=0)


def _legend(ax: "Axes") -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize="small")


def _save(figure: "Figure", path: Path) -> Path:
    figure.savefig(path)
    return path


def heading_figure(run: RunData, path: Path) -> Path | None:
    """Desired, estimated and true heading; the heading error below (the seed's first figure)."""
    if run.heading_estimated is None and run.heading_desired is None:
        return None
    figure, (top, bottom) = _figure(2, f"Heading: {run.name}")
    for ax in (top, bottom):
        _shade_off_leg(ax, run)
    _line(top, run.heading_desired, "desired", _COLOURS["desired"], compass=True)
    _line(top, run.heading_estimated, "estimated", _COLOURS["estimated"], compass=True)
    _line(top, run.heading_true, "true", _COLOURS["true"], compass=True, linewidth=0.8, linestyle="--")
    top.set_ylabel("heading (deg from north)")
    top.set_ylim(0.0, 360.0)
    top.set_yticks(range(0, 361, 45))
    _legend(top)
    if run.heading_desired is not None:
        desired = run.heading_desired
        on = in_intervals(desired.time_s, run.tracking)
        if run.heading_estimated is not None:
            error = wrap_angle_rad(desired.values - resample(run.heading_estimated, desired.time_s, angular=True))
            _line(bottom, Series(desired.time_s, np.where(on, error, np.nan)), "desired - estimated",
                  _COLOURS["error"], scale=180.0 / math.pi)
        if run.heading_true is not None:
            error = wrap_angle_rad(desired.values - resample(run.heading_true, desired.time_s, angular=True))
            _line(bottom, Series(desired.time_s, np.where(on, error, np.nan)), "desired - true",
                  _COLOURS["error_true"], scale=180.0 / math.pi, linewidth=0.8)
    bottom.axhline(0.0, color="0.4", linewidth=0.6)
    bottom.set_ylabel("heading error (deg)")
    _legend(bottom)
    return _save(figure, path)


def _map_origin(run: RunData) -> GeoPoint | None:
    if run.home is not None:
        return run.home
    if run.waypoints:
        return run.waypoints[0].position
    for track in (run.track_true, run.track_estimated):
        if track is not None and len(track):
            return GeoPoint(float(track.lat_deg[0]), float(track.lon_deg[0]))
    return None


def track_figure(run: RunData, path: Path) -> Path | None:
    """The track on a local metric map against the legs, waypoints and acceptance circles,
    coloured by cross-track error (the seed's second figure, in metres instead of degrees)."""
    figure = track_map(run)
    return None if figure is None else _save(figure, path)


def track_map(run: RunData) -> "Figure | None":
    """``track_figure``'s figure: east and north metres of home (or of the first point) on the
    plane tangent there, continuous across the 180th meridian; None without a track."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    origin = _map_origin(run)
    coloured: Track | None = run.track_true if run.has_truth else run.track_estimated
    if origin is None or coloured is None or len(coloured) == 0:
        return None
    from matplotlib.figure import Figure

    figure = Figure(figsize=(_WIDTH_IN, _WIDTH_IN * 0.8), dpi=_DPI, layout="constrained")
    ax = figure.subplots()
    ax.set_title(f"Track: {run.name} ({'true' if run.has_truth else 'estimated'} position)")
    ax.grid(True, alpha=0.3)
    ax.set_aspect("equal", adjustable="datalim")

    def to_map(lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        north, east = north_east_m(lat, lon, origin)
        return east, north

    drawn_legs = set()
    for leg in run.legs:
        key = (leg.origin, leg.target)
        if key in drawn_legs or not all(math.isfinite(v) for p in key for v in (p.lat_deg, p.lon_deg)):
            continue
        drawn_legs.add(key)
        x, y = to_map(np.array([leg.origin.lat_deg, leg.target.lat_deg]),
                      np.array([leg.origin.lon_deg, leg.target.lon_deg]))
        ax.plot(x, y, color="0.55", linestyle="--", linewidth=0.8, zorder=1,
                label="legs" if len(drawn_legs) == 1 else None)
    for index, waypoint in enumerate(run.waypoints):
        x, y = to_map(np.array([waypoint.position.lat_deg]), np.array([waypoint.position.lon_deg]))
        ax.add_patch(Circle((x[0], y[0]), waypoint.acceptance_radius_m, fill=False, color="tab:green", linewidth=1.0,
                            zorder=2, label="acceptance circles" if index == 0 else None))
        ax.plot(x, y, marker="+", color="tab:green", zorder=3)
        ax.annotate(str(waypoint.seq), (x[0], y[0]), textcoords="offset points", xytext=(6, 6), color="tab:green")
    if run.home is not None:
        ax.plot([0.0], [0.0], marker="s", color="tab:brown", linestyle="none", zorder=3, label="home")

    if run.has_truth and run.track_estimated is not None and len(run.track_estimated):
        t, lat, lon = _thin(run.track_estimated.time_s, run.track_estimated.lat_deg, run.track_estimated.lon_deg)
        x, y = to_map(lat, lon)
        ax.plot(x, y, color="tab:blue", linewidth=0.6, alpha=0.5, zorder=2, label="estimated position (GPS)")

    t, lat, lon = _thin(coloured.time_s, coloured.lat_deg, coloured.lon_deg)
    x, y = to_map(lat, lon)
    cross_track = leg_cross_track_m(Track(t, lat, lon), run.legs, in_intervals(t, run.tracking))
    ax.plot(x, y, color="0.6", linewidth=0.6, zorder=2, label="off the legs")
    if np.any(np.isfinite(cross_track)):
        points = np.column_stack([x, y]).reshape(-1, 1, 2)
        segments = np.concatenate([points[:-1], points[1:]], axis=1)
        magnitude = np.abs(cross_track[:-1])
        keep = np.isfinite(magnitude)
        limit = max(float(np.nanpercentile(magnitude, 99)), 0.5)
        lines = LineCollection(segments[keep], cmap="viridis", linewidths=2.0, zorder=4)
        lines.set_array(magnitude[keep])
        lines.set_clim(0.0, limit)
        ax.add_collection(lines)
        figure.colorbar(lines, ax=ax, label="|cross-track error| (m)", shrink=0.8)
    ax.set_xlabel("east of home (m)" if run.home is not None else "east (m)")
    ax.set_ylabel("north of home (m)" if run.home is not None else "north (m)")
    ax.autoscale_view()
    ax.legend(loc="best", fontsize="small")
    return figure


def speed_figure(run: RunData, path: Path) -> Path | None:
    """Speed set point, estimate and truth; the speed error below (the seed's third figure)."""
    if run.speed_estimated is None:
        return None
    figure, (top, bottom) = _figure(2, f"Speed over ground: {run.name}")
    for ax in (top, bottom):
        _shade_off_leg(ax, run)
    _line(top, run.speed_setpoint, "set point", _COLOURS["desired"])
    _line(top, run.speed_estimated, "estimated (GPS)", _COLOURS["estimated"], linewidth=0.8)
    _line(top, run.speed_true, "true", _COLOURS["true"], linewidth=0.8, linestyle="--")
    top.set_ylabel("speed (m/s)")
    _legend(top)
    if run.speed_setpoint is not None:
        setpoint = run.speed_setpoint
        on = in_intervals(setpoint.time_s, run.tracking)
        error = setpoint.values - resample(run.speed_estimated, setpoint.time_s)
        _line(bottom, Series(setpoint.time_s, np.where(on, error, np.nan)), "set point - estimated", _COLOURS["error"])
        if run.speed_true is not None:
            error = setpoint.values - resample(run.speed_true, setpoint.time_s)
            _line(bottom, Series(setpoint.time_s, np.where(on, error, np.nan)), "set point - true",
                  _COLOURS["error_true"], linewidth=0.8)
    else:
        bottom.text(0.5, 0.5, "no speed set point in this log", transform=bottom.transAxes, ha="center")
    bottom.axhline(0.0, color="0.4", linewidth=0.6)
    bottom.set_ylabel("speed error (m/s)")
    _legend(bottom)
    return _save(figure, path)


def actuator_figure(run: RunData, path: Path) -> Path | None:
    """Rudder and throttle commands."""
    if run.rudder is None and run.throttle is None:
        return None
    figure, (top, bottom) = _figure(2, f"Actuators: {run.name}")
    _line(top, run.rudder, "rudder", "tab:green")
    top.set_ylabel("rudder (-1..1, + starboard)")
    top.set_ylim(-1.05, 1.05)
    _line(bottom, run.throttle, "throttle", "tab:red", scale=100.0)
    bottom.set_ylabel("throttle (%)")
    return _save(figure, path)


def controller_figure(run: RunData, path: Path) -> Path | None:
    """The heading and speed controllers' P, I, D and feed-forward terms and their outputs."""
    if not run.steering_terms and not run.speed_terms:
        return None
    figure, axes = _figure(2, f"Controller terms: {run.name}")
    styles = {"p": "tab:blue", "i": "tab:orange", "d": "tab:green", "ff": "tab:purple", "output": "black"}
    for ax, terms, label, scale in ((axes[0], run.steering_terms, "heading controller (rudder deg)", 180.0 / math.pi),
                                    (axes[1], run.speed_terms, "speed controller (throttle %)", 100.0)):
        for name, series in (terms or {}).items():
            _line(ax, series, name.upper() if name != "output" else "output", styles[name], scale=scale,
                  linewidth=1.2 if name == "output" else 0.8)
        output = (terms or {}).get("output")
        if output is not None and np.any(np.isfinite(output.values)):
            # A term far beyond what the output can reach only saturates it; keep the output readable.
            reach = 1.5 * float(np.nanmax(np.abs(output.values))) * scale
            if reach > 0:
                ax.set_ylim(-reach, reach)
        ax.set_ylabel(label)
        _legend(ax)
    return _save(figure, path)


def battery_figure(run: RunData, path: Path) -> Path | None:
    """Battery voltage, current and the energy drawn so far."""
    if run.voltage is None and run.current is None:
        return None
    figure, axes = _figure(3, f"Battery: {run.name}")
    _line(axes[0], run.voltage, "voltage", "tab:blue")
    axes[0].set_ylabel("voltage (V)")
    _line(axes[1], run.current, "current", "tab:red")
    axes[1].set_ylabel("current (A)")
    if run.voltage is not None and run.current is not None:
        power = run.voltage.values * resample(run.current, run.voltage.time_s, hold=True)
        step = np.diff(run.voltage.time_s, append=run.voltage.time_s[-1])
        energy_wh = np.cumsum(np.where(np.isfinite(power), power, 0.0) * step) / 3600.0
        _line(axes[2], Series(run.voltage.time_s, energy_wh), "energy", "tab:purple")
    axes[2].set_ylabel("energy drawn (Wh)")
    return _save(figure, path)


def estimator_figure(run: RunData, path: Path) -> Path | None:
    """Estimate minus truth: heading (with the filter's own 2-sigma band), roll and pitch, position."""
    if not run.has_truth or run.heading_estimated is None or run.heading_true is None:
        return None
    figure, axes = _figure(3, f"Estimator error against truth: {run.name}")
    truth_t = run.heading_true.time_s
    heading_error = wrap_angle_rad(resample(run.heading_estimated, truth_t, angular=True) - run.heading_true.values)
    _line(axes[0], Series(truth_t, heading_error), "heading", _COLOURS["error"], scale=180.0 / math.pi)
    if run.heading_variance is not None:
        sigma2 = 2.0 * np.degrees(np.sqrt(np.clip(run.heading_variance.values, 0.0, None)))
        t, s = _thin(run.heading_variance.time_s, sigma2)
        axes[0].fill_between(t, -s, s, color=_COLOURS["error"], alpha=0.15, linewidth=0, label="filter's 2 sigma")
    axes[0].set_ylabel("heading error (deg)")
    _legend(axes[0])
    for series, truth, label, colour in ((run.roll_estimated, run.roll_true, "roll", "tab:blue"),
                                         (run.pitch_estimated, run.pitch_true, "pitch", "tab:green")):
        if series is not None and truth is not None:
            error = resample(series, truth.time_s) - truth.values
            _line(axes[1], Series(truth.time_s, error), label, colour, scale=180.0 / math.pi)
    axes[1].set_ylabel("roll, pitch error (deg)")
    _legend(axes[1])
    if run.track_estimated is not None and len(run.track_estimated):
        true = run.track_true
        lat, lon = resample_track(run.track_estimated, true.time_s)
        reference = GeoPoint(float(true.lat_deg[0]), float(true.lon_deg[0]))
        north, east = north_east_m(lat, lon, reference)
        true_north, true_east = north_east_m(true.lat_deg, true.lon_deg, reference)
        _line(axes[2], Series(true.time_s, np.hypot(north - true_north, east - true_east)), "position", "tab:brown")
    axes[2].set_ylabel("position error (m)")
    return _save(figure, path)


FIGURES = (
    ("heading", heading_figure),
    ("track", track_figure),
    ("speed", speed_figure),
    ("actuators", actuator_figure),
    ("controller", controller_figure),
    ("battery", battery_figure),
    ("estimator", estimator_figure),
)
"""Every figure, in the summary's order: file stem and the function that draws it."""


def summary_text(run: RunData, metrics: Metrics) -> str:
    """The one-page text summary: source, figures of merit, problems found in the log."""
    lines = [f"mavboat run {run.name} (from its {run.source})", ""]
    width = max(len(label) for label, _ in metric_lines(metrics))
    lines += [f"  {label:<{width}}  {value}" for label, value in metric_lines(metrics)]
    if run.problems:
        lines += ["", "problems in the log:"] + [f"  {problem}" for problem in run.problems]
    return "\n".join(lines) + "\n"


def summary_html(run: RunData, metrics: Metrics, figures: dict[str, Path]) -> str:
    """The summary as one HTML page: the table, then every figure."""
    rows = "\n".join(f"<tr><th>{html.escape(label)}</th><td>{html.escape(value)}</td></tr>"
                     for label, value in metric_lines(metrics))
    problems = "".join(f"<li>{html.escape(p)}</li>" for p in run.problems)
    images = "\n".join(f'<figure><img src="{html.escape(path.name)}" alt="{name}"><figcaption>{name}</figcaption>'
                       f"</figure>" for name, path in figures.items())
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>mavboat run {html.escape(run.name)}</title>
<style>body{{font-family:sans-serif;max-width:1040px;margin:auto}} th{{text-align:left;padding-right:2em}}
td{{font-family:monospace}} img{{max-width:100%}} figure{{margin:1em 0}}</style></head>
<body><h1>mavboat run {html.escape(run.name)}</h1><p>From its {html.escape(run.source)}.</p>
<table>
{rows}
</table>
{f"<h2>Problems in the log</h2><ul>{problems}</ul>" if problems else ""}
{images}
</body></html>
"""


def plot_run(run: RunData, out_dir: Path) -> PlotResult:
    """Draw every figure the run allows into ``out_dir`` and write ``summary.txt`` and ``summary.html``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = compute_metrics(run)
    figures: dict[str, Path] = {}
    for name, draw in FIGURES:
        written = draw(run, out_dir / f"{name}.png")
        if written is not None:
            figures[name] = written
        else:
            logger.info("no %s figure: the log does not have what it needs", name)
    text = summary_text(run, metrics)
    text_path = out_dir / "summary.txt"
    text_path.write_text(text)
    html_path = out_dir / "summary.html"
    html_path.write_text(summary_html(run, metrics, figures))
    return PlotResult(figures, text_path, html_path, metrics, text)


def plot_log(path: Path, out_dir: Path | None = None, progress: ProgressCallback | None = None) -> PlotResult:
    """``mavboat plot LOG [-o DIR]``: load the run and plot it (default: a ``plots`` folder beside the log)."""
    files = find_run_files(path)
    run = load_run_files(files, progress)
    return plot_run(run, out_dir if out_dir is not None else files.folder / "plots")
