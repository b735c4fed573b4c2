"""`python -m sitl`: run the physics process against a vehicle's HIL port.

Bad arguments, a bad scenario, a link or a log that cannot be opened print one line,
`sitl: error: <what>`, and exit with 2. SIGINT and SIGTERM stop the run with exit status 0.
"""

import argparse
import dataclasses
import logging
import math
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import NoReturn

from sitl.hil import DEFAULT_FRAME_STEPS, HilRunner, StopRequested, open_link
from sitl.scenario import DEFAULT_SCENARIO_PATH, Scenario, ScenarioError, load_scenario, parse_scenario
from sitl.simulation import Simulation
from sitl.tlog import SimulatorLog
from sitl.udp_link import UdpLink

logger = logging.getLogger("sitl")


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _values_attached(argv: list[str]) -> list[str]:
    """``--home -33.8,151,0,0`` read as ``--home=-33.8,151,0,0`` (argparse takes ``-3...`` for an option)."""
    out: list[str] = []
    for token in argv:
        starts_negative = len(token) > 1 and token[0] == "-" and (token[1].isdigit() or token[1] == ".")
        if starts_negative and out and out[-1].startswith("--") and "=" not in out[-1]:
            out[-1] += "=" + token
        else:
            out.append(token)
    return out


def _parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="sitl", description="mavboat physics process (PX4 HIL MAVLink, lockstep).")
    parser.add_argument("--connect", required=True, metavar="URL",
                        help="the vehicle's HIL port: udpout:HOST:PORT or udpin:HOST:PORT")
    parser.add_argument("--truth", metavar="URL", help="pymavlink URL for ground truth (HIL_STATE_QUATERNION)")
    parser.add_argument("--scenario", metavar="FILE", help=f"scenario TOML (default {DEFAULT_SCENARIO_PATH.name})")
    parser.add_argument("--home", metavar="LAT,LON,ALT,HEADING", help="start pose overriding [start] (deg, m)")
    parser.add_argument("--speedup", type=float, default=1.0, help="1 = real time, 0 = as fast as lockstep allows")
    parser.add_argument("--seed", type=int, help="random seed, overriding the scenario's")
    parser.add_argument("--sysid", type=int, default=1, help="MAVLink system id (default 1)")
    parser.add_argument("--log", metavar="FILE", type=Path,
                        help="record the HIL traffic and the truth in this new .tlog (sitl.tlog)")
    parser.add_argument("--log-epoch", type=float, metavar="UNIX_S",
                        help="UNIX time of simulation time 0 for the log's stamps (default: now)")
    parser.add_argument("--log-max-mb", type=float, default=2048.0, metavar="MB",
                        help="size at which the log stops (default 2048)")
    parser.add_argument("--frame-steps", type=int, default=DEFAULT_FRAME_STEPS,
                        help=f"physics steps per lockstep frame (default {DEFAULT_FRAME_STEPS}: {DEFAULT_FRAME_STEPS * 10} ms)")
    return parser


def _fail(message: str) -> NoReturn:
    sys.stderr.write(f"sitl: error: {message}\n")
    raise SystemExit(2)


def _scenario(args: argparse.Namespace) -> Scenario:
    scenario = load_scenario(args.scenario) if args.scenario else Scenario.default()
    if args.home is not None:
        parts = args.home.split(",")
        if len(parts) != 4:
            _fail(f"--home: expected LAT,LON,ALT,HEADING, got {args.home!r}")
        try:
            lat, lon, alt, heading = (float(part) for part in parts)
        except ValueError:
            _fail(f"--home: not four numbers: {args.home!r}")
        start = parse_scenario(
            {"start": {"lat_deg": lat, "lon_deg": lon, "alt_m": alt, "heading_deg": heading}}, "--home"
        ).start
        scenario = dataclasses.replace(scenario, start=start)
    return scenario


def _stop(signum: int, frame: FrameType | None) -> None:
    raise StopRequested(signal.Signals(signum).name)


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, open the links and run until stopped; returns the exit status."""
    args = _parser().parse_args(_values_attached(sys.argv[1:] if argv is None else argv))
    if not (math.isfinite(args.speedup) and args.speedup >= 0.0):
        _fail(f"--speedup must be a finite number >= 0, got {args.speedup}")
    if args.seed is not None and args.seed < 0:
        _fail(f"--seed must be >= 0, got {args.seed}")
    if not 1 <= args.frame_steps <= 10:
        _fail(f"--frame-steps must be within 1..10, got {args.frame_steps}")
    if not 1 <= args.sysid <= 255:
        _fail(f"--sysid must be within 1..255, got {args.sysid}")
    if not (math.isfinite(args.log_max_mb) and args.log_max_mb > 0.0):
        _fail(f"--log-max-mb must be a finite number > 0, got {args.log_max_mb}")
    if args.log_epoch is not None and not math.isfinite(args.log_epoch):
        _fail(f"--log-epoch must be a finite number, got {args.log_epoch}")
    try:
        scenario = _scenario(args)
    except ScenarioError as exc:
        _fail(str(exc))
    logging.basicConfig(level=logging.INFO, format="sitl: %(message)s")
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    links = []
    log = None
    try:
        try:
            vehicle = UdpLink.open(args.connect)
            links.append(vehicle)
        except (OSError, ValueError) as exc:
            _fail(f"cannot open link: {exc}")
        truth = None
        if args.truth:
            try:
                truth = open_link(args.truth, args.sysid)
            except Exception as exc:  # pymavlink raises socket, serial and value errors alike
                _fail(f"--truth {args.truth}: {exc}")
            links.append(truth)
        if args.log is not None:
            epoch = time.time() if args.log_epoch is None else args.log_epoch
            try:
                log = SimulatorLog(args.log, epoch, int(args.log_max_mb * 1024 * 1024))
            except OSError as exc:
                _fail(f"--log {args.log}: {exc.strerror or exc}")
        sim = Simulation(scenario, seed=args.seed)
        seed = scenario.seed if args.seed is None else args.seed
        logger.info("HIL on %s, seed %d, speedup %g", args.connect, seed, args.speedup)
        HilRunner(sim, vehicle, truth, args.speedup, args.sysid, frame_steps=args.frame_steps, log=log).run()
    except (StopRequested, KeyboardInterrupt):
        return 0
    finally:
        if log is not None:
            log.close()
        for link in links:
            link.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
