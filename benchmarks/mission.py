"""``python benchmarks/mission.py``: the seed's Lake Vicchio mission, mavboat's algorithms vs the thesis'.

Three runs in the same scenario with the same seed, in the public in-process closed loop
(``mavboat.closed_loop``: the real simulator and vehicle, no UDP): mavboat's estimator and
navigation (EST_TYPE 0, NAV_TYPE 0), the thesis' navigation and control on mavboat's
estimator (0, 1), and the thesis' whole chain (1, 1). From the simulator's truth: time per
A-B-C-D cycle, how far each waypoint was missed (closest true approach while it was the
target), cross-track error along the legs (the functions of ``mavboat.metrics``, the same
figures as ``mavboat plot``), and the heading estimate's error against the true heading while
sailing; the ratios to mavboat's run are printed beside them.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from mission.files import load_mission_file  # noqa: E402
from mavboat.metrics import cross_track_m, distance_to_m, max_abs, rms  # noqa: E402
from mavboat.modes import ModeNumber  # noqa: E402
from mavboat.closed_loop import ClosedLoop  # noqa: E402
from sitl.hil import DEFAULT_FRAME_STEPS  # noqa: E402
from sitl.scenario import Scenario, load_scenario  # noqa: E402

EXAMPLE = ROOT / "mission" / "examples" / "lake_vicchio.waypoints"
NAMES = {1: "A", 2: "B", 3: "C", 4: "D"}


CONFIGURATIONS = (("mavboat", 0, 0), ("thesis nav", 0, 1), ("thesis", 1, 1))
"""Label, EST_TYPE, NAV_TYPE of each run; the first is the reference of the ratios."""


def sail(est_type: int, nav_type: int, scenario: Scenario, limit_s: float, params: dict[str, float],
         frame_steps: int = DEFAULT_FRAME_STEPS) -> dict:
    """Sail the mission once; return what truth says about it."""
    with tempfile.TemporaryDirectory() as state_dir:
        loop = ClosedLoop(Path(state_dir), scenario=scenario,
                          params={**params, "EST_TYPE": est_type, "NAV_TYPE": nav_type}, frame_steps=frame_steps)
        mission = load_mission_file(EXAMPLE).mission
        loop.vehicle.mission_service.replace(mission)
        loop.wait_ready()
        loop.arm()
        loop.vehicle.modes.set_mode(ModeNumber.AUTO, "benchmark")
        reached: list[tuple[float, int]] = []
        # per leg (cycle, seq): its origin and target, and the true positions while it ran
        legs: dict[tuple[int, int], tuple] = {}
        samples: dict[tuple[int, int], list[tuple[float, float]]] = {}
        heading_errors: list[float] = []
        state = {"cycle": 0, "last_seq": None}

        def on_message(direction, ep, msg, frame) -> None:
            if direction == "out" and msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append((loop.sim.time_s, msg.seq))

        loop.vehicle.router.taps.append(on_message)

        def track(l: ClosedLoop) -> None:
            out = l.vehicle.missions.last
            if out is None or out.leg is None or out.current_seq not in NAMES:
                return
            if out.current_seq == 1 and state["last_seq"] == 4:
                state["cycle"] += 1
            state["last_seq"] = out.current_seq
            key = (state["cycle"], out.current_seq)
            legs.setdefault(key, (out.leg.origin, out.leg.target))
            truth = l.sim.truth()
            samples.setdefault(key, []).append((truth.lat_deg, truth.lon_deg))
            nav = l.vehicle.state.nav
            if nav is not None:
                heading_errors.append(math.remainder(nav.yaw_rad - truth.yaw_rad, 2.0 * math.pi))

        loop.observers.append(track)
        start = loop.sim.time_s
        loop.run(limit_s, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
        finished = loop.vehicle.state.mode.number != ModeNumber.AUTO
        duration = loop.sim.time_s - start
        loop.close()
    a_times = [t for t, seq in reached if seq == 1]
    cycles = [b - a for a, b in zip(a_times, a_times[1:])]
    closest: dict[tuple[int, int], float] = {}
    cross_track = []
    for key, points in sorted(samples.items()):
        lat, lon = np.array([p[0] for p in points]), np.array([p[1] for p in points])
        origin, target = legs[key]
        closest[key] = float(np.nanmin(distance_to_m(lat, lon, target)))
        cross_track.append(cross_track_m(lat, lon, origin, target))
    cross = np.concatenate(cross_track) if cross_track else np.array([])
    misses = {NAMES[seq]: [d for (c, s), d in sorted(closest.items()) if s == seq] for seq in NAMES}
    heading_deg = np.degrees(np.array(heading_errors))
    return {"finished": finished, "duration_s": duration, "cycles_s": cycles, "misses_m": misses,
            "cross_track_rms_m": rms(cross), "cross_track_max_m": max_abs(cross), "reached": len(reached),
            "heading_rms_deg": rms(heading_deg), "heading_max_deg": max_abs(heading_deg)}


def report(label: str, result: dict) -> None:
    cycles = result["cycles_s"]
    status = "complete" if result["finished"] else "NOT complete"
    print(f"  {label:<10} mission {status} in {result['duration_s']:.0f} s; {result['reached']} items reached")
    if cycles:
        print(f"           time per cycle: mean {statistics.fmean(cycles):.1f} s "
              f"(min {min(cycles):.1f}, max {max(cycles):.1f}, over {len(cycles)} cycles)")
    for name, misses in result["misses_m"].items():
        if misses:
            print(f"           {name} missed by: " + " ".join(f"{m:.2f}" for m in misses) + " m")
    print(f"           cross-track on the legs: RMS {result['cross_track_rms_m']:.2f} m, "
          f"max {result['cross_track_max_m']:.2f} m")
    print(f"           heading estimate on the legs: RMS {result['heading_rms_deg']:.2f} deg, "
          f"max {result['heading_max_deg']:.2f} deg off the true heading")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=None, help="scenario TOML (default: calm water)")
    parser.add_argument("--limit", type=float, default=1500.0, help="simulated seconds allowed per run")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a vehicle parameter for both runs, e.g. COMPASS_OFS_X=-120 (a calibration)")
    parser.add_argument("--frame-steps", type=int, default=DEFAULT_FRAME_STEPS,
                        help=f"10 ms physics steps per lockstep frame (mavboat sitl --lockstep-ms / 10; "
                             f"default {DEFAULT_FRAME_STEPS}, as mavboat sitl)")
    args = parser.parse_args(argv)
    params = {name: float(value) for name, value in (item.split("=", 1) for item in args.param)}
    scenario = load_scenario(args.scenario) if args.scenario else Scenario.default()
    print(f"Lake Vicchio mission, 5 cycles, hold 5 s, radius 2 m; scenario {args.scenario or 'calm (default)'}; "
          f"lockstep frames of {args.frame_steps * 10} ms")
    results = {label: sail(est, nav, scenario, args.limit, params, args.frame_steps)
               for label, est, nav in CONFIGURATIONS}
    for label, result in results.items():
        report(label, result)
    reference_label = CONFIGURATIONS[0][0]
    reference = results[reference_label]
    for label, result in list(results.items())[1:]:
        if reference["cycles_s"] and result["cycles_s"]:
            ratio = statistics.fmean(result["cycles_s"]) / statistics.fmean(reference["cycles_s"])
            print(f"  {label} / {reference_label}: time per cycle x{ratio:.2f}, cross-track RMS "
                  f"x{result['cross_track_rms_m'] / reference['cross_track_rms_m']:.2f}, heading error RMS "
                  f"x{result['heading_rms_deg'] / reference['heading_rms_deg']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
