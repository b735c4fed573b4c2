"""The ``mavboat`` command line.

``mavboat sitl`` starts the simulated boat for a ground station; ``mavboat plot`` and
``mavboat replay`` read a run's logs back. Every problem with the options is one line
naming it and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import logging
import math
import re
import sys
from pathlib import Path

from mavboat import __version__
from mavboat.launcher import DEFAULT_LOCKSTEP_MS, DEFAULT_OUTPUTS, LaunchError, SitlOptions, run_sitl
from mavboat.state import HOME_ALT_MAX_M, HOME_ALT_MIN_M

NEGATIVE_VALUE = re.compile(r"-\.?\d")
"""A token that starts like a negative number (``-33.79,151.0,0,0``): a value, never an option."""


def attach_negative_values(argv: list[str]) -> list[str]:
    """``--opt -33.79,...`` as ``--opt=-33.79,...``: argparse would read the value as an option."""
    joined: list[str] = []
    for token in argv:
        if NEGATIVE_VALUE.match(token) and joined and joined[-1].startswith("--") and "=" not in joined[-1]:
            joined[-1] = f"{joined[-1]}={token}"
        else:
            joined.append(token)
    return joined


class UsageError(Exception):
    """A bad option; the message is what the user sees."""


def parse_home(text: str) -> tuple[float, float, float, float]:
    """``LAT,LON,ALT,HEADING`` in degrees, metres, degrees; UsageError when malformed or impossible."""
    parts = text.split(",")
    if len(parts) != 4:
        raise UsageError(f"--home {text!r}: expected LAT,LON,ALT,HEADING")
    try:
        lat, lon, alt, heading = (float(p) for p in parts)
    except ValueError:
        raise UsageError(f"--home {text!r}: every field must be a number") from None
    if not all(math.isfinite(v) for v in (lat, lon, alt, heading)):
        raise UsageError(f"--home {text!r}: every field must be finite")
    if not -90.0 < lat < 90.0:
        raise UsageError(f"--home: latitude {lat} must lie strictly between -90 and 90 (no heading at a pole)")
    if not -180.0 <= lon <= 180.0:
        raise UsageError(f"--home: longitude {lon} outside -180..180")
    if not HOME_ALT_MIN_M <= alt <= HOME_ALT_MAX_M:
        raise UsageError(f"--home: altitude {alt} m is not a lake's")
    return lat, lon, alt, heading % 360.0


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of printing usage and exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser for every sub-command."""
    parser = _Parser(prog="mavboat", description="MAVLink autopilot for small fishing boats")
    parser.add_argument("--version", action="version", version=f"mavboat {__version__}")
    parser.add_argument("--log-level", default="INFO", choices=("DEBUG", "INFO", "WARNING", "ERROR"))
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sitl = sub.add_parser("sitl", help="run the boat in the built-in simulator for a ground station")
    sitl.add_argument("--home", default=None, help="start LAT,LON,ALT,HEADING (default: the seed's Home on Lake Vicchio)")
    sitl.add_argument("--speedup", type=float, default=1.0, help="1 = real time, 0 = as fast as lockstep allows")
    sitl.add_argument("--scenario", type=Path, default=None, help="scenario TOML (current, wind, faults, seed)")
    sitl.add_argument("--out", action="append", default=None, metavar="URL",
                      help="ground-station endpoint (repeatable), e.g. udpout:127.0.0.1:14550, udpin:0.0.0.0:14551, "
                           "tcpin:0.0.0.0:5760, /dev/ttyUSB0,57600; default: UDP 14550 and 14540 on 127.0.0.1")
    sitl.add_argument("--truth", default=None, metavar="URL", help="where the simulator publishes ground truth")
    sitl.add_argument("--state-dir", type=Path, default=Path("state"), help="where parameters and missions persist")
    sitl.add_argument("--sysid", type=int, default=1, help="MAVLink system id (1-255)")
    sitl.add_argument("--seed", type=int, default=None, help="random seed (overrides the scenario's)")
    sitl.add_argument("--lockstep-ms", type=int, default=DEFAULT_LOCKSTEP_MS, choices=(10, 20, 30, 40, 50),
                      help=f"simulated time per lockstep exchange with the simulator (default {DEFAULT_LOCKSTEP_MS} ms)")
    sitl.add_argument("--log-dir", type=Path, default=None,
                      help="where each run's log folder goes (default: STATE_DIR/logs)")

    params = sub.add_parser("params", help="show, load or save the persisted parameters (boat not running), "
                                           "or write the parameter reference (doc)")
    params.add_argument("action", choices=("show", "load", "save", "doc"))
    params.add_argument("file", nargs="?", type=Path,
                        help="the .parm / .param / QGC file to load or save; for doc, the markdown file (default stdout)")
    params.add_argument("--state-dir", type=Path, default=Path("state"))
    params.add_argument("--format", choices=("parm", "qgc"), default=None,
                        help="file format for save (default: qgc for *.params, else parm)")
    params.add_argument("--sysid", type=int, default=1, help="vehicle id written in a QGC file")
    _add_log_commands(sub)
    _add_signing_command(sub)
    _add_run_command(sub)
    _add_tune_command(sub)
    return parser


# ---------------------------------------------------------------- tuning a hull (issue 14)
def _add_tune_command(sub) -> None:
    """The ``tune`` sub-command."""
    tune = sub.add_parser("tune", help="sail a tuning run (--connect), or identify the hull from its log and "
                                       "print the heading and speed gains it implies")
    tune.add_argument("log", type=Path, nargs="?", metavar="LOG", help=_LOG_HELP)
    tune.add_argument("--connect", default=None, metavar="URL",
                      help="drive the tuning run on the boat at URL (e.g. udp:127.0.0.1:14550) in MANUAL instead")
    tune.add_argument("--write", type=Path, nargs="?", const=Path(), default=None, metavar="FILE",
                      help="save the parameters as a .param file for MAVProxy 'param load' or 'mavboat params load' "
                           "(default: RUN/tune.param)")
    tune.add_argument("--cruise-speed", type=float, default=None, metavar="M_S",
                      help="CRUISE_SPEED the gains are derived for (default: the parameter's default)")


def run_tune(args: argparse.Namespace) -> int:
    """The ``tune`` sub-command."""
    if (args.log is None) == (args.connect is None):
        raise UsageError("tune: give either LOG (analyse a tuning run) or --connect URL (sail one)")
    if args.connect is not None:
        from mavboat.tuning.driver import TuningAborted, run_over_mavlink
        from mavboat.tuning.plan import TuningPlan

        try:
            run_over_mavlink(args.connect, TuningPlan())
        except TuningAborted as exc:
            raise UsageError(str(exc)) from None
        return 0
    from mavboat.tuning.analysis import TuningError, tune_log
    from mavboat.tuning.report import TUNE_FILE_NAME, format_report, write_param_file

    if args.cruise_speed is not None and not 0.0 < args.cruise_speed < 10.0:
        raise UsageError(f"--cruise-speed {args.cruise_speed}: must be a boat's speed in m/s")
    try:
        result = _read_log(lambda: tune_log(args.log, args.cruise_speed))
    except TuningError as exc:
        raise UsageError(str(exc)) from None
    print(format_report(result), end="")
    if args.write is not None:
        from mavboat.logs.run_folder import find_run_files

        path = args.write if args.write != Path() else find_run_files(args.log).folder / TUNE_FILE_NAME
        try:
            write_param_file(path, result)
        except OSError as exc:
            raise UsageError(f"--write {path}: {exc}") from None
        print(f"parameters written to {path} (MAVProxy: param load {path.name})")
    return 0


# ---------------------------------------------------------------- the real boat (issue 15)
def _add_run_command(sub) -> None:
    """The ``run`` sub-command."""
    run = sub.add_parser("run", help="run the boat on its own GPS, IO board and radios (a hardware file)")
    run.add_argument("--config", type=Path, required=True, metavar="BOAT_TOML",
                     help="the hardware file: [gps], [io] and [[link]] (see docs/hardware.md)")
    run.add_argument("--state-dir", type=Path, default=Path("state"), help="where parameters and missions persist")
    run.add_argument("--log-dir", type=Path, default=None,
                     help="where each run's log folder goes (default: STATE_DIR/logs)")
    run.add_argument("--sysid", type=int, default=1, help="MAVLink system id (1-255)")


def run_boat_command(args: argparse.Namespace) -> int:
    """The ``run`` sub-command."""
    from mavboat.hardware_launcher import RunOptions, run_boat

    if not 1 <= args.sysid <= 255:
        raise UsageError(f"--sysid {args.sysid}: must be 1-255")
    return run_boat(RunOptions(args.config, args.state_dir, args.log_dir, args.sysid))


# ---------------------------------------------------------------- signing key (issue 16)
def _add_signing_command(sub) -> None:
    """The ``signing`` sub-command."""
    signing = sub.add_parser("signing", help="set, clear or show the MAVLink signing key (boat not running)")
    signing.add_argument("action", choices=("set", "clear", "show"))
    signing.add_argument("passphrase", nargs="?", default=None,
                         help="for set: the passphrase (as MAVProxy's 'signing setup'); without one, a random one is made and printed")
    signing.add_argument("--state-dir", type=Path, default=Path("state"))


def run_signing(args: argparse.Namespace) -> int:
    """The ``signing`` sub-command: what was done on stdout."""
    from mavboat.signing_command import SigningCommandError, clear_key, set_key, show_key

    try:
        if args.action == "set":
            print(set_key(args.state_dir, args.passphrase))
        elif args.action == "clear":
            print(clear_key(args.state_dir))
        else:
            print(show_key(args.state_dir))
    except SigningCommandError as exc:
        raise UsageError(str(exc)) from None
    return 0


# ---------------------------------------------------------------- run logs (issue 5)
_LOG_HELP = "a .tlog, a .statelog, a run folder, or a folder of runs (its newest; a state dir works too)"


def _add_log_commands(sub) -> None:
    """The ``plot`` and ``replay`` sub-commands."""
    plot = sub.add_parser("plot", help="draw a run's figures and its summary from its logs")
    plot.add_argument("log", type=Path, metavar="LOG", help=_LOG_HELP)
    plot.add_argument("-o", "--output", type=Path, default=None, metavar="DIR",
                      help="folder for the PNG figures and summary (default: RUN/plots)")
    replay = sub.add_parser("replay", help="feed a run's recorded sensor data through the estimators again")
    replay.add_argument("log", type=Path, metavar="LOG", help=_LOG_HELP)
    replay.add_argument("-o", "--output", type=Path, default=None, metavar="DIR",
                        help="folder for the replayed state log (default: RUN/replay)")
    replay.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter to replay with instead of the logged one (repeatable)")


def run_plot(args: argparse.Namespace) -> int:
    """The ``plot`` sub-command: figures and summary; the summary also on stdout."""
    from mavboat.logs.progress import ProgressBar
    from mavboat.plot import plot_log

    progress = ProgressBar("reading")
    try:
        result = _read_log(lambda: plot_log(args.log, args.output, progress))
    finally:
        progress.finish()
    print(result.text, end="")
    drawn = ", ".join(str(p) for p in result.figures.values()) or "none (the log holds nothing to draw)"
    print(f"\nfigures: {drawn}")
    print(f"summary: {result.summary_html}")
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """The ``replay`` sub-command: the replay's comparison on stdout."""
    from mavboat.logs.progress import ProgressBar
    from mavboat.replay import ReplayError, parse_param_override, replay_log, replay_report

    try:
        overrides = dict(parse_param_override(text) for text in args.param)
    except ReplayError as exc:
        raise UsageError(str(exc)) from None
    progress = ProgressBar("replaying")
    try:
        result = _read_log(lambda: replay_log(args.log, args.output, overrides, progress))
    except ReplayError as exc:
        raise UsageError(str(exc)) from None
    finally:
        progress.finish()
    print(replay_report(result), end="")
    return 0


def _read_log(action):
    """Run ``action``; a missing or unreadable log becomes a UsageError naming it."""
    from mavboat.logs.run_folder import LogNotFoundError
    from mavboat.logs.state_log import StateLogError

    try:
        return action()
    except (LogNotFoundError, StateLogError) as exc:
        raise UsageError(str(exc)) from None


def sitl_options(args: argparse.Namespace) -> SitlOptions:
    """Check the ``sitl`` options and turn them into SitlOptions."""
    if not math.isfinite(args.speedup) or args.speedup < 0:
        raise UsageError(f"--speedup {args.speedup}: must be 0 (as fast as possible) or a positive factor")
    if not 1 <= args.sysid <= 255:
        raise UsageError(f"--sysid {args.sysid}: must be 1-255")
    if args.scenario is not None and not args.scenario.is_file():
        raise UsageError(f"--scenario {args.scenario}: no such file")
    # Without --home the scenario's [start] stands (by default the seed's Home on Lake Vicchio).
    home = parse_home(args.home) if args.home is not None else None
    return SitlOptions(
        home=home, speedup=args.speedup, scenario=args.scenario,
        outputs=tuple(args.out) if args.out else DEFAULT_OUTPUTS, truth=args.truth,
        state_dir=args.state_dir, sysid=args.sysid, seed=args.seed, frame_steps=args.lockstep_ms // 10, log_dir=args.log_dir,
    )


def run_params(args: argparse.Namespace) -> int:
    """The ``params`` sub-command."""
    from mavboat import param_files

    if args.action == "show":
        return param_files.show(args.state_dir)
    if args.action == "doc":
        return write_param_doc(args.file)
    if args.file is None:
        raise UsageError(f"params {args.action}: a file is needed")
    if args.action == "load":
        if not args.file.is_file():
            raise UsageError(f"params load: {args.file}: no such file")
        return param_files.load(args.state_dir, args.file)
    fmt = args.format or ("qgc" if args.file.suffix == ".params" else "parm")
    return param_files.save(args.state_dir, args.file, fmt, args.sysid)


def write_param_doc(path: Path | None) -> int:
    """The ``params doc`` action: the parameter reference to ``path``, or to stdout without one."""
    from mavboat.param_docs import parameter_reference
    from mavboat.parameters import declared_params

    text = parameter_reference(declared_params())
    if path is None:
        print(text, end="")
    else:
        path.write_text(text, encoding="utf-8")
        print(f"parameter reference written to {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mavboat`` script; returns the exit status."""
    try:
        args = build_parser().parse_args(attach_negative_values(sys.argv[1:] if argv is None else argv))
        logging.basicConfig(level=args.log_level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
        if args.command == "sitl":
            return run_sitl(sitl_options(args))
        if args.command == "params":
            return run_params(args)
        if args.command == "plot":
            return run_plot(args)
        if args.command == "replay":
            return run_replay(args)
        if args.command == "signing":
            return run_signing(args)
        if args.command == "run":
            return run_boat_command(args)
        if args.command == "tune":
            return run_tune(args)
    except UsageError as exc:
        print(f"mavboat: error: {exc}", file=sys.stderr)
        return 2
    except LaunchError as exc:
        print(f"mavboat: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0
