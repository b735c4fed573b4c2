"""``mavboat sitl``: the simulator process and the vehicle, started together and stopped together.

The simulator runs as a child process (``python -m sitl``) that dies with its parent;
the vehicle runs here, listening on a loopback HIL port chosen by the system. The run is
recorded (``mavboat.logs``) in a folder of its own under ``--log-dir`` or STATE_DIR/logs.
"""

from __future__ import annotations

import ctypes
import logging
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from mavboat.clock import Clock, SimClock
from mavboat.hal.base import Backend
from mavboat.hal.sitl import HilBackend, HilLink
from mavboat.link.endpoint import Endpoint, LinkError
from mavboat.link.router import Router
from mavboat.logs.sitl_recording import SitlRecording, default_log_root
from mavboat.vehicle import Vehicle, VehicleConfig

logger = logging.getLogger(__name__)

DEFAULT_OUTPUTS = ("udpout:127.0.0.1:14550", "udpout:127.0.0.1:14540")
DEFAULT_LOCKSTEP_MS = 50
"""Simulated time per lockstep exchange (the simulator's DEFAULT_FRAME_STEPS x 10 ms; see sitl.hil)."""
SITL_START_TIMEOUT_S = 20.0
CHILD_POLL_S = 0.2
"""Wall time between two looks at whether the simulator is still running."""
SITL_STOP_TIMEOUT_S = 3.0
_PR_SET_PDEATHSIG = 1


class LaunchError(Exception):
    """A problem that stops the launch; the message is the one line the user sees."""


@dataclass(frozen=True)
class SitlOptions:
    """What ``mavboat sitl`` was asked to do."""

    home: tuple[float, float, float, float] | None
    speedup: float
    scenario: Path | None
    outputs: tuple[str, ...]
    truth: str | None
    state_dir: Path
    sysid: int
    seed: int | None = None
    log_dir: Path | None = None
    frame_steps: int = DEFAULT_LOCKSTEP_MS // 10


def _die_with_parent() -> None:
    """In the child: receive SIGTERM when the parent goes, so no simulator is left behind."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


def sitl_command(options: SitlOptions, hil_port: int, recording: SitlRecording | None = None) -> list[str]:
    """The simulator's command line; with ``recording``, the simulator writes its log into the run folder.

    Every value is attached to its option (``--home=-33.8,...``), so that none can be read as an option.
    """
    values: dict[str, str] = {"connect": f"udpout:127.0.0.1:{hil_port}", "speedup": repr(options.speedup),
                              "sysid": str(options.sysid)}
    if recording is not None:
        values |= {"log": str(recording.simulator_log_path), "log-epoch": repr(recording.anchor_unix_s),
                   "log-max-mb": repr(recording.simulator_log_max_bytes / (1024 * 1024))}
    if options.home is not None:
        values["home"] = ",".join(repr(v) for v in options.home)
    if options.scenario is not None:
        values["scenario"] = str(options.scenario)
    if options.truth:
        values["truth"] = options.truth
    if options.seed is not None:
        values["seed"] = str(options.seed)
    values["frame-steps"] = str(options.frame_steps)
    return [sys.executable, "-m", "sitl"] + [f"--{name}={value}" for name, value in values.items()]


def open_endpoints(urls: tuple[str, ...], sysid: int) -> list[Endpoint]:
    """Open every ground-station endpoint, or raise LaunchError naming the one that failed."""
    endpoints: list[Endpoint] = []
    try:
        for index, url in enumerate(urls):
            endpoints.append(Endpoint.open(url, sysid, 1, index))
    except LinkError as exc:
        for ep in endpoints:
            ep.close()
        raise LaunchError(f"--out {exc}") from None
    return endpoints


def _stop_child(child: subprocess.Popen) -> None:
    if child.poll() is not None:
        return
    child.send_signal(signal.SIGTERM)
    try:
        child.wait(SITL_STOP_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        child.kill()
        child.wait()


def _child_error(child: subprocess.Popen, stderr_file) -> str:
    child.wait()
    stderr_file.seek(0)
    err = stderr_file.read().decode("utf-8", "replace")
    lines = [line for line in err.strip().splitlines() if line.strip()]
    if not lines:
        return f"simulator exited with status {child.returncode}"
    return lines[-1].removeprefix("sitl: error: ")


def run_sitl(options: SitlOptions) -> int:
    """Start simulator and vehicle, serve until SIGINT/SIGTERM, stop both. Returns the exit status."""
    endpoints = open_endpoints(options.outputs, options.sysid)
    try:
        hil = HilLink(options.sysid, 1)
    except OSError as exc:
        for ep in endpoints:
            ep.close()
        raise LaunchError(f"HIL link: {exc}") from None
    hil_port = hil.local_port
    clock = SimClock()
    try:
        recording = _start_recording(options, clock)
    except LaunchError:
        hil.close()
        for ep in endpoints:
            ep.close()
        raise
    # The simulator's stderr goes to a file, not a pipe: a full pipe would stall it.
    child_stderr = tempfile.TemporaryFile()
    child = subprocess.Popen(
        sitl_command(options, hil_port, recording), stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL, stderr=child_stderr, preexec_fn=_die_with_parent,
    )
    stopping = {"signal": None}

    def on_signal(signum, _frame):
        stopping["signal"] = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    vehicle = None
    try:
        if not _wait_first_sample(hil, child, lambda: stopping["signal"] is not None):
            if stopping["signal"] is not None:
                return 0
            raise LaunchError(_child_error(child, child_stderr))
        backend = HilBackend(hil)
        config = VehicleConfig(sysid=options.sysid, state_dir=options.state_dir)
        vehicle = recorded_vehicle(config, clock, backend, endpoints, options.sysid, recording)
        print(f"mavboat: boat {options.sysid} sailing in SITL; ground stations on "
              + ", ".join(options.outputs) + f"; logs in {recording.folder}; Ctrl-C stops",
              file=sys.stderr, flush=True)
        stop = _stop_condition(stopping, child)
        vehicle.run(stop)
        while vehicle.reboot_requested and not stop():
            # MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: a fresh vehicle, its state reloaded from --state-dir,
            # on the same links; the simulated boat stays on the water meanwhile.
            vehicle.release()
            logger.info("rebooting")
            vehicle = recorded_vehicle(config, clock, backend, endpoints, options.sysid, recording)
            vehicle.run(stop)
        if stopping["signal"] is None and child.poll() is not None:
            print(f"mavboat: simulator stopped: {_child_error(child, child_stderr)}", file=sys.stderr)
            return 1
        return 0
    finally:
        _stop_child(child)
        if vehicle is not None:
            vehicle.close()
        else:
            hil.close()
            for ep in endpoints:
                ep.close()
        recording.close()
        child_stderr.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)


# ---------------------------------------------------------------- run logs (issue 5)
def _start_recording(options: SitlOptions, clock: SimClock) -> SitlRecording:
    """The run folder, tlog and state log of this run, and where the simulator's log goes."""
    recorded_options = {
        "home": options.home, "speedup": options.speedup,
        "scenario": str(options.scenario) if options.scenario else None, "outputs": list(options.outputs),
        "truth": options.truth, "state_dir": str(options.state_dir), "sysid": options.sysid, "seed": options.seed,
    }
    return start_recording(options.log_dir, options.state_dir, clock, options.sysid, recorded_options)


def start_recording(log_dir: Path | None, state_dir: Path, clock: Clock, sysid: int,
                    recorded_options: dict) -> SitlRecording:
    """The run folder under ``log_dir`` (or STATE_DIR/logs) with its logs; LaunchError naming the option if unwritable."""
    root = log_dir if log_dir is not None else default_log_root(state_dir)
    try:
        return SitlRecording(root, clock, sysid, recorded_options)
    except OSError as exc:
        flag = "--log-dir" if log_dir is not None else "--state-dir"
        raise LaunchError(f"{flag} {root}: cannot write the run logs: {exc.strerror or exc}") from None


def recorded_vehicle(config: VehicleConfig, clock: Clock, backend: Backend, endpoints: list[Endpoint],
                     sysid: int, recording: SitlRecording) -> Vehicle:
    """A vehicle on a new router, both recorded from their first message."""
    router = Router(endpoints, sysid, 1)
    recording.attach_router(router)
    vehicle = Vehicle(config, clock, backend, router)
    recording.attach(vehicle)
    return vehicle


def _stop_condition(stopping: dict, child: subprocess.Popen) -> Callable[[], bool]:
    """True once a signal came or the simulator has exited; the child is looked at every CHILD_POLL_S of wall time.

    The loop asks after every lockstep frame, thousands of times a second at --speedup 0; a
    waitpid each time would be most of the cost of asking.
    """
    next_poll_s = 0.0

    def stop() -> bool:
        nonlocal next_poll_s
        if stopping["signal"] is not None:
            return True
        now_s = time.monotonic()
        if now_s < next_poll_s:
            return False
        next_poll_s = now_s + CHILD_POLL_S
        return child.poll() is not None

    return stop


def _wait_first_sample(hil: Endpoint, child: subprocess.Popen, stopped) -> bool:
    """Wait until the simulator speaks (True), exits, or the user stops us (False)."""
    deadline = time.monotonic() + SITL_START_TIMEOUT_S
    fd = hil.fd
    while time.monotonic() < deadline:
        if stopped() or child.poll() is not None:
            return False
        readable, _, _ = select.select([fd], [], [], 0.1)
        if readable:
            return True
    raise LaunchError("simulator did not start within %.0f s" % SITL_START_TIMEOUT_S)
