"""Commands and messages that steer the boat: start the mission, go home, go there, save a point.

MISSION_START, NAV_RETURN_TO_LAUNCH, DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT,
DO_REPOSITION / SET_POSITION_TARGET_GLOBAL_INT / a "go here" MISSION_ITEM (current = 2),
DO_CHANGE_SPEED, DO_SET_SERVO, and DO_AUX_FUNCTION "save waypoint" (ArduPilot's function 7),
which appends the boat's position to the mission, as the seed recorded points while driven.
"""

from __future__ import annotations

from dataclasses import dataclass

from mission.errors import MissionError
from mission.geodesy import GeoPoint, navigable
from mission.items import Mission, MissionItem, MissionType
from mavboat.clock import Clock
from mavboat.fence_check import FenceCheck
from mavboat.helm import Helm
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.mission_runner import MissionRunner
from mavboat.modes.base import ModeNumber
from mavboat.modes.switch import ModeSwitch
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.pilot import PilotInput
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.services.mission_service import MissionService
from mavboat.services.statustext import StatusText
from mavboat.vehicle_state import VehicleState

PARAMS = (
    ParamSpec("RC_SAVE_WP_CH", ParamType.INT8, 7, 0, 16, "", "RC channel whose switch (high) saves a waypoint; 0 = none"),
    ParamSpec("SAVE_WP_HOLD", ParamType.REAL32, 0.0, 0.0, 3600.0, "s", "Hold time given to a waypoint saved at the boat"),
)

AUX_FUNCTION_SAVE_WAYPOINT = 7
AUX_SWITCH_HIGH = 2
_SWITCH_HIGH_US = 1800
_SWITCH_LOW_US = 1200
_POSITION_TYPE_MASK_IGNORE_POSITION = 0b111


@dataclass(frozen=True)
class NavContext:
    """What the steering commands read and what they may change: the modes, the mission, the
    auxiliary servos, the stored mission (to save a point)."""

    state: VehicleState
    params: ParamRegistry
    clock: Clock
    router: Router
    commands: CommandService
    status: StatusText
    modes: ModeSwitch
    missions: MissionRunner
    mission_service: MissionService
    helm: Helm
    pilot: PilotInput
    fence: FenceCheck


class NavCommands:
    """Registers the handlers; keeps the RC save-waypoint switch's last position."""

    def __init__(self, ctx: NavContext) -> None:
        self._ctx = ctx
        self._switch_high: bool | None = None
        register = ctx.commands.register
        register(mavlink.MAV_CMD_MISSION_START, self._mission_start)
        register(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, self._return_to_launch)
        register(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, self._set_mission_current)
        register(mavlink.MAV_CMD_DO_REPOSITION, self._reposition)
        register(mavlink.MAV_CMD_DO_CHANGE_SPEED, self._change_speed)
        register(mavlink.MAV_CMD_DO_SET_SERVO, self._set_servo)
        register(mavlink.MAV_CMD_DO_AUX_FUNCTION, self._aux_function)
        ctx.router.subscribe("MISSION_SET_CURRENT", self._on_mission_set_current)
        ctx.router.subscribe("SET_POSITION_TARGET_GLOBAL_INT", self._on_position_target)
        ctx.router.subscribe("MISSION_ITEM_INT", self._on_guided_item)
        ctx.router.subscribe("MISSION_ITEM", self._on_guided_item)

    # ------------------------------------------------------------ commands
    def _mission_start(self, request: CommandRequest) -> CommandResult:
        ctx = self._ctx
        if not ctx.missions.has_mission:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "No Mission. Can't start.")
        first = request.param(1)
        if first is not None and first >= 1:
            refusal = ctx.missions.set_current(int(first), ctx.clock.now_s())
            if refusal:
                return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        refusal = ctx.modes.set_mode(ModeNumber.AUTO, "mission start")
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _return_to_launch(self, request: CommandRequest) -> CommandResult:
        if self._ctx.modes.set_mode(ModeNumber.RTL, "ground station"):
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _set_mission_current(self, request: CommandRequest) -> CommandResult:
        seq = request.param(1)
        if seq is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set current: no item given")
        refusal = self._ctx.missions.set_current(
            max(1, int(seq)), self._ctx.clock.now_s(), reset_jumps=(request.param(2) or 0) >= 1)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _reposition(self, request: CommandRequest) -> CommandResult:
        ctx = self._ctx
        lat, lon = request.lat_deg, request.lon_deg
        if lat is None or lon is None or not navigable(lat, lon):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "reposition: invalid position")
        change_mode = int(request.param(2) or 0) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if ctx.state.mode.number != ModeNumber.GUIDED:
            if not change_mode:
                return CommandResult(mavlink.MAV_RESULT_DENIED, "reposition: not in GUIDED")
            if ctx.modes.set_mode(ModeNumber.GUIDED, "reposition"):
                return CommandResult(mavlink.MAV_RESULT_DENIED)
        refusal = self.go_to(lat, lon, request.param(1))
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _change_speed(self, request: CommandRequest) -> CommandResult:
        speed = request.param(2)
        limit = self._ctx.params.spec("WP_SPEED").maximum
        if speed is None or not 0 < speed <= limit:
            return CommandResult(mavlink.MAV_RESULT_DENIED, f"change speed: 0 < speed <= {limit:g} m/s")
        refusal = self.change_speed(speed)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _set_servo(self, request: CommandRequest) -> CommandResult:
        channel, pwm = request.param(1), request.param(2)
        if channel is None or pwm is None or not 1 <= channel <= 16 or not 500 <= pwm <= 2500:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set servo: channel 1-16, 500-2500 us")
        if int(channel) in (1, 3):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set servo: 1 and 3 are rudder and motor")
        self._ctx.helm.set_servo(int(channel), int(pwm))
        return ACCEPTED

    def _aux_function(self, request: CommandRequest) -> CommandResult:
        if request.param(1) != AUX_FUNCTION_SAVE_WAYPOINT:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)
        if request.param(2) != AUX_SWITCH_HIGH:
            return ACCEPTED
        refusal = self.save_waypoint()
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_FAILED, refusal)
        return ACCEPTED

    def go_to(self, lat_deg: float, lon_deg: float, speed_m_s: float | None) -> str | None:
        """Send the boat to a point in GUIDED; None on success, else why not."""
        ctx = self._ctx
        if ctx.state.mode.number != ModeNumber.GUIDED:
            return "not in GUIDED"
        if not navigable(lat_deg, lon_deg):
            return "go to: invalid position"
        if ctx.fence.excludes(GeoPoint(lat_deg, lon_deg)):
            return "go to: target outside the fence"
        ctx.state.mode.go_to(lat_deg, lon_deg, speed_m_s)
        return None

    def change_speed(self, speed_m_s: float) -> str | None:
        """DO_CHANGE_SPEED as a command: the running leg takes the new speed (not saved)."""
        ctx = self._ctx
        mode = ctx.state.mode
        if mode.number == ModeNumber.GUIDED and mode.leg is not None:
            mode.go_to(mode.leg.target.lat_deg, mode.leg.target.lon_deg, speed_m_s)
            return None
        if mode.number == ModeNumber.RTL:
            mode.change_speed(speed_m_s)
            return None
        if mode.number == ModeNumber.AUTO and ctx.missions.sequencer is not None:
            ctx.missions.sequencer.change_speed(speed_m_s)
            return None
        return "change speed: not in AUTO, GUIDED or RTL"

    # ------------------------------------------------------------ messages
    def _on_mission_set_current(self, ep, msg) -> None:
        if not self._ctx.router.is_for_us(msg):
            return
        refusal = self._ctx.missions.set_current(max(1, msg.seq), self._ctx.clock.now_s())
        if refusal:
            self._ctx.status.warning(refusal)

    def _on_position_target(self, ep, msg) -> None:
        ctx = self._ctx
        if not ctx.router.is_for_us(msg) or ctx.state.mode.number != ModeNumber.GUIDED:
            return
        if msg.type_mask & _POSITION_TYPE_MASK_IGNORE_POSITION == _POSITION_TYPE_MASK_IGNORE_POSITION:
            return
        refusal = self.go_to(msg.lat_int / 1e7, msg.lon_int / 1e7, None)
        if refusal:
            ctx.status.warning(refusal)

    def _on_guided_item(self, ep, msg) -> None:
        ctx = self._ctx
        if msg.current != 2 or not ctx.router.is_for_us(msg):
            return
        lat, lon = (msg.x / 1e7, msg.y / 1e7) if msg.get_type() == "MISSION_ITEM_INT" else (msg.x, msg.y)
        if ctx.state.mode.number != ModeNumber.GUIDED:
            result = mavlink.MAV_MISSION_ERROR
        else:
            result = mavlink.MAV_MISSION_ERROR if self.go_to(lat, lon, None) else mavlink.MAV_MISSION_ACCEPTED
        ctx.router.send(ep, mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, msg.mission_type))

    # ------------------------------------------------------------ save waypoint
    def check_rc_switch(self, now_s: float) -> None:
        """Save a waypoint when the RC_SAVE_WP_CH switch goes high."""
        channel = int(self._ctx.params["RC_SAVE_WP_CH"])
        if channel <= 0:
            return
        value = self._ctx.pilot.channel_us(channel, now_s)
        if value is None:
            return
        if value >= _SWITCH_HIGH_US:
            if self._switch_high is False:
                refusal = self.save_waypoint()
                if refusal:
                    self._ctx.status.warning(refusal)
            self._switch_high = True
        elif value <= _SWITCH_LOW_US:
            self._switch_high = False

    def save_waypoint(self) -> str | None:
        """Append the boat's position as the next waypoint; None on success, else why not."""
        ctx = self._ctx
        if not ctx.state.position_ok:
            return "save waypoint: no position"
        service = ctx.mission_service
        mission = service.missions[MissionType.MISSION]
        items = list(mission.items) or [service.download_item(MissionType.MISSION, 0)]
        items.append(MissionItem(
            seq=len(items), frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=mavlink.MAV_CMD_NAV_WAYPOINT,
            param1=float(ctx.params["SAVE_WP_HOLD"]),
            x=int(round(ctx.state.nav.lat_deg * 1e7)), y=int(round(ctx.state.nav.lon_deg * 1e7)),
        ))
        try:
            service.replace(Mission(tuple(items), MissionType.MISSION))
        except (MissionError, OSError) as error:
            return f"save waypoint: {error}"
        ctx.status.info(f"Saved waypoint #{len(items) - 1}")
        return None
