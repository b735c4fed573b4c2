"""The command microservice: COMMAND_LONG and COMMAND_INT in, exactly one COMMAND_ACK out.

Handlers are registered per MAV_CMD by the parts that own them. A command nobody
handles is answered MAV_RESULT_UNSUPPORTED, never with silence. NaN parameters
mean "not given" (MAVSDK sends NaN for unused fields) and reach handlers as None.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class CommandRequest:
    """A decoded command: params 1-7 (None when NaN), and who asked on which link."""

    command: int
    params: tuple[float | None, ...]
    frame: int | None
    is_int: bool
    source_system: int
    source_component: int
    endpoint: Endpoint

    def param(self, index: int, default: float | None = None) -> float | None:
        """Parameter ``index`` (1-7), or ``default`` when it was not given."""
        value = self.params[index - 1]
        return default if value is None else value

    @property
    def lat_deg(self) -> float | None:
        """Latitude from param5 (degE7 in COMMAND_INT, degrees in COMMAND_LONG)."""
        value = self.params[4]
        if value is None:
            return None
        return value / 1e7 if self.is_int else value

    @property
    def lon_deg(self) -> float | None:
        """Longitude from param6 (degE7 in COMMAND_INT, degrees in COMMAND_LONG)."""
        value = self.params[5]
        if value is None:
            return None
        return value / 1e7 if self.is_int else value


@dataclass(frozen=True)
class CommandResult:
    """What a handler answers: a MAV_RESULT and an optional reason shown as STATUSTEXT."""

    result: int
    reason: str | None = None
    result_param2: int = 0


ACCEPTED = CommandResult(mavlink.MAV_RESULT_ACCEPTED)
UNSUPPORTED = CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)

CommandHandler = Callable[[CommandRequest], CommandResult]


def _given(value: float) -> float | None:
    return None if isinstance(value, float) and math.isnan(value) else value


class CommandService:
    """Routes commands to their handlers and acknowledges each one on the link it came from."""

    def __init__(self, router: Router, announce: Callable[[int, str], None]) -> None:
        self._router = router
        self._announce = announce
        self._handlers: dict[int, CommandHandler] = {}
        router.subscribe("COMMAND_LONG", self._on_long)
        router.subscribe("COMMAND_INT", self._on_int)

    def register(self, command: int, handler: CommandHandler) -> None:
        """Make ``handler`` answer ``command`` (one handler per command)."""
        if command in self._handlers:
            raise ValueError(f"command {command} already has a handler")
        self._handlers[command] = handler

    def _on_long(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        params = tuple(_given(float(getattr(msg, f"param{i}"))) for i in range(1, 8))
        self._dispatch(ep, msg, CommandRequest(msg.command, params, None, False, msg.get_srcSystem(), msg.get_srcComponent(), ep))

    def _on_int(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        params = (
            _given(float(msg.param1)),
            _given(float(msg.param2)),
            _given(float(msg.param3)),
            _given(float(msg.param4)),
            float(msg.x) if msg.x != 2**31 - 1 else None,
            float(msg.y) if msg.y != 2**31 - 1 else None,
            _given(float(msg.z)),
        )
        self._dispatch(ep, msg, CommandRequest(msg.command, params, msg.frame, True, msg.get_srcSystem(), msg.get_srcComponent(), ep))

    def _dispatch(self, ep: Endpoint, msg: mavlink.MAVLink_message, request: CommandRequest) -> None:
        handler = self._handlers.get(request.command)
        infinite = [i for i, value in enumerate(request.params, start=1) if value is not None and math.isinf(value)]
        if handler is None:
            outcome = UNSUPPORTED
        elif infinite:
            outcome = CommandResult(mavlink.MAV_RESULT_DENIED, f"command {request.command}: param{infinite[0]} is infinite")
        else:
            try:
                outcome = handler(request)
            except Exception:
                logger.exception("command %d failed", request.command)
                outcome = CommandResult(mavlink.MAV_RESULT_FAILED, "command failed: internal error")
        if outcome.reason:
            severity = mavlink.MAV_SEVERITY_INFO if outcome.result == mavlink.MAV_RESULT_ACCEPTED else mavlink.MAV_SEVERITY_WARNING
            self._announce(severity, outcome.reason)
        self.acknowledge(ep, request.command, outcome, request.source_system, request.source_component)

    def acknowledge(self, ep: Endpoint, command: int, outcome: CommandResult, target_system: int, target_component: int) -> None:
        """Send COMMAND_ACK for ``command`` to the requester."""
        ack = mavlink.MAVLink_command_ack_message(
            command, outcome.result, 0, outcome.result_param2, target_system, target_component
        )
        self._router.send(ep, ack)
