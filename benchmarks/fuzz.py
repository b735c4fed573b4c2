"""Fuzz the vehicle: a million hostile frames and conversations, the invariants checked, the loop rate held.

    python benchmarks/fuzz.py [--frames 1000000] [--seed 16] [--flood-s 10] [--coverage-runs 20000]

Three parts, each printing its figures:

1. a random campaign of ``--frames`` datagrams (noise, hostile fields in every handled type,
   protocol conversations with a hostile turn, mutated valid frames) into a real vehicle on
   an in-memory link (benchmarks.fuzz_target): frames tried, crashes, invariant violations;
2. the loop rate at the vehicle's 100 Hz pace without traffic and under a flood of the same
   frames (as much as the link's socket buffer holds), as a ratio: the per-pass link budget
   (mavboat.link.endpoint.MESSAGES_PER_RECEIVE) is what holds it;
3. ``--coverage-runs`` inputs of the coverage-guided fuzzer (atheris, libFuzzer), started from
   the corpus in benchmarks/fuzz_corpus (benchmarks/fuzz_coverage.py), when atheris is installed.

Exit status 0 when there was no crash and no violation.
"""

from __future__ import annotations

import argparse
import itertools
import logging
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks import fuzz_frames  # noqa: E402
from benchmarks.fuzz_target import FuzzTarget  # noqa: E402
from benchmarks.link_rig import STEP_S  # noqa: E402
from mavboat.mavlink import mavlink  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "benchmarks" / "fuzz_corpus"
HANDLED = ("HEARTBEAT", "COMMAND_LONG", "COMMAND_INT", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM",
           "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL", "MISSION_ACK",
           "MISSION_SET_CURRENT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "SET_MODE",
           "MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE", "REQUEST_DATA_STREAM", "SET_POSITION_TARGET_GLOBAL_INT",
           "FILE_TRANSFER_PROTOCOL", "SETUP_SIGNING", "RADIO_STATUS")
"""The message types the vehicle subscribes to: the hostile-field frames aim at these."""
SOCKET_BUFFER_DATAGRAMS = 2000
"""Datagrams a link holds unread during the flood (a UDP socket's buffer); the rest is dropped."""


def hostile_stream(rng: random.Random, param_names: list[str], seeds: list[bytes]):
    """The campaign's mix, without end: 15 % noise, 35 % hostile fields, 35 % conversations, 15 % mutations."""
    classes = handled_classes()
    sources = (fuzz_frames.noise(rng), fuzz_frames.field_frames(rng, classes),
               fuzz_frames.sequences(rng, param_names), fuzz_frames.mutated(rng, seeds))
    weights = (0.15, 0.35, 0.35, 0.15)
    while True:
        source = rng.choices(sources, weights)[0]
        for _ in range(rng.randrange(1, 20)):
            yield next(source)


def handled_classes() -> list[type]:
    """The message classes of HANDLED, in its order (a corpus record's selector picks one)."""
    return [mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{name}")] for name in HANDLED]


def corpus_frames() -> list[bytes]:
    """The datagrams of the corpus in benchmarks/fuzz_corpus (seeds of the mutations)."""
    classes = handled_classes()
    frames = [d for path in sorted(CORPUS.glob("*")) for d in fuzz_frames.records_to_datagrams(path.read_bytes(), classes)]
    if not frames:
        raise FileNotFoundError(f"no fuzzing corpus in {CORPUS}")
    return frames


def campaign(frames: int, seed: int, state_dir: Path) -> dict:
    """Part 1: ``frames`` datagrams into a fresh vehicle; what it survived."""
    target = FuzzTarget(state_dir)
    try:
        stream = hostile_stream(random.Random(seed), target.vehicle.params.names(), corpus_frames())
        started = time.perf_counter()
        target.feed(itertools.islice(stream, frames))
        elapsed = time.perf_counter() - started
        return {"frames": target.datagrams, "crashes": target.crashes, "violations": target.violations,
                "seconds": elapsed, "bad": target.vehicle.router.endpoints[0].stats.bad,
                "received": target.vehicle.router.endpoints[0].stats.received,
                "dropped": target.vehicle.router.sequences.counts}
    finally:
        target.close()


def paced_loop(seconds: float, flood: bool, seed: int, state_dir: Path) -> dict:
    """Part 2: steps at the vehicle's 100 Hz pace for ``seconds``; with ``flood``, the link kept full."""
    target = FuzzTarget(state_dir)
    up = target.rig.links[0].up
    stream = hostile_stream(random.Random(seed), target.vehicle.params.names(), corpus_frames())
    steps, step_s = 0, []
    handled_before = target.vehicle.router.endpoints[0].stats.received
    try:
        start = next_tick = time.perf_counter()
        while (now := time.perf_counter()) - start < seconds:
            if now < next_tick:
                time.sleep(next_tick - now)
            next_tick += STEP_S
            if flood:
                while up.in_flight < SOCKET_BUFFER_DATAGRAMS:
                    up.put(next(stream))
            began = time.perf_counter()
            target.rig.step()
            step_s.append(time.perf_counter() - began)
            steps += 1
        elapsed = time.perf_counter() - start
        handled = target.vehicle.router.endpoints[0].stats.received - handled_before
        return {"rate_hz": steps / elapsed, "mean_step_s": statistics.fmean(step_s), "max_step_s": max(step_s),
                "messages_per_s": handled / elapsed, "crashes": target.crashes, "violations": target.violations}
    finally:
        target.close()


def coverage_guided(runs: int, seed: int) -> dict | None:
    """Part 3: the coverage-guided fuzzer in its own process; None when atheris is not installed."""
    try:
        import atheris  # noqa: F401
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as grown, tempfile.TemporaryDirectory() as state:
        done = subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "fuzz_coverage.py"), f"-runs={runs}", f"-seed={seed}",
             "-max_len=2048", "-print_final_stats=1", grown, str(CORPUS)],
            capture_output=True, text=True, cwd=ROOT, env={**os.environ, "MAVBOAT_FUZZ_STATE_DIR": state})
    output = done.stdout + done.stderr
    executed = re.search(r"stat::number_of_executed_units:\s*(\d+)", output)
    coverage = re.findall(r"cov: (\d+)", output)
    return {"runs": int(executed.group(1)) if executed else 0, "status": done.returncode,
            "coverage": int(coverage[-1]) if coverage else 0,
            "crash": None if done.returncode == 0 else output[-1500:]}


def main(argv: list[str] | None = None) -> int:
    """Run the three parts and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=16)
    parser.add_argument("--flood-s", type=float, default=10.0, help="seconds of each paced run (0: none)")
    parser.add_argument("--coverage-runs", type=int, default=20_000, help="coverage-guided inputs (0: none)")
    args = parser.parse_args(argv)
    boat_logger = logging.getLogger("mavboat")
    level = boat_logger.level
    boat_logger.setLevel(logging.CRITICAL + 1)  # the boat's thousands of refusals, unprinted
    try:
        return _run(args)
    finally:
        boat_logger.setLevel(level)  # a caller in the same process (a test) gets its logs back


def _run(args: argparse.Namespace) -> int:
    """The three parts, printed as they finish; 1 when anything broke."""
    scratch = Path("/dev/shm") if Path("/dev/shm").is_dir() else None  # fsync is free there
    failed = False
    with tempfile.TemporaryDirectory(dir=scratch) as state:
        result = campaign(args.frames, args.seed, Path(state) / "campaign")
        failed |= bool(result["crashes"] or result["violations"])
        print(f"random campaign: {result['frames']} datagrams tried ({result['received']} messages decoded, "
              f"{result['bad']} undecodable runs, {result['dropped'].repeated + result['dropped'].late} "
              f"dropped as repeated or late) in {result['seconds']:.1f} s; "
              f"crashes {len(result['crashes'])}, invariant violations {len(result['violations'])}")
        for problem, count in Counter(result["crashes"] + result["violations"]).most_common(10):
            print(f"  {count:6d} x {problem}")
        if args.flood_s > 0:
            quiet = paced_loop(args.flood_s, False, args.seed, Path(state) / "quiet")
            flooded = paced_loop(args.flood_s, True, args.seed, Path(state) / "flood")
            failed |= bool(flooded["crashes"] or flooded["violations"])
            print(f"loop at 100 Hz for {args.flood_s:g} s: without traffic {quiet['rate_hz']:.1f} Hz "
                  f"(step {quiet['mean_step_s'] * 1e3:.2f} ms mean, {quiet['max_step_s'] * 1e3:.2f} max)")
            print(f"  under a flood ({flooded['messages_per_s']:.0f} hostile messages handled per second): "
                  f"{flooded['rate_hz']:.1f} Hz (step {flooded['mean_step_s'] * 1e3:.2f} ms mean, "
                  f"{flooded['max_step_s'] * 1e3:.2f} max), {flooded['rate_hz'] / quiet['rate_hz']:.3f} x the rate "
                  f"without traffic")
    if args.coverage_runs > 0:
        sys.stdout.flush()  # the figures so far, before the child's minutes
        guided = coverage_guided(args.coverage_runs, args.seed)
        if guided is None:
            print("coverage-guided: atheris is not installed (pip install atheris)")
        else:
            failed |= guided["crash"] is not None
            print(f"coverage-guided (atheris): {guided['runs']} inputs, coverage {guided['coverage']} edges, "
                  f"{'no crash' if guided['crash'] is None else 'CRASH:'}")
            if guided["crash"]:
                print(guided["crash"])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
