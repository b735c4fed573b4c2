"""``python benchmarks/guidance.py``: path following, speed and station keeping, mavboat vs the thesis.

Every case is sailed with mavboat's navigation and control (NAV_TYPE 0) and the thesis'
(NAV_TYPE 1), both on mavboat's estimator, in the public in-process closed loop, over
several simulator seeds. Figures come from the simulator's truth beside the boat's own
estimate, on the legs only (sailing towards a target, not holding):

- ``xt est``: cross-track RMS / max against the planned leg, from the boat's estimate (how
  well it follows what it believes);
- ``xt true``: the same from truth; ``steady``: both RMS again from 10 s after each leg
  began (the turn onto the leg over, the line held); ``floor``: the RMS of the estimate's own cross-track
  error (estimate minus truth), the GPS error floor of that run;
- ``hdg``: RMS of desired minus estimated heading; ``spd``: RMS speed-over-ground error (truth)
  in % of the leg's set speed, from the moment the boat first comes within 5 % of it (so
  the overshoot out of a hold counts, the acceleration from rest and the coasting down to a
  lower speed, which a forward-only boat cannot hurry, do not), wherever the
  navigator asks for the set speed (the planned slow-downs in turns and before holds left out);
- ``miss``: the largest closest true approach to a waypoint; ``order``: every waypoint
  reached in the mission's order; ``in R``: share of a LOITER inside 1.5 m of the spot
  (estimate / truth); ``rud``: rudder activity, mean |d rudder / dt| in full travels per
  second; ``mAh``: charge drawn.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from mission.geodesy import GeoPoint, LocalFrame  # noqa: E402
from mission.sequencer import Phase  # noqa: E402
from mission.wpl import parse_wpl  # noqa: E402
from mavboat.closed_loop import ClosedLoop  # noqa: E402
from mavboat.metrics import cross_track_m, distance_to_m, max_abs, rms  # noqa: E402
from mavboat.modes import ModeNumber  # noqa: E402
from sitl.scenario import Scenario, parse_scenario  # noqa: E402

HOME = GeoPoint(43.936445, 11.465400)
VICCHIO = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"
STATION_RADIUS_M = 1.5
"""The anglers' trolling-motor figure: a spot held within about 1.5 m."""
SPEED_REACHED_SHARE = 0.05
"""The speed error of a leg counts once the boat has first come within this share of its set
speed (from below out of a hold, from above when coasting down to a lower one)."""
STEADY_AFTER_S = 10.0
"""``steady``: cross-track from this long after a leg began (the turn onto it is over)."""
SAMPLE_STEPS = 10
"""Record every tenth 10 ms physics step (10 Hz)."""
NAVIGATORS = (("mavboat", 0), ("thesis", 1))
WAYPOINT, LOITER_UNLIM, DO_JUMP, DO_CHANGE_SPEED, RETURN_HOME = 16, 17, 177, 178, 20


@dataclass(frozen=True)
class Case:
    """One benchmark case: a world, a mission (or LOITER), the parameters, a time limit."""

    name: str
    world: dict
    mission: str | None
    """QGC WPL 110 text; None: LOITER where the boat starts."""
    limit_s: float
    params: dict[str, float] = field(default_factory=dict)


def _wpl(rows: list[tuple[int, float, float, float, float]]) -> str:
    """WPL text: home, then (command, param1, param2, north_m, east_m) rows from home."""
    frame = LocalFrame(HOME.lat_deg, HOME.lon_deg)
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME.lat_deg:.8f}\t{HOME.lon_deg:.8f}\t0\t1"]
    for seq, (command, p1, p2, north, east) in enumerate(rows, start=1):
        if command in (DO_JUMP, DO_CHANGE_SPEED, RETURN_HOME):
            lines.append(f"{seq}\t0\t2\t{command}\t{p1:g}\t{p2:g}\t0\t0\t0\t0\t0\t1")
        else:
            point = frame.to_latlon(north, east)
            lines.append(f"{seq}\t0\t3\t{command}\t{p1:g}\t{p2:g}\t0\t0\t{point.lat_deg:.8f}\t{point.lon_deg:.8f}\t0\t1")
    return "\n".join(lines) + "\n"


def _square(side_m: float, cycles: int) -> str:
    corners = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0)]
    rows = [(WAYPOINT, 0.0, 0.5, n + 3.0, e + 3.0) for n, e in corners]
    return _wpl(rows + [(DO_JUMP, 1, cycles - 1, 0, 0)])


def _speed_steps() -> str:
    rows = []
    for index, kmh in enumerate((3.0, 5.0, 8.0, 4.0)):
        rows.append((DO_CHANGE_SPEED, 1, kmh / 3.6, 0, 0))
        rows.append((WAYPOINT, 0.0, 2.0, 0.0, 60.0 * (index + 1)))
    return _wpl(rows)


CURRENT_ABEAM = {"current": {"speed_m_s": 0.3, "toward_deg": 0.0}}
CURRENT_DIAMOND = {"current": {"speed_m_s": 0.3, "toward_deg": 70.0}}
RTK = {"gps": {"fix_type": 6}}
CASES = (
    Case("diamond calm", {}, VICCHIO.read_text(), 700.0),
    Case("diamond current", CURRENT_DIAMOND, VICCHIO.read_text(), 700.0),
    Case("150 m leg, beam current", CURRENT_ABEAM,
         _wpl([(WAYPOINT, 0, 2, 0.0, 150.0), (WAYPOINT, 0, 2, 0.0, 0.0)]), 600.0),
    Case("diamond wind gusts", {"wind": {"speed_m_s": 5.0, "from_deg": 315.0, "gust_m_s": 2.0}},
         VICCHIO.read_text(), 700.0),
    Case("diamond waves", {"waves": {"height_m": 0.08, "period_s": 1.3, "from_deg": 315.0}},
         VICCHIO.read_text(), 700.0),
    Case("2 m square x3", {}, _square(2.0, 3), 300.0, {"WP_SPEED": 0.8}),
    Case("speed steps 3-8 km/h", {}, _speed_steps(), 500.0),
    Case("diamond RTK", RTK, VICCHIO.read_text(), 700.0),
    Case("150 m leg, current, RTK", {**CURRENT_ABEAM, **RTK},
         _wpl([(WAYPOINT, 0, 2, 0.0, 150.0), (WAYPOINT, 0, 2, 0.0, 0.0)]), 600.0),
    Case("LOITER 10 min, current", CURRENT_ABEAM, None, 600.0),
    Case("LOITER 10 min, current, RTK", {**CURRENT_ABEAM, **RTK}, None, 600.0),
)


@dataclass
class Samples:
    """What one run recorded at 10 Hz."""

    legs: dict[tuple, list] = field(default_factory=dict)
    """(seq, origin, target) -> rows of (est lat, est lon, true lat, true lon, seconds into the leg)."""
    heading_errors: list[float] = field(default_factory=list)
    speed_errors: list[float] = field(default_factory=list)
    sailing_leg: object = None
    """The leg being sailed at the last sample (a new one each time a leg begins)."""
    up_to_speed: bool = False
    """Whether the boat has made its set speed on that leg (the speed error counts from then)."""
    leg_started_s: float = 0.0
    rudder: list[float] = field(default_factory=list)
    closest: dict[int, float] = field(default_factory=dict)
    reached: list[int] = field(default_factory=list)
    station: list[tuple[float, float]] = field(default_factory=list)
    """LOITER: (estimated, true) distance from the spot."""


@dataclass(frozen=True)
class Result:
    """One run's figures (NaN where the case has none)."""

    xt_est_rms: float
    xt_est_max: float
    xt_true_rms: float
    xt_true_max: float
    xt_est_steady_rms: float
    xt_true_steady_rms: float
    floor_rms: float
    heading_rms_deg: float
    speed_rms_pct: float
    miss_max_m: float
    in_order: bool | None
    inside_est: float
    inside_true: float
    rudder_activity: float
    charge_mah: float
    finished: bool


def _record(loop: ClosedLoop, samples: Samples, spot: tuple[GeoPoint, GeoPoint] | None) -> Callable:
    counter = {"step": 0}
    frame = LocalFrame(HOME.lat_deg, HOME.lon_deg)

    def observe(l: ClosedLoop) -> None:
        counter["step"] += 1
        if counter["step"] % SAMPLE_STEPS:
            return
        vehicle = l.vehicle
        nav = vehicle.state.nav
        truth = l.sim.truth()
        if nav is None:
            return
        samples.rudder.append(vehicle.state.actuators.rudder)
        if spot is not None:
            est_spot, true_spot = spot
            est_n, est_e = frame.to_ne(nav.lat_deg, nav.lon_deg)
            spot_n, spot_e = frame.to_ne(est_spot.lat_deg, est_spot.lon_deg)
            true_n, true_e = frame.to_ne(truth.lat_deg, truth.lon_deg)
            tspot_n, tspot_e = frame.to_ne(true_spot.lat_deg, true_spot.lon_deg)
            samples.station.append((math.hypot(est_n - spot_n, est_e - spot_e),
                                    math.hypot(true_n - tspot_n, true_e - tspot_e)))
            return
        out = vehicle.missions.last
        if out is None or out.leg is None or vehicle.state.mode.number != ModeNumber.AUTO:
            return
        leg = out.leg
        distance = float(distance_to_m(np.array([truth.lat_deg]), np.array([truth.lon_deg]), leg.target)[0])
        samples.closest[leg.seq] = min(samples.closest.get(leg.seq, math.inf), distance)
        guidance = vehicle.helm.guidance
        if out.phase not in (Phase.SAILING, Phase.RETURNING) or guidance is None:
            return
        samples.heading_errors.append(math.remainder(guidance.heading_rad - nav.yaw_rad, math.tau))
        true_speed = math.hypot(truth.vel_ned_m_s[0], truth.vel_ned_m_s[1])
        if samples.sailing_leg != leg:
            samples.sailing_leg, samples.up_to_speed, samples.leg_started_s = leg, False, l.sim.time_s
        samples.up_to_speed |= abs(true_speed - leg.speed_m_s) <= SPEED_REACHED_SHARE * leg.speed_m_s
        samples.legs.setdefault((leg.seq, leg.origin, leg.target), []).append(
            (nav.lat_deg, nav.lon_deg, truth.lat_deg, truth.lon_deg, l.sim.time_s - samples.leg_started_s))
        if samples.up_to_speed and abs(guidance.speed_m_s - leg.speed_m_s) < 1e-6:
            samples.speed_errors.append((true_speed - leg.speed_m_s) / leg.speed_m_s)

    return observe


def sail(case: Case, nav_type: int, seed: int) -> Result:
    """Sail ``case`` once with NAV_TYPE ``nav_type`` and simulator seed ``seed``."""
    scenario: Scenario = parse_scenario(case.world, case.name)
    with tempfile.TemporaryDirectory() as state_dir:
        params = {"WP_SPEED": 1.39, **case.params, "NAV_TYPE": nav_type}
        loop = ClosedLoop(Path(state_dir), scenario=scenario, seed=seed, params=params)
        samples = Samples()
        loop.wait_ready()
        loop.arm()
        if case.mission is None:
            nav, truth = loop.vehicle.state.nav, loop.sim.truth()
            spot = (GeoPoint(nav.lat_deg, nav.lon_deg), GeoPoint(truth.lat_deg, truth.lon_deg))
            loop.vehicle.modes.set_mode(ModeNumber.LOITER, "benchmark")
            loop.observers.append(_record(loop, samples, spot))
            loop.run(case.limit_s)
            finished = True
        else:
            loop.vehicle.mission_service.replace(parse_wpl(case.mission, case.name).mission)

            def on_message(direction, ep, msg, frame) -> None:
                if direction == "out" and msg.get_type() == "MISSION_ITEM_REACHED":
                    samples.reached.append(msg.seq)

            loop.vehicle.router.taps.append(on_message)
            loop.vehicle.modes.set_mode(ModeNumber.AUTO, "benchmark")
            loop.observers.append(_record(loop, samples, None))
            loop.run(case.limit_s, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
            finished = loop.vehicle.state.mode.number != ModeNumber.AUTO
        charge = loop.sim.battery().consumed_mah
        order = _expected_order(case.mission) if case.mission else None
        loop.close()
    return _figures(samples, charge, finished, order)


def _expected_order(text: str) -> list[int]:
    """The waypoint sequence numbers in the order a full run of ``text`` reaches them."""
    rows = [line.split("\t") for line in text.strip().splitlines()[2:]]
    order: list[int] = []
    jump_left: dict[int, int] = {}
    index = 0
    while index < len(rows):
        seq, command = int(rows[index][0]), int(rows[index][3])
        if command == DO_JUMP:
            left = jump_left.setdefault(seq, int(float(rows[index][5])))
            if left > 0:
                jump_left[seq] = left - 1
                index = int(float(rows[index][4])) - 1
                continue
        elif command == WAYPOINT:
            order.append(seq)
        index += 1
    return order


def _figures(samples: Samples, charge_mah: float, finished: bool, order: list[int] | None) -> Result:
    est_xt, true_xt, into_leg = [], [], []
    for (_, origin, target), rows in samples.legs.items():
        data = np.array(rows)
        est_xt.append(cross_track_m(data[:, 0], data[:, 1], origin, target))
        true_xt.append(cross_track_m(data[:, 2], data[:, 3], origin, target))
        into_leg.append(data[:, 4])
    est = np.concatenate(est_xt) if est_xt else np.array([math.nan])
    true = np.concatenate(true_xt) if true_xt else np.array([math.nan])
    steady = np.concatenate(into_leg) >= STEADY_AFTER_S if into_leg else np.array([False])
    rudder = np.array(samples.rudder)
    activity = float(np.mean(np.abs(np.diff(rudder)))) * 10.0 if len(rudder) > 1 else math.nan
    station = np.array(samples.station) if samples.station else np.full((1, 2), math.nan)
    in_order = None
    if order is not None:
        reached = [seq for seq in samples.reached if seq in set(order)]
        in_order = reached[:len(order)] == order
    return Result(
        xt_est_rms=rms(est), xt_est_max=max_abs(est), xt_true_rms=rms(true), xt_true_max=max_abs(true),
        xt_est_steady_rms=rms(est[steady]) if steady.any() else math.nan,
        xt_true_steady_rms=rms(true[steady]) if steady.any() else math.nan,
        floor_rms=rms(est - true), heading_rms_deg=math.degrees(rms(np.array(samples.heading_errors or [math.nan]))),
        speed_rms_pct=100.0 * rms(np.array(samples.speed_errors or [math.nan])),
        miss_max_m=max(samples.closest.values()) if samples.closest else math.nan, in_order=in_order,
        inside_est=float(np.mean(station[:, 0] <= STATION_RADIUS_M)) if samples.station else math.nan,
        inside_true=float(np.mean(station[:, 1] <= STATION_RADIUS_M)) if samples.station else math.nan,
        rudder_activity=activity, charge_mah=charge_mah, finished=finished,
    )


def mean_result(results: list[Result]) -> Result:
    """The mean over seeds of each figure (the max figures: their largest; order: all of them)."""
    def mean(name: str) -> float:
        return float(np.mean([getattr(r, name) for r in results]))

    def largest(name: str) -> float:
        return float(np.max([getattr(r, name) for r in results]))

    orders = [r.in_order for r in results]
    figures = {f.name: mean(f.name) for f in dataclasses.fields(Result) if f.name not in ("in_order", "finished")}
    figures.update(xt_est_max=largest("xt_est_max"), xt_true_max=largest("xt_true_max"),
                   miss_max_m=largest("miss_max_m"))
    return Result(**figures, in_order=None if orders[0] is None else all(orders),
                  finished=all(r.finished for r in results))


HEADER = (f"{'case':<28} {'nav':<8} {'xt est rms/max':>15} {'xt true rms/max':>16} {'steady e/t':>11} {'floor':>6} {'hdg':>6} "
          f"{'spd%':>6} {'miss':>6} {'order':>5} {'in R est/true':>14} {'rud':>5} {'mAh':>6}")


def _cell(value: float, digits: int = 2) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{digits}f}"


def row(case: str, label: str, r: Result) -> str:
    """One table row."""
    order = "-" if r.in_order is None else ("yes" if r.in_order else "NO")
    inside = "-" if not math.isfinite(r.inside_est) else f"{100 * r.inside_est:.0f}%/{100 * r.inside_true:.0f}%"
    done = "" if r.finished else " (not finished)"
    return (f"{case:<28} {label:<8} {_cell(r.xt_est_rms):>7}/{_cell(r.xt_est_max, 1):<7} "
            f"{_cell(r.xt_true_rms):>8}/{_cell(r.xt_true_max, 1):<7} "
            f"{_cell(r.xt_est_steady_rms):>5}/{_cell(r.xt_true_steady_rms):<5} {_cell(r.floor_rms):>6} "
            f"{_cell(r.heading_rms_deg, 1):>6} {_cell(r.speed_rms_pct, 1):>6} {_cell(r.miss_max_m):>6} {order:>5} "
            f"{inside:>14} {_cell(r.rudder_activity):>5} {_cell(r.charge_mah, 0):>6}{done}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2, help="simulator seeds per case (default 2)")
    parser.add_argument("--case", action="append", default=[], help="run only cases whose name contains this")
    parser.add_argument("--nav", choices=[label for label, _ in NAVIGATORS], action="append", default=[],
                        help="run only this navigator (default both)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a vehicle parameter for every run (after the case's own)")
    args = parser.parse_args(argv)
    extra = {name: float(value) for name, value in (item.split("=", 1) for item in args.param)}
    cases = [c for c in CASES if not args.case or any(text in c.name for text in args.case)]
    navigators = [(label, nav) for label, nav in NAVIGATORS if not args.nav or label in args.nav]
    started = time.monotonic()
    print(f"seeds 1..{args.seeds}; means over seeds (max columns: the largest); WP_SPEED 1.39 m/s unless the case says")
    print(HEADER)
    for case in cases:
        case = dataclasses.replace(case, params={**case.params, **extra})
        for label, nav_type in navigators:
            results = [sail(case, nav_type, seed) for seed in range(1, args.seeds + 1)]
            print(row(case.name, label, mean_result(results)), flush=True)
    print(f"({time.monotonic() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
