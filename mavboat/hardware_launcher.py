"""``mavboat run --config boat.toml``: the vehicle on the boat's own GPS, IO board and radios.

The same vehicle and loop as ``mavboat sitl``, on the hardware backend and the monotonic
clock, recorded in the same run folders. Before the loop starts, each port must answer
within FIRST_CONTACT_S (a valid NMEA sentence or UBX frame from the GPS, a HEARTBEAT from
the IO board); otherwise the error names the file, the key and the likely cause. Once
running, a port that goes away is announced and the failsafes act; it is reopened when it
comes back. The loop also runs the vehicle's tasks while the IO board is away (no IMU
samples to time them), so telemetry, failsafes and the ground stations carry on.
"""

from __future__ import annotations

import logging
import select
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from mavboat.clock import MonotonicClock
from mavboat.hal.config import BoatConfig, ConfigError, load_config
from mavboat.hal.hardware import BOARD_LOST_TEXT, HardwareBackend, PortOpenError
from mavboat.launcher import LaunchError, recorded_vehicle, start_recording
from mavboat.link.budget import LinkBudget, serial_baud
from mavboat.link.endpoint import Endpoint, LinkError
from mavboat.link.serial_watch import SerialLinkWatch
from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.services.telemetry import DEFAULT_INTERVALS_S, STREAM_GROUPS
from mavboat.state import ActuatorCommand, ImuSample
from mavboat.vehicle import Vehicle, VehicleConfig

logger = logging.getLogger(__name__)

FIRST_CONTACT_S = 3.0
LOOP_WAIT_S = 0.02
"""Longest wait for a port or link: the pace of the tasks while the IO board is away."""
BUDGET_PERIOD_S = 1.0
TELEMETRY_NAMES = tuple(dict.fromkeys([*DEFAULT_INTERVALS_S, *(n for g in STREAM_GROUPS.values() for n in g)]))


@dataclass(frozen=True)
class RunOptions:
    """What ``mavboat run`` was asked to do."""

    config: Path
    state_dir: Path
    log_dir: Path | None = None
    sysid: int = 1


def open_backend(config: BoatConfig, clock: MonotonicClock, sysid: int) -> HardwareBackend:
    """The backend with both ports open and answering; LaunchError naming the file and key otherwise."""
    backend = HardwareBackend(config, clock, sysid)
    for key, port in (("gps.port", config.gps.port), ("io.port", config.io.port)):
        if not port.exists():
            raise LaunchError(f"{config.path}: {key}: {port}: no such device (not plugged in?)")
    try:
        backend.open()
    except PortOpenError as exc:
        key = "gps.port" if exc.port is backend.gps_port else "io.port"
        raise LaunchError(f"{config.path}: {key}: {exc}") from None
    try:
        _await_first_contact(backend, config, clock)
    except LaunchError:
        backend.close()
        raise
    return backend


def _await_first_contact(backend: HardwareBackend, config: BoatConfig, clock: MonotonicClock) -> None:
    deadline = clock.now_s() + FIRST_CONTACT_S
    while clock.now_s() < deadline:
        select.select(backend.fds(), [], [], LOOP_WAIT_S)
        backend.poll()
        backend.write(ActuatorCommand.safe(), False)  # the board hears the computer from the start
        if backend.gps.counts.good and backend.board.last_heartbeat_s is not None:
            return
    if not backend.gps.counts.good:
        kind = "NMEA sentence" if config.gps.protocol == "nmea" else "UBX NAV-PVT frame"
        raise LaunchError(f"{config.path}: gps.baud: no valid {kind} from {config.gps.port} in {FIRST_CONTACT_S:g} s "
                          f"at {config.gps.baud} baud (wrong baud rate, or gps.protocol?)")
    raise LaunchError(f"{config.path}: io.port: no HEARTBEAT from the IO board on {config.io.port} in "
                      f"{FIRST_CONTACT_S:g} s at {config.io.baud} baud (wrong port or io.baud?)")


def open_links(config: BoatConfig, sysid: int) -> list[Endpoint]:
    """Every [[link]], or LaunchError naming the one that failed."""
    endpoints: list[Endpoint] = []
    for index, url in enumerate(config.links):
        try:
            endpoints.append(Endpoint.open(url, sysid, 1, index))
        except LinkError as exc:
            for ep in endpoints:
                ep.close()
            raise LaunchError(f"{config.path}: link[{index}].url: {exc}") from None
    return endpoints


@dataclass(frozen=True)
class SerialLinks:
    """What the loop keeps for the serial ground-station links: their budgets and their watches."""

    budgets: list[LinkBudget]
    watches: list[SerialLinkWatch]


def wire(vehicle: Vehicle, backend: HardwareBackend) -> SerialLinks:
    """Connect what only the hardware has: the lever arm's heading, RTK corrections, radio budgets and watches."""
    state = vehicle.state
    backend.heading_rad = lambda: state.nav.yaw_rad if state.nav is not None and state.nav.attitude_ok else None
    vehicle.router.subscribe("GPS_RTCM_DATA", lambda ep, msg: backend.inject_rtcm(msg.flags, bytes(msg.data[:msg.len])))
    budgets = []
    for ep in vehicle.router.endpoints:
        baud = serial_baud(ep.url)
        if baud is not None:
            budgets.append(LinkBudget(ep, baud, TELEMETRY_NAMES, DEFAULT_INTERVALS_S))
    by_link = {id(b.endpoint): b for b in budgets}

    def on_radio_status(ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        budget = by_link.get(id(ep))
        if budget is not None:
            budget.on_radio_status(msg.txbuf, vehicle.clock.now_s())

    # A SiK radio injects RADIO_STATUS itself, never signed: with a signing key it is still heard, and
    # only ever slows the telemetry on its own link (a stranger could slow it, not steer the boat).
    vehicle.router.subscribe("RADIO_STATUS", on_radio_status, unsigned=True)
    watches = [SerialLinkWatch(budget.endpoint, vehicle.status.send) for budget in budgets]
    return SerialLinks(budgets, watches)


def announce(vehicle: Vehicle, backend: HardwareBackend) -> None:
    """Say what happened to the ports; with the IO board gone, HOLD (its motor is stopped already)."""
    for notice in backend.drain_notices():
        vehicle.status.send(notice.severity, notice.text)
        if notice.text == BOARD_LOST_TEXT and vehicle.state.armed:
            vehicle.modes.set_mode(ModeNumber.HOLD, "IO board lost")


def tick_without_imu(vehicle: Vehicle) -> None:
    """Run the due tasks at the clock's time, as a frame with an IMU sample would."""
    with vehicle.router.batch:
        now_s = vehicle.clock.now_s()
        vehicle.pilot.set_time(now_s)
        vehicle.scheduler.run_due(now_s)


def serve(vehicle: Vehicle, backend: HardwareBackend, links: SerialLinks, should_stop) -> None:
    """The hardware loop: ports, links, the vehicle's frame; until ``should_stop()`` or a reboot request."""
    stats = vehicle.loop_stats
    next_budget_s = 0.0
    while not should_stop() and not vehicle.reboot_requested:
        backend_fds = backend.fds()
        dead = {watch.dead_fd for watch in links.watches}
        link_fds = [fd for fd in vehicle.router.fds() if fd not in dead]
        try:
            readable, _, _ = select.select(backend_fds + link_fds, [], [], LOOP_WAIT_S)
        except InterruptedError:
            continue
        events = backend.poll()
        announce(vehicle, backend)
        if events:
            vehicle.on_events(events)
        if not backend.board_alive and not any(isinstance(e, ImuSample) for e in events):
            tick_without_imu(vehicle)
        link_ready = [fd for fd in readable if fd not in backend_fds]
        if link_ready:
            vehicle.router.poll(link_ready)
        now_s = vehicle.clock.now_s()
        for watch in links.watches:
            watch.check(now_s)
        if now_s >= next_budget_s:
            next_budget_s = now_s + BUDGET_PERIOD_S
            for budget in links.budgets:
                budget.update(now_s)
        wall = time.monotonic()
        if wall - stats.window_start_wall_s >= 1.0:
            stats.roll(wall)


def run_boat(options: RunOptions) -> int:
    """Open the hardware, serve until SIGINT/SIGTERM, leave the outputs safe. Returns the exit status."""
    try:
        config = load_config(options.config)
    except ConfigError as exc:
        raise LaunchError(str(exc)) from None
    clock = MonotonicClock()
    backend = open_backend(config, clock, options.sysid)
    try:
        endpoints = open_links(config, options.sysid)
        recording = start_recording(options.log_dir, options.state_dir, clock, options.sysid, {
            "config": str(options.config), "state_dir": str(options.state_dir), "sysid": options.sysid})
    except LaunchError:
        backend.close()
        raise
    stopping: dict[str, int | None] = {"signal": None}

    def on_signal(signum, _frame):
        stopping["signal"] = signum

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    vehicle_config = VehicleConfig(sysid=options.sysid, state_dir=options.state_dir)
    vehicle = None
    try:
        vehicle = recorded_vehicle(vehicle_config, clock, backend, endpoints, options.sysid, recording)
        print(f"mavboat: boat {options.sysid} on {config.gps.port} (GPS) and {config.io.port} (IO board); "
              f"links {', '.join(config.links) or 'none'}; logs in {recording.folder}; Ctrl-C stops",
              file=sys.stderr, flush=True)
        stop = lambda: stopping["signal"] is not None  # noqa: E731
        serve(vehicle, backend, wire(vehicle, backend), stop)
        while vehicle.reboot_requested and not stop():
            vehicle.release()
            logger.info("rebooting")
            vehicle = recorded_vehicle(vehicle_config, clock, backend, endpoints, options.sysid, recording)
            serve(vehicle, backend, wire(vehicle, backend), stop)
        return 0
    finally:
        if vehicle is not None:
            vehicle.close()
        else:
            backend.close()
            for ep in endpoints:
                ep.close()
        recording.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
