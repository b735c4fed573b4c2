"""Mission uploads and downloads over a radio that loses 30 %, repeats and reorders, against a clean one.

    python benchmarks/lossy_link.py [--transfers 100] [--items 50] [--max-tries N]

The vehicle is the real one on an emulated SiK-like link (50 ms each way, 10 ms jitter,
5760 B/s with a 4 kB queue; benchmarks.radio), the ground station retries as the protocol
says (benchmarks.ground_station). Prints the failures and the link time per upload and per
download, lossy against lossless in the same run (the ratio is what carries over), and the
wall time per transfer. ``--max-tries 5`` gives up as QGC and MAVSDK do, after five sends
of one message: at this loss that fails most long uploads.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.ground_station import GroundStation, RetryPolicy, TransferFailed, drive  # noqa: E402
from benchmarks.link_rig import LinkRig  # noqa: E402
from benchmarks.radio import LOSSLESS, LOSSY, survey_mission  # noqa: E402
from mavboat.link.emulator import Impairments  # noqa: E402

TRANSFER_LIMIT_S = 120.0
"""Link time after which one transfer counts as failed."""


def transfers(impairments: Impairments, count: int, items: int, retry: RetryPolicy, seed: int) -> dict:
    """``count`` uploads, each followed by a download checked against it; times in link seconds."""
    upload_s, download_s, failures = [], [], []
    wall_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as state_dir:
        rig = LinkRig(Path(state_dir), [(impairments, impairments)], seed=seed)
        station = GroundStation(rig.ground[0], rig.clock.now_s, retry)
        try:
            for index in range(count):
                mission = survey_mission(items, offset=index)
                for kind, operation, times in (("upload", station.upload_mission(mission), upload_s),
                                               ("download", station.download_mission(), download_s)):
                    start = rig.now_s
                    (result,) = drive(rig.step, [station], [operation], TRANSFER_LIMIT_S, rig.clock.now_s)
                    if isinstance(result, TransferFailed):
                        failures.append(f"{kind} {index}: {result}")
                    elif kind == "download" and [(m.x, m.y) for m in result[1:]] != [(i.x, i.y) for i in mission[1:]]:
                        failures.append(f"download {index}: not the mission uploaded")
                    else:
                        times.append(rig.now_s - start)
        finally:
            rig.close()
    return {"upload_s": upload_s, "download_s": download_s, "failures": failures,
            "wall_s": time.perf_counter() - wall_start, "count": count}


def _mean(values: list[float]) -> float:
    return statistics.fmean(values) if values else float("nan")


def main(argv: list[str] | None = None) -> int:
    """Run both cases and print the figures; 0 when the lossy case had no failure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transfers", type=int, default=100, help="uploads (each followed by a download) on the lossy link")
    parser.add_argument("--baseline-transfers", type=int, default=10, help="the same on the lossless link")
    parser.add_argument("--items", type=int, default=50, help="mission items, home included")
    parser.add_argument("--max-tries", type=int, default=None, help="give up after this many sends of one message")
    parser.add_argument("--seed", type=int, default=16)
    args = parser.parse_args(argv)
    logging.getLogger("mavboat").setLevel(logging.ERROR)  # the boat's own timed-out uploads are counted, not printed
    retry = RetryPolicy(max_tries=args.max_tries)
    clean = transfers(LOSSLESS, args.baseline_transfers, args.items, retry, args.seed)
    lossy = transfers(LOSSY, args.transfers, args.items, retry, args.seed)
    print(f"mission transfers of {args.items} items, ground station retry {retry}")
    print("  link: 50 ms each way, 10 ms jitter, 5760 B/s; lossy: 30 % lost each way, 10 % repeated, 10 % reordered")
    for name, run in (("lossless", clean), ("lossy", lossy)):
        print(f"  {name:8}  {run['count']:4d} uploads+downloads  failures {len(run['failures']):3d}  "
              f"upload {_mean(run['upload_s']):6.2f} s (max {max(run['upload_s'], default=0):6.2f})  "
              f"download {_mean(run['download_s']):6.2f} s (max {max(run['download_s'], default=0):6.2f})  "
              f"wall {run['wall_s'] / max(run['count'], 1):.2f} s per pair")
    print(f"  lossy / lossless: upload {_mean(lossy['upload_s']) / _mean(clean['upload_s']):.2f} x, "
          f"download {_mean(lossy['download_s']) / _mean(clean['download_s']):.2f} x (link time)")
    for failure in (clean["failures"] + lossy["failures"])[:10]:
        print(f"  failed: {failure}")
    return 0 if not lossy["failures"] and not clean["failures"] else 1


if __name__ == "__main__":
    sys.exit(main())
