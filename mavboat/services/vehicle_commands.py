"""Commands about the vehicle itself: arm and disarm, modes, home, capabilities, reboot.

COMPONENT_ARM_DISARM (param2 21196 forces), DO_SET_MODE and the SET_MODE message (answered
with a COMMAND_ACK for command 11, as ArduPilot does), GET_HOME_POSITION, DO_SET_HOME (here,
or a given point), REQUEST_AUTOPILOT_CAPABILITIES, PREFLIGHT_REBOOT_SHUTDOWN (reboot only,
disarmed only).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from mission.geodesy import navigable
from mavboat.arming import Arming
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.modes.switch import ModeSwitch
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.services.telemetry import Telemetry
from mavboat.state import HOME_ALT_MAX_M, HOME_ALT_MIN_M, Home
from mavboat.vehicle_state import VehicleState

FORCE_ARM_MAGIC = 21196


@dataclass(frozen=True)
class VehicleCommandContext:
    """What these commands may change: arming, the mode, home, a reboot request."""

    state: VehicleState
    router: Router
    commands: CommandService
    telemetry: Telemetry
    arming: Arming
    modes: ModeSwitch
    set_home: Callable[[Home, str], None]
    request_reboot: Callable[[], None]


class VehicleCommands:
    """Registers the handlers for the vehicle's own commands."""

    def __init__(self, ctx: VehicleCommandContext) -> None:
        self._ctx = ctx
        register = ctx.commands.register
        register(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, self._arm_disarm)
        register(mavlink.MAV_CMD_DO_SET_MODE, self._set_mode)
        register(mavlink.MAV_CMD_GET_HOME_POSITION, self._get_home)
        register(mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, self._capabilities)
        register(mavlink.MAV_CMD_DO_SET_HOME, self._set_home)
        register(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, self._reboot)
        ctx.router.subscribe("SET_MODE", self._on_set_mode)

    def _arm_disarm(self, request: CommandRequest) -> CommandResult:
        if request.param(1) is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "arm/disarm: param1 not given")
        if request.param(1) < 0.5:
            self._ctx.arming.disarm("ground station")
            return ACCEPTED
        refusal = self._ctx.arming.arm(force=request.param(2) == FORCE_ARM_MAGIC)
        if refusal:
            return CommandResult(mavlink.MAV_RESULT_FAILED, refusal)
        return ACCEPTED

    def _set_mode(self, request: CommandRequest) -> CommandResult:
        base_mode = int(request.param(1) or 0)
        custom_mode = request.param(2)
        if not base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED or custom_mode is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set mode: only custom modes are supported")
        if self._ctx.modes.set_mode(int(custom_mode), "ground station"):
            return CommandResult(mavlink.MAV_RESULT_DENIED)
        return ACCEPTED

    def _on_set_mode(self, ep, msg) -> None:
        ctx = self._ctx
        if msg.target_system not in (0, ctx.router.sysid):
            return
        if msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            refusal = ctx.modes.set_mode(int(msg.custom_mode), "ground station")
            result = CommandResult(mavlink.MAV_RESULT_DENIED if refusal else mavlink.MAV_RESULT_ACCEPTED)
        else:
            result = CommandResult(mavlink.MAV_RESULT_DENIED, "set mode: only custom modes are supported")
        # ArduPilot answers SET_MODE with a COMMAND_ACK for command 11.
        ctx.commands.acknowledge(ep, mavlink.MAVLINK_MSG_ID_SET_MODE, result, msg.get_srcSystem(), msg.get_srcComponent())

    def _reboot(self, request: CommandRequest) -> CommandResult:
        if int(request.param(1) or 0) != 1:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)
        if self._ctx.state.armed:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "Reboot: disarm first")
        self._ctx.request_reboot()
        return CommandResult(mavlink.MAV_RESULT_ACCEPTED, "Rebooting")

    def _get_home(self, request: CommandRequest) -> CommandResult:
        if not self._ctx.telemetry.send_now("HOME_POSITION", request.endpoint):
            return CommandResult(mavlink.MAV_RESULT_FAILED)
        return ACCEPTED

    def _capabilities(self, request: CommandRequest) -> CommandResult:
        self._ctx.telemetry.send_now("AUTOPILOT_VERSION", request.endpoint)
        return ACCEPTED

    def _set_home(self, request: CommandRequest) -> CommandResult:
        state = self._ctx.state
        if (request.param(1) or 0.0) >= 0.5:
            if not state.position_ok:
                return CommandResult(mavlink.MAV_RESULT_FAILED, "set home: no position")
            self._ctx.set_home(Home(state.nav.lat_deg, state.nav.lon_deg, state.nav.alt_m), "here")
            state.home_set_explicitly = True
            return ACCEPTED
        lat, lon = request.lat_deg, request.lon_deg
        if lat is None or lon is None or not navigable(lat, lon) or (lat == 0 and lon == 0):
            return CommandResult(mavlink.MAV_RESULT_DENIED, "set home: invalid position")
        alt = request.param(7)
        if alt is not None and not HOME_ALT_MIN_M <= alt <= HOME_ALT_MAX_M:
            return CommandResult(mavlink.MAV_RESULT_DENIED, f"set home: altitude {alt:g} m out of range")
        self._ctx.set_home(Home(lat, lon, alt if alt is not None else 0.0), "ground station")
        state.home_set_explicitly = True
        return ACCEPTED
