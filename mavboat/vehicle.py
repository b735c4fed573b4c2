"""The vehicle: the composition root that builds the parts and runs the loop.

Each part gets a narrow context of what it reads and what it may change (modes, failsafes,
the mission runner, the command services, the reports), never the vehicle. The loop reads
the sensors, updates the estimator at every IMU sample, then runs the due tasks once per
sensor frame: estimate, mode, guidance and control (the helm), telemetry, parameters,
failsafes. Everything time-dependent reads the injected clock; in SITL every HIL_SENSOR
is one tick, so a run is deterministic and as fast as the simulator allows. Nothing here
blocks except the wait for the next sensor sample.
"""

from __future__ import annotations

import logging
import os
import select
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from mavboat.algorithms import Algorithms
from mavboat.arming import Arming, ArmingContext
from mavboat.clock import Clock, MonotonicClock
from mavboat.failsafe import FailsafeContext, Failsafes
from mavboat.fence_check import FenceCheck
from mavboat.hal.base import Backend
from mavboat.helm import CONTROL_RATE_HZ, Helm
from mavboat.link.router import Router
from mavboat.loop_stats import LoopStats
from mavboat.mission_runner import MissionContext, MissionRunner
from mavboat.modes.base import ModeContext
from mavboat.modes.switch import ModeSwitch
from mavboat.parameters import declared_params
from mavboat.params import ParamStore, ensure_dir
from mavboat.pilot import PilotInput
from mavboat.scheduler import Scheduler
from mavboat.services.commands import CommandService
from mavboat.services.ftp import FtpNak
from mavboat.services.compass_mot import CompassMotContext, CompassMotService
from mavboat.services.mag_cal import MagCalContext, MagCalService
from mavboat.services.mission_service import MissionService
from mavboat.services.nav_commands import NavCommands, NavContext
from mavboat.services.param_service import ParamService
from mavboat.services.reports import ReportContext, ekf_status_report, nav_controller_output, register_reports
from mavboat.services.signing_service import SigningService
from mavboat.services.statustext import StatusText
from mavboat.services.telemetry import Telemetry
from mavboat.services.vehicle_commands import VehicleCommandContext, VehicleCommands
from mavboat.state import ActuatorCommand, BatteryState, GpsFix, Home, ImuSample, RcInput
from mavboat.vehicle_state import VehicleState
from mission.items import Mission, MissionType
from mission.store import MissionStore, atomic_write_bytes

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class VehicleConfig:
    """Deployment settings fixed for a run (the tunables are parameters)."""

    sysid: int = 1
    compid: int = 1
    state_dir: Path = Path("state")


class Vehicle:
    """The autopilot: its parts, wired together, and the loop that runs them."""

    def __init__(self, config: VehicleConfig, clock: Clock, backend: Backend, router: Router,
                 link_clock: Clock | None = None) -> None:
        """``link_clock`` times the ground stations' transfers (wall time, as their retries are)."""
        self.config, self.clock, self.backend, self.router = config, clock, backend, router
        uid = uuid.uuid5(uuid.NAMESPACE_URL, f"mavboat:{config.sysid}").int & 0xFFFFFFFFFFFFFFFF
        wall_anchor_s = time.time() - clock.now_s()
        self.reboot_requested = False
        self.loop_stats = LoopStats()
        self.recorders: list[Callable[["Vehicle", float], None]] = []
        """Called with (vehicle, now_s) after every control step: the state log hooks in here."""

        self.params = declared_params()
        ensure_dir(config.state_dir)
        self.params.store = ParamStore(config.state_dir, atomic_write_bytes)
        param_problems = self.params.store.load_into(self.params)

        state = self.state = VehicleState()
        self.status = StatusText(router)
        self.commands = CommandService(router, self.status.send)
        self.signing = SigningService(router, config.state_dir, self.params, self.commands, self.status,
                                      lambda: state.armed)
        self.telemetry = Telemetry(router, self.commands)
        self.param_service = ParamService(router, self.params, self.status.warning)
        self.ftp = FtpNak(router)
        self.pilot = PilotInput(router, self.params)
        self.algorithms = Algorithms(self.params, lambda: state.armed)
        self.helm = Helm(state, self.algorithms)
        self.mission_service = MissionService(
            router, MissionStore(config.state_dir), link_clock or MonotonicClock(), lambda: state.home,
            self._on_mission_change, self.status.warning)
        self.fence = FenceCheck(self.params, state, self.mission_service.missions[MissionType.FENCE])
        send_heartbeat, set_mode = self._send_heartbeat, self._set_mode

        self.missions = MissionRunner(MissionContext(
            state, self.params, clock, self.status, router.broadcast, self.telemetry.send_now, set_mode,
            self.helm.set_servo, self.set_home))
        self.modes = ModeSwitch(
            ModeContext(state, self.params, self.helm, self.missions, self.pilot, self.status, router.broadcast,
                        self.fence.excludes),
            int(self.params["INITIAL_MODE"]), clock.now_s, self._on_mode_switch)
        self.missions.load(self.mission_service.missions[MissionType.MISSION])
        self.failsafes = Failsafes(FailsafeContext(
            state, self.params, clock, router, self.pilot, self.fence, self.status, set_mode, send_heartbeat))
        self.arming = Arming(ArmingContext(
            state, self.params, lambda: self.algorithms.estimator, self.pilot, self.failsafes, self.fence,
            self.status, self.set_home, send_heartbeat))
        self.nav_commands = NavCommands(NavContext(
            state, self.params, clock, router, self.commands, self.status, self.modes, self.missions,
            self.mission_service, self.helm, self.pilot, self.fence))
        self.vehicle_commands = VehicleCommands(VehicleCommandContext(
            state, router, self.commands, self.telemetry, self.arming, self.modes, self.set_home, self._request_reboot))

        register_reports(self.telemetry, ReportContext(
            state, self.params, clock, router, self.pilot, self.failsafes, uid,
            lambda: wall_anchor_s + clock.now_s(), lambda: self.loop_stats.load_permille))
        self.telemetry.add_builder("MISSION_CURRENT", self.missions.mission_current_message)
        self.telemetry.add_builder("NAV_CONTROLLER_OUTPUT", lambda: nav_controller_output(state, self.helm.guidance))
        self.mag_cal = MagCalService(MagCalContext(state, self.params, router, self.commands, self.status.info))
        self.compass_mot = CompassMotService(CompassMotContext(state, self.params, router, self.commands,
                                                               self.status.info))
        self.telemetry.add_builder("EKF_STATUS_REPORT", lambda: ekf_status_report(self.algorithms.estimator.status(clock.now_s())))

        self.scheduler = Scheduler()
        self.scheduler.add("navigation", CONTROL_RATE_HZ, self._navigation_step, budget_s=0.0005)
        self.scheduler.add("control", CONTROL_RATE_HZ, self._control_step, budget_s=0.002)
        self.scheduler.add("health", 10.0, self.arming.update_health, budget_s=0.001)
        self.scheduler.add("missions", 10.0, self._mission_step, budget_s=0.002)
        self.scheduler.add("transfers", CONTROL_RATE_HZ, self.mission_service.update, budget_s=0.0005)
        self.scheduler.add("failsafe", 10.0, self.failsafes.update, budget_s=0.001)
        self.scheduler.add("mag_cal", 10.0, self.mag_cal.update, budget_s=0.002)
        self.scheduler.add("compass_mot", 10.0, self.compass_mot.update, budget_s=0.002)
        self.scheduler.add("params", CONTROL_RATE_HZ, self.param_service.update, budget_s=0.002)
        self.scheduler.add("telemetry", CONTROL_RATE_HZ, self.telemetry.update, budget_s=0.003)

        for problem in param_problems:
            self.status.warning(problem[-50:])

    def set_home(self, home: Home, reason: str) -> None:
        """Move home; the mission's return leg follows and ground stations hear of it at once."""
        self.state.home = home
        if self.missions.sequencer is not None:
            self.missions.sequencer.set_home(self.state.home_point)
        logger.info("home %.7f %.7f (%s)", home.lat_deg, home.lon_deg, reason)
        self.telemetry.send_now("HOME_POSITION")

    def _set_mode(self, number: int, reason: str) -> str | None:
        return self.modes.set_mode(number, reason)

    def _send_heartbeat(self) -> None:
        self.telemetry.send_now("HEARTBEAT")

    def _request_reboot(self) -> None:
        self.reboot_requested = True

    def _on_mode_switch(self) -> None:
        self.helm.reset_controllers()
        self._send_heartbeat()

    def _on_mission_change(self, mission_type: MissionType, mission: Mission) -> None:
        if mission_type == MissionType.MISSION:
            self.missions.load(mission)
        elif mission_type == MissionType.FENCE:
            self.fence.load(mission)

    # ------------------------------------------------------------------ the loop
    def on_events(self, events) -> None:
        """Take one frame of sensor events, run the due tasks once, then answer the backend once.

        Every IMU sample reaches the estimator at its own time. The tasks (guidance, control,
        telemetry...) run once, at the frame's newest sample: only what is decided then reaches
        the actuators, as the frame has one answer. A backend that hands over one sample at a
        time (a live IMU) runs them at every sample, up to their rates.
        What the frame has for the ground stations goes out first, one write per link; the
        answer to the simulator goes last, as it lets simulated time move on.
        """
        sampled = False
        with self.router.batch:
            for event in events:
                sampled = self.on_event(event) or sampled
            if sampled:
                now = self.clock.now_s()
                self.pilot.set_time(now)
                self.scheduler.run_due(now)
        if sampled:
            self.backend.write(self.state.actuators, self.state.armed)

    def on_event(self, event) -> bool:
        """Take one sensor event from the backend; True for an IMU sample (the clock moved on)."""
        state = self.state
        if isinstance(event, ImuSample):
            self.clock.advance_to(event.time_s)
            state.last_imu = event
            self.algorithms.estimator.on_imu(event)
            return True
        if isinstance(event, GpsFix):
            state.gps = event
            self.algorithms.estimator.on_gps(event)
            if state.home is None and event.has_fix and not state.armed:
                self.set_home(Home(event.lat_deg, event.lon_deg, event.alt_m), "first GPS fix")
        elif isinstance(event, RcInput):
            self.pilot.update_rc(event)
        elif isinstance(event, BatteryState):
            state.battery = event
            self.algorithms.estimator.on_battery(event)
        return False

    def _mission_step(self, now_s: float) -> None:
        self.nav_commands.check_rc_switch(now_s)

    def _navigation_step(self, now_s: float) -> None:
        self.state.nav = self.algorithms.estimator.nav_state(now_s)
        for notice in self.algorithms.estimator.take_notices():
            self.status.warning(notice)

    def _control_step(self, now_s: float) -> None:
        self.helm.step(now_s)
        for record in self.recorders:
            record(self, now_s)

    def run(self, should_stop: Callable[[], bool], wait_s: float = 0.1) -> None:
        """Serve until ``should_stop()``: wait on the backend and the links, handle what arrives."""
        backend_fds = set(self.backend.fds())
        stats = self.loop_stats
        while not should_stop() and not self.reboot_requested:
            fds = list(backend_fds) + self.router.fds()
            try:
                readable, _, _ = select.select(fds, [], [], 0.0 if self.router.backlogged else wait_s)
            except InterruptedError:
                continue
            if backend_fds.intersection(readable):
                self.on_events(self.backend.poll())
            link_ready = [fd for fd in readable if fd not in backend_fds]
            if link_ready or self.router.backlogged:
                self.router.poll(link_ready)
            wall = time.monotonic()
            if wall - stats.window_start_wall_s >= 1.0:
                stats.roll(wall)

    def release(self) -> None:
        """Let go of the links and backend without closing them (a reboot hands them on)."""
        self.state.actuators = ActuatorCommand.safe()
        self.backend.write(self.state.actuators, False)

    def close(self) -> None:
        """Outputs safe, links closed."""
        self.state.actuators = ActuatorCommand.safe()
        self.router.close()
        self.backend.close()


def default_state_dir() -> Path:
    """``$MAVBOAT_STATE_DIR`` or ``./state``."""
    return Path(os.environ.get("MAVBOAT_STATE_DIR", "state"))
