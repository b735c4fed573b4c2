"""Commands and messages that steer the boat: start the mission, go home, go there, save a point.

MISSION_START, NAV_RETURN_TO_LAUNCH, DO_SET_MISSION_CURRENT / MISSION_SET_CURRENT,
DO_REPOSITION / SET_POSITION_TARGET_GLOBAL_INT / a "go here" MISSION_ITEM (current = 2),
DO_CHANGE_SPEED, DO_SET_SERVO, and DO_AUX_FUNCTION "save waypoint" (ArduPilot's function 7),
which appends the boat's position to the mission, as the seed recorded points while driven.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mission.errors import MissionError
from mission.items import Mission, MissionItem, MissionType
from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.params import ParamSpec, ParamType
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle

PARAMS = (
    ParamSpec("RC_SAVE_WP_CH", ParamType.INT8, 7, 0, 16, "", "RC channel whose switch (high) saves a waypoint; 0 = none"),
    ParamSpec("SAVE_WP_HOLD", ParamType.REAL32, 0.0, 0.0, 3600.0, "s", "Hold time given to a waypoint saved at the boat"),
)

AUX_FUNCTION_SAVE_WAYPOINT = 7
AUX_SWITCH_HIGH = 2
_SWITCH_HIGH_US = 1800
_SWITCH_LOW_US = 1200
_POSITION_TYPE_MASK_IGNORE_POSITION = 0b111


class NavCommands:
    """Registers the handlers; keeps the RC save-waypoint switch's last position."""

    def __init__(self, vehicle: "Vehicle") -> None:
        self._vehicle = vehicle
        self._switch_high: bool | None = None
        register = vehicle.commands.register
        register(mavlink.MAV_CMD_MISSION_START, self._mission_start)
        register(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, self._return_to_launch)
        register(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, self._set_mission_current)
        register(mavlink.MAV_CMD_DO_REPOSITION, self._reposition)
        register(mavlink.MAV_CMD_DO_CHANGE_SPEED, self._change_speed)
        register(mavlink.MAV_CMD_DO_SET_SERVO, self._set_servo)
        register(mavlink.MAV_CMD_DO_AUX_FUNCTION, self._aux_function)
        vehicle.router.subscribe("MISSION_SET_CURRENT", self._on_mission_set_current)
        vehicle.router.subscribe("SET_POSITION_TARGET_GLOBAL_INT", self._on_position_target)
        vehicle.router.subscribe("MISSION_ITEM_INT", self._on_guided_item)
        vehicle.router.subscribe("MISSION_ITEM", self._on_guided_item)

    # ------------------------------------------------------------ commands
    def _mission_start(self, request: CommandRequest) -> CommandResult:
        vehicle = self._vehicle
        if not vehicle.missions.has_mission:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "No Mission. Can't start.")
        first = request.param(1)
        if first is not None and first >= 1:
            refusal = vehicle.missions.set_current(int(first), vehicle.clock.now_s())
            if refusal:
                return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        refusal = vehicle.set_mode(ModeNumber.AUTO, "mission start")
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _return_to_launch(self, request: CommandRequest) -> CommandResult:
        if self._vehicle.set_mode(ModeNumber.RTL, "ground station"):
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _set_mission_current(self, request: CommandRequest) -> CommandResult:
        seq = request.param(1)
        if seq is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set current: no item given")
        refusal = self._vehicle.missions.set_current(
            max(1, int(seq)), self._vehicle.clock.now_s(), reset_jumps=(request.param(2) or 0) >= 1)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _reposition(self, request: CommandRequest) -> CommandResult:
        vehicle = self._vehicle
        lat, lon = request.lat_deg, request.lon_deg
        if lat is None or lon is None or not (-90 <= lat <= 90 and -180 <= lon <= 180):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "reposition: invalid position")
        change_mode = int(request.param(2) or 0) & mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if vehicle.mode.number != ModeNumber.GUIDED:
            if not change_mode:
                return CommandResult(mavlink.MAV_RESULT_DENIED, "reposition: not in GUIDED")
            if vehicle.set_mode(ModeNumber.GUIDED, "reposition"):
                return CommandResult(mavlink.MAV_RESULT_DENIED)
        refusal = vehicle.guided_go_to(lat, lon, request.param(1))
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _change_speed(self, request: CommandRequest) -> CommandResult:
        speed = request.param(2)
        limit = self._vehicle.params.spec("WP_SPEED").maximum
        if speed is None or not 0 < speed <= limit:
            return CommandResult(mavlink.MAV_RESULT_DENIED, f"change speed: 0 < speed <= {limit:g} m/s")
        refusal = self._vehicle.change_speed(speed)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_DENIED, refusal)
        return ACCEPTED

    def _set_servo(self, request: CommandRequest) -> CommandResult:
        channel, pwm = request.param(1), request.param(2)
        if channel is None or pwm is None or not 1 <= channel <= 16 or not 500 <= pwm <= 2500:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set servo: channel 1-16, 500-2500 us")
        if int(channel) in (1, 3):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set servo: 1 and 3 are rudder and motor")
        self._vehicle.set_servo(int(channel), int(pwm))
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

    # ------------------------------------------------------------ messages
    def _on_mission_set_current(self, ep, msg) -> None:
        if not self._vehicle.router.is_for_us(msg):
            return
        refusal = self._vehicle.missions.set_current(max(1, msg.seq), self._vehicle.clock.now_s())
        if refusal:
            self._vehicle.status.warning(refusal)

    def _on_position_target(self, ep, msg) -> None:
        vehicle = self._vehicle
        if not vehicle.router.is_for_us(msg) or vehicle.mode.number != ModeNumber.GUIDED:
            return
        if msg.type_mask & _POSITION_TYPE_MASK_IGNORE_POSITION == _POSITION_TYPE_MASK_IGNORE_POSITION:
            return
        refusal = vehicle.guided_go_to(msg.lat_int / 1e7, msg.lon_int / 1e7, None)
        if refusal:
            vehicle.status.warning(refusal)

    def _on_guided_item(self, ep, msg) -> None:
        vehicle = self._vehicle
        if msg.current != 2 or not vehicle.router.is_for_us(msg):
            return
        lat, lon = (msg.x / 1e7, msg.y / 1e7) if msg.get_type() == "MISSION_ITEM_INT" else (msg.x, msg.y)
        if vehicle.mode.number != ModeNumber.GUIDED:
            result = mavlink.MAV_MISSION_ERROR
        else:
            result = mavlink.MAV_MISSION_ERROR if vehicle.guided_go_to(lat, lon, None) else mavlink.MAV_MISSION_ACCEPTED
        vehicle.router.send(ep, mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, msg.mission_type))

    # ------------------------------------------------------------ save waypoint
    def check_rc_switch(self, now_s: float) -> None:
        """Save a waypoint when the RC_SAVE_WP_CH switch goes high."""
        channel = int(self._vehicle.params["RC_SAVE_WP_CH"])
        if channel <= 0:
            return
        value = self._vehicle.pilot.channel_us(channel, now_s)
        if value is None:
            return
        if value >= _SWITCH_HIGH_US:
            if self._switch_high is False:
                refusal = self.save_waypoint()
                if refusal:
                    self._vehicle.status.warning(refusal)
            self._switch_high = True
        elif value <= _SWITCH_LOW_US:
            self._switch_high = False

    def save_waypoint(self) -> str | None:
        """Append the boat's position as the next waypoint; None on success, else why not."""
        vehicle = self._vehicle
        if not vehicle.position_ok:
            return "save waypoint: no position"
        service = vehicle.mission_service
        mission = service.missions[MissionType.MISSION]
        items = list(mission.items) or [service.download_item(MissionType.MISSION, 0)]
        items.append(MissionItem(
            seq=len(items), frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=mavlink.MAV_CMD_NAV_WAYPOINT,
            param1=float(vehicle.params["SAVE_WP_HOLD"]),
            x=int(round(vehicle.nav.lat_deg * 1e7)), y=int(round(vehicle.nav.lon_deg * 1e7)),
        ))
        try:
            service.replace(Mission(tuple(items), MissionType.MISSION))
        except (MissionError, OSError) as error:
            return f"save waypoint: {error}"
        vehicle.status.info(f"Saved waypoint #{len(items) - 1}")
        return None
