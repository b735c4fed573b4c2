"""The vehicle: one loop that reads sensors, estimates, runs the mode, drives the outputs.

Composition root of the autopilot. Everything time-dependent reads the injected clock;
in SITL every HIL_SENSOR is one tick, so a run is deterministic and as fast as the
simulator allows. Nothing here blocks except the wait for the next sensor sample.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import select
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from mavboat import estimation, failsafe, fence, mission_runner, pilot
from mavboat.clock import Clock, MonotonicClock
from mavboat.control import speed, steering
from mavboat.control.speed import SeedSpeedPid, SpeedController
from mavboat.control.steering import HeadingController, SeedRudderPid
from mavboat.estimation import MILLIGAUSS_TO_TESLA, StateEstimator
from mavboat.failsafe import Failsafe, Failsafes
from mavboat.fence import Geofence
from mavboat.hal.base import Backend
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.mission_runner import MissionRunner
from mavboat.modes import HoldMode, ManualMode, Mode, ModeNumber
from mavboat.modes.auto import AutoMode
from mavboat.modes.guided import GuidedMode
from mavboat.modes.loiter import LoiterMode
from mavboat.modes.rtl import RtlMode
from mavboat.navigation import line_of_sight, seed, station
from mavboat.navigation.base import Guidance, Navigator
from mavboat.navigation.station import DRIFT
from mavboat.navigation.line_of_sight import LineOfSightNavigator
from mavboat.navigation.seed import SeedNavigator
from mavboat.parameters import declared_params
from mavboat.params import ParamStore, ensure_dir
from mavboat.pilot import PilotInput
from mavboat.scheduler import Scheduler
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.services import nav_commands
from mavboat.services.ftp import FtpNak
from mavboat.services.mission_service import MissionService
from mavboat.services.nav_commands import NavCommands
from mavboat.services.param_service import ParamService
from mavboat.services.reports import register_reports
from mavboat.services.statustext import StatusText
from mavboat.services.telemetry import Telemetry
from mavboat.state import ActuatorCommand, BatteryState, GpsFix, Home, ImuSample, NavState, RcInput, SensorHealth, Setpoint
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionType
from mission.legs import Leg
from mission.store import MissionStore, atomic_write_bytes

logger = logging.getLogger(__name__)

# Rate of guidance, control, parameters and telemetry (ArduPilot Rover's 50 Hz loop). They run at
# most once per sensor frame, so at SITL's default 50 ms lockstep frame they run at 20 Hz: the
# seed's PID period, and every command computed is one the simulator applies.
CONTROL_RATE_HZ = 50.0
# A magnetometer reading outside these bounds is not the Earth's field (ArduPilot's pre-arm bounds).
MAG_FIELD_MIN_MG = 185.0
MAG_FIELD_MAX_MG = 875.0
# Home altitudes a lake can have (as --home accepts).
HOME_ALT_MIN_M = -500.0
HOME_ALT_MAX_M = 9000.0
FORCE_ARM_MAGIC = 21196
_IMU_TIMEOUT_S = 0.5


def _clamp(value: float, low: float) -> float:
    """``value`` within [low, 1]; a non-finite command is no command (0), never full deflection."""
    if not math.isfinite(value):
        return 0.0
    return max(low, min(1.0, value))


@dataclass(frozen=True)
class VehicleConfig:
    """Deployment settings fixed for a run (the tunables are parameters)."""

    sysid: int = 1
    compid: int = 1
    state_dir: Path = Path("state")


@dataclass
class LoopStats:
    """The process's share of a core over the last second of wall time, for SYS_STATUS load.

    Read from the process CPU clock once a second, not around each iteration: two clock
    reads per lockstep frame were a measurable part of the loop.
    """

    window_start_cpu_s: float = field(default_factory=time.process_time)
    window_start_wall_s: float = field(default_factory=time.monotonic)
    load_permille: float = 0.0

    def roll(self, wall_s: float) -> None:
        """Close the window at ``wall_s`` (monotonic seconds) and open the next."""
        cpu_s = time.process_time()
        elapsed_s = wall_s - self.window_start_wall_s
        if elapsed_s > 0.0:
            self.load_permille = 1000.0 * (cpu_s - self.window_start_cpu_s) / elapsed_s
        self.window_start_cpu_s, self.window_start_wall_s = cpu_s, wall_s


class Vehicle:
    """The autopilot: state, services and the loop, wired together."""

    def __init__(self, config: VehicleConfig, clock: Clock, backend: Backend, router: Router) -> None:
        self.config = config
        self.clock = clock
        self.backend = backend
        self.router = router
        self.uid = uuid.uuid5(uuid.NAMESPACE_URL, f"mavboat:{config.sysid}").int & 0xFFFFFFFFFFFFFFFF
        self._wall_anchor = time.time() - clock.now_s()

        self.params = declared_params()
        ensure_dir(config.state_dir)
        self.params.store = ParamStore(config.state_dir, atomic_write_bytes)
        self.param_problems = self.params.store.load_into(self.params)

        self.status = StatusText(router)
        self.commands = CommandService(router, self.status.send)
        self.telemetry = Telemetry(router, self.commands)
        self.param_service = ParamService(router, self.params, self.status.warning)
        self.ftp = FtpNak(router)
        self.pilot = PilotInput(router, self.params)
        self.estimator = StateEstimator(self.params)

        self.armed = False
        self.reboot_requested = False
        self.home: Home | None = None
        self._home_set_explicitly = False
        self.gps: GpsFix | None = None
        self.battery: BatteryState | None = None
        self.nav: NavState | None = None
        self.health = SensorHealth()
        self.actuators = ActuatorCommand.safe()
        self.setpoint = Setpoint()
        self.last_imu: ImuSample | None = None
        self.loop_stats = LoopStats()

        self.navigators: dict[int, Navigator] = {0: LineOfSightNavigator(self.params), 1: SeedNavigator(self.params)}
        self.heading_controller = HeadingController(self.params)
        self.speed_controller = SpeedController(self.params)
        self.seed_rudder = SeedRudderPid(self.params)
        self.seed_speed = SeedSpeedPid(self.params)
        self.guidance: Guidance | None = None
        self._controllers_at_rest = True
        self.steering_terms = None
        self.speed_terms = None
        # Called with (vehicle, now_s) after every control step: the state log hooks in here.
        self.recorders: list[Callable[["Vehicle", float], None]] = []
        self.servo_pwm_us: dict[int, int] = {}
        self._last_control_s: float | None = None
        self.control_dt_s = 1.0 / CONTROL_RATE_HZ  # time since the last control step, as guidance integrates it

        self.modes: dict[int, Mode] = {
            m.number: m for m in (ManualMode(), HoldMode(), LoiterMode(), AutoMode(), RtlMode(), GuidedMode())
        }
        initial = int(self.params["INITIAL_MODE"])
        self.mode: Mode = self.modes.get(initial, self.modes[ModeNumber.MANUAL])

        self.missions = MissionRunner(self)
        self.mission_service = MissionService(
            router, MissionStore(config.state_dir), MonotonicClock(), lambda: self.home,
            self._on_mission_change, self.status.warning)
        self.missions.load(self.mission_service.missions[MissionType.MISSION])
        self.geofence = Geofence(self.mission_service.missions[MissionType.FENCE])
        self.nav_commands = NavCommands(self)
        self.failsafes = Failsafes(self)

        register_reports(self.telemetry, self)
        self.telemetry.add_builder("MISSION_CURRENT", self.missions.mission_current_message)
        self.telemetry.add_builder("NAV_CONTROLLER_OUTPUT", self._nav_controller_output)
        self._register_commands()
        router.subscribe("SET_MODE", self._on_set_mode)

        self.scheduler = Scheduler()
        self.scheduler.add("navigation", CONTROL_RATE_HZ, self._navigation_step, budget_s=0.0005)
        self.scheduler.add("control", CONTROL_RATE_HZ, self._control_step, budget_s=0.002)
        self.scheduler.add("health", 10.0, self._health_step, budget_s=0.001)
        self.scheduler.add("missions", 10.0, self._mission_step, budget_s=0.002)
        self.scheduler.add("failsafe", 10.0, self.failsafes.update, budget_s=0.001)
        self.scheduler.add("params", CONTROL_RATE_HZ, self.param_service.update, budget_s=0.002)
        self.scheduler.add("telemetry", CONTROL_RATE_HZ, self.telemetry.update, budget_s=0.003)

        for problem in self.param_problems:
            self.status.warning(problem[-50:])

    # ------------------------------------------------------------------ state
    @property
    def position_ok(self) -> bool:
        """True while the position estimate can be trusted."""
        return self.nav is not None and self.nav.position_ok

    @property
    def failsafe_active(self) -> bool:
        """True while any failsafe is in force."""
        return bool(self.failsafes.active)

    @property
    def fence_alarm(self) -> bool:
        """True while the boat is outside the fence (for SYS_STATUS)."""
        return self.failsafes.fence_breach_m > float(self.params["FENCE_MARGIN"])

    def fence_breach_m(self, point: GeoPoint) -> float:
        """How far outside the geofence ``point`` is (<= 0 inside)."""
        home = GeoPoint(self.home.lat_deg, self.home.lon_deg) if self.home else None
        return self.geofence.breach_m(point, home, float(self.params["FENCE_RADIUS"]))

    def outside_fence(self, point: GeoPoint) -> bool:
        """True when an enabled fence excludes ``point`` (targets get no margin)."""
        return bool(self.params["FENCE_ENABLE"]) and self.fence_breach_m(point) > 0.0

    @property
    def seed_baseline(self) -> bool:
        """True when NAV_TYPE selects the seed thesis' navigator and controllers."""
        return bool(self.params["NAV_TYPE"])

    @property
    def navigator(self) -> Navigator:
        """The navigator NAV_TYPE selects."""
        return self.navigators[int(self.params["NAV_TYPE"])]

    def guide(self, leg: Leg) -> Guidance:
        """One guidance step along ``leg`` from the current estimate (kept for telemetry)."""
        self.guidance = self.navigator.guide(leg, self.nav, self.control_dt_s)
        return self.guidance

    def guided_go_to(self, lat_deg: float, lon_deg: float, speed_m_s: float | None) -> str | None:
        """Send the boat to a point in GUIDED; None on success, else why not."""
        if self.mode.number != ModeNumber.GUIDED:
            return "not in GUIDED"
        if not (-90 <= lat_deg <= 90 and -180 <= lon_deg <= 180):
            return "go to: invalid position"
        if self.outside_fence(GeoPoint(lat_deg, lon_deg)):
            return "go to: target outside the fence"
        self.mode.go_to(self, lat_deg, lon_deg, speed_m_s)
        return None

    def change_speed(self, speed_m_s: float) -> str | None:
        """DO_CHANGE_SPEED as a command: the running leg takes the new speed (not saved)."""
        number = self.mode.number
        if number == ModeNumber.GUIDED and self.mode.leg is not None:
            self.mode.go_to(self, self.mode.leg.target.lat_deg, self.mode.leg.target.lon_deg, speed_m_s)
            return None
        if number == ModeNumber.RTL:
            self.mode.change_speed(speed_m_s)
            return None
        if number == ModeNumber.AUTO and self.missions.sequencer is not None:
            self.missions.sequencer.change_speed(speed_m_s)
            return None
        return "change speed: not in AUTO, GUIDED or RTL"

    def set_servo(self, channel: int, pwm_us: int) -> None:
        """Hold an auxiliary servo output (bait release and the like) at ``pwm_us``."""
        self.servo_pwm_us[channel] = pwm_us

    def unix_time_s(self) -> float:
        """UNIX time for SYSTEM_TIME: the start instant plus vehicle time."""
        return self._wall_anchor + self.clock.now_s()

    def loop_load_permille(self) -> float:
        """Share of one core the loop used over the last second of wall time, in permille."""
        return self.loop_stats.load_permille

    def heartbeat_message(self) -> mavlink.MAVLink_message:
        """HEARTBEAT as ArduPilot Rover fills it for a boat."""
        base_mode = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base_mode |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if self.mode.uses_pilot_input:
            base_mode |= mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if self.mode.autonomous:
            base_mode |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
        if self.failsafe_active:
            system_status = mavlink.MAV_STATE_CRITICAL
        elif self.nav is None:
            system_status = mavlink.MAV_STATE_BOOT
        elif self.armed:
            system_status = mavlink.MAV_STATE_ACTIVE
        else:
            system_status = mavlink.MAV_STATE_STANDBY
        return mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode,
            int(self.mode.number), system_status, 3,
        )

    # ------------------------------------------------------------------ mode and arming
    def set_mode(self, number: int, reason: str) -> str | None:
        """Switch to mode ``number``; None on success, else why not (and announced)."""
        mode = self.modes.get(number)
        now = self.clock.now_s()
        if mode is None:
            return f"mode {number} not available"
        if mode is self.mode:
            return None
        refusal = mode.enter(self, now)
        if refusal:
            self.status.warning(refusal)
            return refusal
        self.mode.exit(self, now)
        self.mode = mode
        self._reset_controllers()
        logger.info("mode %s (%s)", mode.name, reason)
        self.telemetry.send_now("HEARTBEAT")
        return None

    def prearm_failures(self) -> list[str]:
        """Reasons the boat is not ready to arm (empty when it is)."""
        failures = []
        if not (self.health.gyro and self.health.accel):
            failures.append("IMU not healthy")
        if not self.health.ahrs:
            failures.append("attitude estimate not healthy")
        if not self.health.gps:
            failures.append("no GPS fix")
        if self.home is None:
            failures.append("home not set")
        if self.last_imu is not None:
            field_mg = math.hypot(*self.last_imu.mag_t) / MILLIGAUSS_TO_TESLA
            if not MAG_FIELD_MIN_MG <= field_mg <= MAG_FIELD_MAX_MG:
                failures.append(f"compass field {field_mg:.0f} mG implausible")
        battery = self.battery
        critical_v = self.params["BATT_CRT_VOLT"]
        if battery is not None and critical_v > 0 and battery.voltage_v < critical_v:
            failures.append(f"battery {battery.voltage_v:.1f} V below critical")
        if self.position_ok and self.outside_fence(GeoPoint(self.nav.lat_deg, self.nav.lon_deg)):
            failures.append("outside the fence")
        return failures

    def arm(self, force: bool = False) -> str | None:
        """Arm; None on success, else the reason (pre-arm failure or a mode that may not be armed in)."""
        if self.armed:
            return None
        if not self.mode.can_arm_in:
            return f"cannot arm in {self.mode.name}"
        if self.params["ARMING_CHECK"] and not force:
            failures = self.prearm_failures()
            if failures:
                return "Arm: " + failures[0]
        if not self._home_set_explicitly and self.position_ok:
            # as ArduPilot: home is where the boat is armed, unless someone put it elsewhere
            self.set_home(Home(self.nav.lat_deg, self.nav.lon_deg, self.nav.alt_m), "armed here")
        self.armed = True
        self.status.info("Throttle armed")
        self.telemetry.send_now("HEARTBEAT")
        return None

    def disarm(self, reason: str) -> None:
        """Disarm: outputs go safe at once."""
        if not self.armed:
            return
        self.armed = False
        self.actuators = ActuatorCommand.safe()
        self.status.info(f"Throttle disarmed ({reason})")
        self.telemetry.send_now("HEARTBEAT")

    def set_home(self, home: Home, reason: str) -> None:
        """Move home; ground stations hear of it at once."""
        self.home = home
        if self.missions.sequencer is not None:
            self.missions.sequencer.set_home(GeoPoint(home.lat_deg, home.lon_deg))
        logger.info("home %.7f %.7f (%s)", home.lat_deg, home.lon_deg, reason)
        self.telemetry.send_now("HOME_POSITION")

    # ------------------------------------------------------------------ commands
    def _register_commands(self) -> None:
        register = self.commands.register
        register(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, self._cmd_arm_disarm)
        register(mavlink.MAV_CMD_DO_SET_MODE, self._cmd_set_mode)
        register(mavlink.MAV_CMD_GET_HOME_POSITION, self._cmd_get_home)
        register(mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, self._cmd_capabilities)
        register(mavlink.MAV_CMD_DO_SET_HOME, self._cmd_set_home)
        register(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, self._cmd_reboot)

    def _cmd_arm_disarm(self, request: CommandRequest) -> CommandResult:
        if request.param(1) is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "arm/disarm: param1 not given")
        want_armed = request.param(1) >= 0.5
        force = request.param(2) == FORCE_ARM_MAGIC
        if not want_armed:
            self.disarm("ground station")
            return ACCEPTED
        refusal = self.arm(force=force)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_FAILED, refusal)
        return ACCEPTED

    def _cmd_set_mode(self, request: CommandRequest) -> CommandResult:
        base_mode = int(request.param(1) or 0)
        custom_mode = request.param(2)
        if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or custom_mode is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set mode: only custom modes are supported")
        refusal = self.set_mode(int(custom_mode), "ground station")
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _on_set_mode(self, ep, msg) -> None:
        if msg.target_system not in (0, self.router.sysid):
            return
        if msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            refusal = self.set_mode(int(msg.custom_mode), "ground station")
            result = CommandResult(mavlink.MAV_RESULT_DENIED if refusal else mavlink.MAV_RESULT_ACCEPTED)
        else:
            result = CommandResult(mavlink.MAV_RESULT_DENIED, "set mode: only custom modes are supported")
        # ArduPilot answers SET_MODE with a COMMAND_ACK for command 11.
        self.commands.acknowledge(ep, mavlink.MAVLINK_MSG_ID_SET_MODE, result, msg.get_srcSystem(), msg.get_srcComponent())

    def _cmd_reboot(self, request: CommandRequest) -> CommandResult:
        action = int(request.param(1) or 0)
        if action != 1:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)
        if self.armed:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "Reboot: disarm first")
        self.reboot_requested = True
        return CommandResult(mavlink.MAV_RESULT_ACCEPTED, "Rebooting")

    def _cmd_get_home(self, request: CommandRequest) -> CommandResult:
        if not self.telemetry.send_now("HOME_POSITION", request.endpoint):
            return CommandResult(mavlink.MAV_RESULT_FAILED)
        return ACCEPTED

    def _cmd_capabilities(self, request: CommandRequest) -> CommandResult:
        self.telemetry.send_now("AUTOPILOT_VERSION", request.endpoint)
        return ACCEPTED

    def _cmd_set_home(self, request: CommandRequest) -> CommandResult:
        if (request.param(1) or 0.0) >= 0.5:
            if not self.position_ok:
                return CommandResult(mavlink.MAV_RESULT_FAILED, "set home: no position")
            self.set_home(Home(self.nav.lat_deg, self.nav.lon_deg, self.nav.alt_m), "here")
            self._home_set_explicitly = True
            return ACCEPTED
        lat, lon = request.lat_deg, request.lon_deg
        if lat is None or lon is None or not (-90 <= lat <= 90 and -180 <= lon <= 180) or (lat == 0 and lon == 0):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set home: invalid position")
        alt = request.param(7)
        if alt is not None and not HOME_ALT_MIN_M <= alt <= HOME_ALT_MAX_M:
            return CommandResult(mavlink.MAV_RESULT_DENIED, f"set home: altitude {alt:g} m out of range")
        self.set_home(Home(lat, lon, alt if alt is not None else 0.0), "ground station")
        self._home_set_explicitly = True
        return ACCEPTED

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
            self.backend.write(self.actuators, self.armed)

    def on_event(self, event) -> bool:
        """Take one sensor event from the backend; True for an IMU sample (the clock moved on)."""
        if isinstance(event, ImuSample):
            self.clock.advance_to(event.time_s)
            self.last_imu = event
            self.estimator.on_imu(event)
            return True
        if isinstance(event, GpsFix):
            self.gps = event
            self.estimator.on_gps(event)
            if self.home is None and event.has_fix and not self.armed:
                self.set_home(Home(event.lat_deg, event.lon_deg, event.alt_m), "first GPS fix")
        elif isinstance(event, RcInput):
            self.pilot.update_rc(event)
        elif isinstance(event, BatteryState):
            self.battery = event
        return False

    def _on_mission_change(self, mission_type: MissionType, mission: Mission) -> None:
        if mission_type == MissionType.MISSION:
            self.missions.load(mission)
        elif mission_type == MissionType.FENCE:
            self.geofence = Geofence(mission)

    def _mission_step(self, now_s: float) -> None:
        self.mission_service.update(now_s)
        self.nav_commands.check_rc_switch(now_s)

    def _navigation_step(self, now_s: float) -> None:
        self.nav = self.estimator.nav_state(now_s)

    def _control_step(self, now_s: float) -> None:
        dt = self.control_dt_s = (now_s - self._last_control_s if self._last_control_s is not None
                                  else 1.0 / CONTROL_RATE_HZ)
        self._last_control_s = now_s
        self.guidance = None
        if self.mode.needs_position and not self.position_ok:
            setpoint = DRIFT  # never steer on a stale position, whatever the failsafe settings
        else:
            setpoint = self.mode.update(self, now_s)
        rudder = setpoint.rudder if setpoint.rudder is not None else 0.0
        throttle = setpoint.throttle if setpoint.throttle is not None else 0.0
        nav = self.nav
        self.setpoint = setpoint
        self.steering_terms = self.speed_terms = None
        if setpoint.heading_rad is not None and nav is not None:
            self._controllers_at_rest = False
            if self.seed_baseline:
                steering = self.seed_rudder.update(setpoint.heading_rad, nav.yaw_rad, now_s)
            else:
                steering = self.heading_controller.update(
                    setpoint.heading_rad, nav.yaw_rad, nav.rates_rad_s[2], nav.ground_speed_m_s, dt)
            rudder, self.steering_terms = steering.rudder, steering.terms
        holding_speed = setpoint.speed_m_s is not None and nav is not None
        if holding_speed:
            self._controllers_at_rest = False
            if self.seed_baseline:
                speed = self.seed_speed.update(setpoint.speed_m_s, nav.ground_speed_m_s, now_s)
            else:
                speed = self.speed_controller.update(setpoint.speed_m_s, nav.ground_speed_m_s, dt)
            throttle, self.speed_terms = speed.throttle, speed.terms
        else:
            self._reset_controllers()
        if not self.armed:
            self.actuators = ActuatorCommand.safe()
            if holding_speed:  # otherwise just reset above; nothing winds up while the outputs are held safe
                self._reset_controllers()
        else:
            self.actuators = ActuatorCommand(
                rudder=_clamp(rudder, -1.0), throttle=_clamp(throttle, 0.0),
                servo_pwm_us=tuple(self.servo_pwm_us.get(ch, 0) for ch in range(1, 17)),
            )
        for record in self.recorders:
            record(self, now_s)

    def _reset_controllers(self) -> None:
        if self._controllers_at_rest:
            return  # nothing has run since the last reset (MANUAL and HOLD ask at every step)
        for controller in (self.heading_controller, self.speed_controller, self.seed_rudder, self.seed_speed):
            controller.reset()
        self._controllers_at_rest = True

    def _nav_controller_output(self):
        guidance = self.guidance
        nav = self.nav
        if guidance is None or nav is None:
            return None
        bearing_deg = int(round(math.degrees(guidance.bearing_rad)))
        return mavlink.MAVLink_nav_controller_output_message(
            math.degrees(nav.roll_rad), math.degrees(nav.pitch_rad), int(round(math.degrees(guidance.heading_rad))),
            bearing_deg, min(int(guidance.distance_m), 65535), 0.0, 0.0,
            0.0 if math.isnan(guidance.cross_track_m) else guidance.cross_track_m,
        )

    def _health_step(self, now_s: float) -> None:
        imu = self.last_imu
        imu_fresh = imu is not None and now_s - imu.time_s <= _IMU_TIMEOUT_S
        est = self.estimator.attitude
        gyro_ok = imu_fresh and bool(all(math.isfinite(v) for v in imu.gyro_rad_s))
        accel_ok = imu_fresh and bool(all(math.isfinite(v) for v in imu.accel_m_s2))
        mag_ok = imu_fresh and est is not None and bool(est.mag_accepted)
        health = SensorHealth(
            gyro=gyro_ok, accel=accel_ok, mag=mag_ok,
            gps=self.estimator.position_ok(now_s),
            ahrs=est is not None and bool(est.healthy),
            rc=self.pilot.rc_fresh(now_s),
            battery=self.battery is not None and not {Failsafe.BATTERY_LOW, Failsafe.BATTERY_CRITICAL} & self.failsafes.active,
            prearm=self.health.prearm,  # the last verdict, replaced below only when it changes
        )
        self.health = health
        prearm = not self.prearm_failures()
        if prearm != self.health.prearm:
            self.health = dataclasses.replace(health, prearm=prearm)

    def run(self, should_stop: Callable[[], bool], wait_s: float = 0.1) -> None:
        """Serve until ``should_stop()``: wait on the backend and the links, handle what arrives."""
        backend_fds = set(self.backend.fds())
        stats = self.loop_stats
        while not should_stop() and not self.reboot_requested:
            fds = list(backend_fds) + self.router.fds()
            try:
                readable, _, _ = select.select(fds, [], [], wait_s)
            except InterruptedError:
                continue
            if backend_fds.intersection(readable):
                self.on_events(self.backend.poll())
            link_ready = [fd for fd in readable if fd not in backend_fds]
            if link_ready:
                self.router.poll(link_ready)
            wall = time.monotonic()
            if wall - stats.window_start_wall_s >= 1.0:
                stats.roll(wall)

    def release(self) -> None:
        """Let go of the links and backend without closing them (a reboot hands them on)."""
        self.actuators = ActuatorCommand.safe()
        self.backend.write(self.actuators, False)

    def close(self) -> None:
        """Outputs safe, links closed."""
        self.actuators = ActuatorCommand.safe()
        self.router.close()
        self.backend.close()


def default_state_dir() -> Path:
    """``$MAVBOAT_STATE_DIR`` or ``./state``."""
    return Path(os.environ.get("MAVBOAT_STATE_DIR", "state"))
