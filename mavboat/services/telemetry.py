"""Telemetry streams: which messages go out on which link, how often, and what they say.

Each link keeps its own intervals, set by SET_MESSAGE_INTERVAL or REQUEST_DATA_STREAM
(ArduPilot's stream groups); REQUEST_MESSAGE sends one message once. The builders read
the vehicle's state and convert SI to MAVLink units here, at the edge.
"""

from __future__ import annotations

import logging
import math
from typing import Callable

from mavboat import __version__
from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService

logger = logging.getLogger(__name__)

Builder = Callable[[], "mavlink.MAVLink_message | None"]

# Default intervals in seconds for every link, as the research found ground stations need them.
DEFAULT_INTERVALS_S: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "SYS_STATUS": 1.0,
    "GLOBAL_POSITION_INT": 0.2,
    "ATTITUDE": 0.2,
    "GPS_RAW_INT": 0.5,
    "VFR_HUD": 0.5,
    "BATTERY_STATUS": 1.0,
    "EXTENDED_SYS_STATE": 1.0,
    "SERVO_OUTPUT_RAW": 0.5,
    "RC_CHANNELS": 0.5,
    "SYSTEM_TIME": 2.0,
    "HOME_POSITION": 10.0,
    "MISSION_CURRENT": 1.0,
    "NAV_CONTROLLER_OUTPUT": 0.5,
    "EKF_STATUS_REPORT": 1.0,
}

# REQUEST_DATA_STREAM groups, as ArduPilot fills them.
STREAM_GROUPS: dict[int, tuple[str, ...]] = {
    mavlink.MAV_DATA_STREAM_RAW_SENSORS: ("SCALED_IMU", "SCALED_PRESSURE"),
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT", "NAV_CONTROLLER_OUTPUT"),
    mavlink.MAV_DATA_STREAM_RC_CHANNELS: ("SERVO_OUTPUT_RAW", "RC_CHANNELS"),
    mavlink.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT",),
    mavlink.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    mavlink.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    mavlink.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME", "BATTERY_STATUS", "EXTENDED_SYS_STATE",
                                     "EKF_STATUS_REPORT"),
}
_ALWAYS_ON = ("HEARTBEAT",)


class Telemetry:
    """Sends each due stream on each link and answers the stream-control requests."""

    def __init__(self, router: Router, commands: CommandService) -> None:
        self._router = router
        self._builders: dict[str, Builder] = {}
        self._ids: dict[int, str] = {}
        self._next_due: dict[tuple[int, str], float] = {}
        self._name_due_s: dict[str, float] = {}  # per message: the earliest of its links' next times
        self._earliest_due_s = 0.0
        router.subscribe("REQUEST_DATA_STREAM", self._on_request_data_stream)
        commands.register(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, self._set_message_interval)
        commands.register(mavlink.MAV_CMD_REQUEST_MESSAGE, self._request_message)

    def add_builder(self, name: str, builder: Builder) -> None:
        """Make message ``name`` available to streams and requests."""
        msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
        self._builders[name] = builder
        self._ids[msg_id] = name

    def interval_s(self, ep: Endpoint, name: str) -> float:
        """Interval of ``name`` on ``ep`` (0 = off)."""
        if name in ep.stream_intervals_s:
            return ep.stream_intervals_s[name]
        return DEFAULT_INTERVALS_S.get(name, 0.0)

    def set_interval(self, ep: Endpoint, name: str, interval_s: float | None) -> None:
        """Set the interval of ``name`` on ``ep``; None restores the default."""
        if interval_s is None:
            ep.stream_intervals_s.pop(name, None)
        else:
            ep.stream_intervals_s[name] = interval_s
        self._next_due.pop((ep.index, name), None)
        self._name_due_s.pop(name, None)
        self._earliest_due_s = 0.0

    def update(self, now_s: float) -> None:
        """Send everything due at ``now_s``; a message due on several links is built and packed once."""
        if now_s + 1e-9 < self._earliest_due_s:
            return
        earliest = math.inf
        endpoints = self._router.endpoints
        next_due = self._next_due
        name_due_s = self._name_due_s
        for name, builder in self._builders.items():
            name_due = name_due_s.get(name, 0.0)
            if now_s + 1e-9 < name_due:
                if name_due < earliest:
                    earliest = name_due
                continue
            due_on = []
            name_due = math.inf
            for ep in endpoints:
                interval = self.interval_s(ep, name)
                if interval <= 0:
                    continue
                key = (ep.index, name)
                due = next_due.get(key, 0.0)
                if now_s + 1e-9 >= due:
                    due = max(due + interval, now_s + 0.5 * interval) if due else now_s + interval
                    next_due[key] = due
                    due_on.append(ep)
                name_due = min(name_due, due)
            name_due_s[name] = name_due
            earliest = min(earliest, name_due)
            if due_on:
                msg = builder()
                if msg is not None:
                    self._router.send_to(due_on, msg)
        self._earliest_due_s = earliest

    def send_now(self, name: str, ep: Endpoint | None = None) -> bool:
        """Build ``name`` and send it at once (to ``ep`` or to every link); False if it has nothing to say."""
        builder = self._builders.get(name)
        msg = builder() if builder else None
        if msg is None:
            return False
        if ep is None:
            self._router.broadcast(msg)
        else:
            self._router.send(ep, msg)
        return True

    def _set_message_interval(self, request: CommandRequest) -> CommandResult:
        msg_id = request.param(1)
        interval_us = request.param(2)
        if msg_id is None or interval_us is None:
            return CommandResult(mavlink.MAV_RESULT_DENIED, "SET_MESSAGE_INTERVAL needs a message id and interval")
        name = self._ids.get(int(msg_id))
        if name is None:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)
        if name in _ALWAYS_ON and not 0 <= interval_us <= 1e6:
            return CommandResult(mavlink.MAV_RESULT_DENIED, f"{name} must stay at 1 Hz or faster")
        if interval_us < 0:
            self.set_interval(request.endpoint, name, 0.0)
        elif interval_us == 0:
            self.set_interval(request.endpoint, name, None)
        else:
            self.set_interval(request.endpoint, name, max(interval_us * 1e-6, 0.01))
        return ACCEPTED

    def _request_message(self, request: CommandRequest) -> CommandResult:
        msg_id = request.param(1)
        name = self._ids.get(int(msg_id)) if msg_id is not None else None
        if name is None:
            return CommandResult(mavlink.MAV_RESULT_UNSUPPORTED)
        if not self.send_now(name, request.endpoint):
            return CommandResult(mavlink.MAV_RESULT_FAILED)
        return ACCEPTED

    def _on_request_data_stream(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        if msg.req_stream_id == mavlink.MAV_DATA_STREAM_ALL:
            names = [n for group in STREAM_GROUPS.values() for n in group]
        else:
            names = list(STREAM_GROUPS.get(msg.req_stream_id, ()))
        for name in names:
            if name not in self._builders or name in _ALWAYS_ON:
                continue
            if msg.start_stop == 0 or msg.req_message_rate == 0:
                self.set_interval(ep, name, 0.0)
            else:
                self.set_interval(ep, name, 1.0 / msg.req_message_rate)


def cdeg_0_360(angle_rad: float) -> int:
    """A heading in centidegrees, 0..35999 as MAVLink headings are."""
    return int(round(math.degrees(angle_rad) * 100.0)) % 36000


def version_word(version: str = __version__) -> int:
    """AUTOPILOT_VERSION.flight_sw_version: major, minor, patch, and FIRMWARE_VERSION_TYPE."""
    major, minor, patch = (int(part) for part in version.split(".")[:3])
    return (major << 24) | (minor << 16) | (patch << 8) | mavlink.FIRMWARE_VERSION_TYPE_DEV
