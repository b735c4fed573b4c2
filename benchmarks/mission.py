"""``python benchmarks/mission.py``: the seed's Lake Vicchio mission, default navigator vs the seed's.

Both run in the same scenario with the same seed, in the in-process closed loop (the real
simulator and vehicle, no UDP). From the simulator's truth: time per A-B-C-D cycle, how far
each waypoint was missed (closest true approach while it was the target), cross-track error
along the legs, both with the functions of ``mavboat.metrics`` (the same figures as
``mavboat plot``); the ratios seed / default are printed beside them.
"""

from __future__ import annotations

import argparse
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


def sail(nav_type: int, scenario: Scenario, limit_s: float, params: dict[str, float], frame_steps: int = DEFAULT_FRAME_STEPS) -> dict:
    """Sail the mission once; return what truth says about it."""
    with tempfile.TemporaryDirectory() as state_dir:
        loop = ClosedLoop(Path(state_dir), scenario=scenario, params={**params, "NAV_TYPE": nav_type},
                          frame_steps=frame_steps)
        mission = load_mission_file(EXAMPLE).mission
        loop.vehicle.mission_service.replace(mission)
        loop.wait_ready()
        loop.arm()
        loop.vehicle.modes.set_mode(ModeNumber.AUTO, "benchmark")
        reached: list[tuple[float, int]] = []
        # per leg (cycle, seq): its origin and target, and the true positions while it ran
        legs: dict[tuple[int, int], tuple] = {}
        samples: dict[tuple[int, int], list[tuple[float, float]]] = {}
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
    return {"finished": finished, "duration_s": duration, "cycles_s": cycles, "misses_m": misses,
            "cross_track_rms_m": rms(cross), "cross_track_max_m": max_abs(cross), "reached": len(reached)}


def report(label: str, result: dict) -> None:
    cycles = result["cycles_s"]
    status = "complete" if result["finished"] else "NOT complete"
    print(f"  {label:<8} mission {status} in {result['duration_s']:.0f} s; {result['reached']} items reached")
    if cycles:
        print(f"           time per cycle: mean {statistics.fmean(cycles):.1f} s "
              f"(min {min(cycles):.1f}, max {max(cycles):.1f}, over {len(cycles)} cycles)")
    for name, misses in result["misses_m"].items():
        if misses:
            print(f"           {name} missed by: " + " ".join(f"{m:.2f}" for m in misses) + " m")
    print(f"           cross-track on the legs: RMS {result['cross_track_rms_m']:.2f} m, "
          f"max {result['cross_track_max_m']:.2f} m")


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
    default = sail(0, scenario, args.limit, params, args.frame_steps)
    seed = sail(1, scenario, args.limit, params, args.frame_steps)
    report("default", default)
    report("seed", seed)
    if default["cycles_s"] and seed["cycles_s"]:
        ratio = statistics.fmean(seed["cycles_s"]) / statistics.fmean(default["cycles_s"])
        print(f"  seed / default: time per cycle x{ratio:.2f}, cross-track RMS "
              f"x{seed['cross_track_rms_m'] / default['cross_track_rms_m']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
