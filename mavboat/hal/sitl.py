"""The SITL backend: the vehicle side of PX4's HIL MAVLink interface, in lockstep.

The simulator sends HIL_GPS, HIL_RC_INPUTS_RAW and BATTERY_STATUS, then HIL_SENSOR;
the vehicle answers each HIL_SENSOR with HIL_ACTUATOR_CONTROLS carrying the same
time_usec, and only then does simulated time move on. controls[2] is the rudder
(-1..1, + turns to starboard) and controls[3] the throttle (0..1).
"""

from __future__ import annotations

import errno
import logging
import math
import socket
from operator import attrgetter

from mavboat.link.wire import FrameEncoder, FrameSplitter, PayloadLayout, layouts_for
from mavboat.mavlink import mavlink
from mavboat.state import ActuatorCommand, BatteryState, GpsFix, ImuSample, RcInput
from mavboat.hal.base import SensorEvent

logger = logging.getLogger(__name__)

GAUSS_TO_TESLA = 1e-4
HPA_TO_PA = 100.0
RUDDER_CONTROL_INDEX = 2
THROTTLE_CONTROL_INDEX = 3
_LOCKSTEP_FLAG = 1
_DISARMED_MODE = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
_ARMED_MODE = _DISARMED_MODE | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_UINT16_MAX = 65535
_new_record = tuple.__new__
_HIL_SENSOR = mavlink.MAVLINK_MSG_ID_HIL_SENSOR
_HIL_GPS = mavlink.MAVLINK_MSG_ID_HIL_GPS
_HIL_RC_INPUTS_RAW = mavlink.MAVLINK_MSG_ID_HIL_RC_INPUTS_RAW
_BATTERY_STATUS = mavlink.MAVLINK_MSG_ID_BATTERY_STATUS


def imu_from_hil(msg: mavlink.MAVLink_message) -> ImuSample:
    """HIL_SENSOR (m/s^2, rad/s, gauss, hPa) as an ImuSample in SI.

    Built with ``tuple.__new__`` in field order: a NamedTuple's keyword constructor is a
    Python function, a quarter of a microsecond at 100 samples a second.
    """
    return _new_record(ImuSample, (
        msg.time_usec * 1e-6,  # time_s
        (msg.xacc, msg.yacc, msg.zacc),  # accel_m_s2
        (msg.xgyro, msg.ygyro, msg.zgyro),  # gyro_rad_s
        (msg.xmag * GAUSS_TO_TESLA, msg.ymag * GAUSS_TO_TESLA, msg.zmag * GAUSS_TO_TESLA),  # mag_t
        msg.abs_pressure * HPA_TO_PA,  # pressure_pa
        msg.temperature,  # temperature_c
    ))


def gps_from_hil(msg: mavlink.MAVLink_message) -> GpsFix:
    """HIL_GPS (degE7, mm, cm/s) as a GpsFix in SI."""
    return GpsFix(
        time_s=msg.time_usec * 1e-6,
        lat_deg=msg.lat / 1e7,
        lon_deg=msg.lon / 1e7,
        alt_m=msg.alt * 1e-3,
        vel_ned_m_s=(msg.vn * 0.01, msg.ve * 0.01, msg.vd * 0.01),
        fix_type=msg.fix_type,
        satellites=msg.satellites_visible,
        eph_m=msg.eph * 0.01 if msg.eph != _UINT16_MAX else math.inf,
        epv_m=msg.epv * 0.01 if msg.epv != _UINT16_MAX else math.inf,
    )


_RC_CHANNELS = attrgetter(*(f"chan{i}_raw" for i in range(1, 13)))


def rc_from_hil(msg: mavlink.MAVLink_message) -> RcInput:
    """HIL_RC_INPUTS_RAW as an RcInput (12 channels)."""
    return RcInput(time_s=msg.time_usec * 1e-6, channels_us=_RC_CHANNELS(msg), rssi=msg.rssi)


def battery_from_status(msg: mavlink.MAVLink_message, now_s: float) -> BatteryState:
    """BATTERY_STATUS (mV per cell or total in cell 0, cA, mAh, %) as a BatteryState."""
    cells = [v for v in msg.voltages if v != _UINT16_MAX]
    voltage_v = sum(cells) * 1e-3 if cells else math.nan
    current_a = msg.current_battery * 0.01 if msg.current_battery >= 0 else math.nan
    remaining = msg.battery_remaining / 100.0 if msg.battery_remaining >= 0 else None
    consumed = float(msg.current_consumed) if msg.current_consumed >= 0 else math.nan
    return BatteryState(now_s, voltage_v, current_a, consumed, remaining)


HIL_MESSAGES = (
    mavlink.MAVLink_hil_sensor_message,
    mavlink.MAVLink_hil_gps_message,
    mavlink.MAVLink_hil_rc_inputs_raw_message,
    mavlink.MAVLink_battery_status_message,
)
"""What the simulator sends on the HIL link."""
HIL_LAYOUTS = layouts_for(HIL_MESSAGES)
ACTUATOR_LAYOUT = PayloadLayout(mavlink.MAVLink_hil_actuator_controls_message)
"""What the vehicle answers each lockstep frame with."""


class HilLink:
    """The vehicle's end of the HIL link: a UDP socket on loopback, cut into checked MAVLink frames.

    The simulator's frames arrive as one datagram each; a ``FrameSplitter`` takes them apart
    without pymavlink's byte-by-byte parser, which keeps the lockstep hot path short.
    Replies go to whoever sent the last datagram.
    """

    def __init__(self, sysid: int, compid: int, host: str = "127.0.0.1", port: int = 0) -> None:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
        except OSError:
            self._sock.close()
            raise
        self._sock.setblocking(False)
        self.encoder = FrameEncoder(sysid, compid)
        self.splitter = FrameSplitter(HIL_LAYOUTS)
        self._peer: tuple[str, int] | None = None
        self.url = f"udpin:{host}:{self.local_port}"

    @property
    def fd(self) -> int:
        return self._sock.fileno()

    @property
    def local_port(self) -> int:
        return self._sock.getsockname()[1]

    @property
    def bad(self) -> int:
        """Skipped runs of bytes that were no good frame of a HIL message."""
        return self.splitter.counts.bad + self.splitter.counts.unknown

    def receive(self) -> list[tuple[int, bytes, bytes]]:
        """``(msgid, frame, payload)`` of every good frame of the next waiting datagram ([] if none).

        One datagram per call: the loop waits on the socket, which stays readable while more
        are queued, and the simulator sends one per frame, so reading on until EAGAIN would
        cost a system call per frame for nothing.
        """
        while True:
            try:
                data, self._peer = self._sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return []
            except OSError as exc:
                if exc.errno == errno.ECONNREFUSED:
                    continue
                raise
            return self.splitter.frames(data)

    def send(self, packet: bytes) -> None:
        """Send a frame to the simulator (nothing until it has spoken)."""
        if self._peer is not None:
            try:
                self._sock.sendto(packet, self._peer)
            except OSError as exc:
                logger.debug("HIL send failed: %s", exc)

    def close(self) -> None:
        self._sock.close()


class InProcessHilLink:
    """A HIL link inside one process (tests, benchmarks): keeps the last frame the vehicle sent.

    The simulator's messages go to ``HilBackend.convert`` directly, so nothing is received here.
    """

    fd = None
    url = "in-process"

    def __init__(self, sysid: int = 1, compid: int = 1) -> None:
        self.encoder = FrameEncoder(sysid, compid)
        self.last: bytes | None = None
        self._replies = FrameSplitter({ACTUATOR_LAYOUT.msgid: ACTUATOR_LAYOUT})

    def send(self, packet: bytes) -> None:
        self.last = packet

    def receive(self) -> list[tuple[int, bytes, bytes]]:
        return []

    def last_controls(self) -> tuple[float, ...]:
        """controls[] of the last HIL_ACTUATOR_CONTROLS sent."""
        ((_, _, payload),) = self._replies.frames(self.last or b"")
        return ACTUATOR_LAYOUT.decode(payload).controls

    def close(self) -> None:
        pass


class HilBackend:
    """Listens on a HIL port for the simulator and answers it in lockstep."""

    def __init__(self, endpoint: HilLink) -> None:
        self._endpoint = endpoint
        self._pending_sensor_usec: int | None = None
        self._answered_usec = -1
        self._last_reply: bytes | None = None
        self._last_time_s = 0.0

    @property
    def url(self) -> str:
        return self._endpoint.url

    def fds(self) -> list[int]:
        fd = self._endpoint.fd
        return [fd] if fd is not None else []

    def poll(self) -> list[SensorEvent]:
        events: list[SensorEvent] = []
        for msgid, _, payload in self._endpoint.receive():
            event = self.convert(msgid, HIL_LAYOUTS[msgid].decode(payload))
            if event is not None:
                events.append(event)
        return events

    def convert(self, msgid: int, msg) -> SensorEvent | None:
        """The sensor event of message ``msgid`` (None for repeats and other messages).

        ``msg`` has the message's fields as attributes: a decoded payload or a pymavlink message.
        """
        if msgid == _HIL_SENSOR:
            if msg.time_usec == self._answered_usec and self._last_reply is not None:
                self._endpoint.send(self._last_reply)  # our answer was lost: say it again
                return None
            if msg.time_usec <= self._answered_usec or msg.time_usec == self._pending_sensor_usec:
                return None  # a stale or repeated step
            sample = imu_from_hil(msg)
            self._pending_sensor_usec = msg.time_usec
            self._last_time_s = sample.time_s
            return sample
        if msgid == _HIL_GPS:
            return gps_from_hil(msg)
        if msgid == _HIL_RC_INPUTS_RAW:
            return rc_from_hil(msg)
        if msgid == _BATTERY_STATUS:
            return battery_from_status(msg, self._last_time_s)
        return None

    def write(self, command: ActuatorCommand, armed: bool) -> None:
        if self._pending_sensor_usec is None:
            return
        controls = [0.0] * 16
        controls[RUDDER_CONTROL_INDEX] = float(command.rudder)
        controls[THROTTLE_CONTROL_INDEX] = float(command.throttle)
        mode = _ARMED_MODE if armed else _DISARMED_MODE
        payload = ACTUATOR_LAYOUT.pack_flat(self._pending_sensor_usec, _LOCKSTEP_FLAG, *controls, mode)
        reply = self._endpoint.encoder.frame(ACTUATOR_LAYOUT.msgid, ACTUATOR_LAYOUT.crc_extra_byte, payload)
        self._endpoint.send(reply)
        self._last_reply = reply
        self._answered_usec = self._pending_sensor_usec
        self._pending_sensor_usec = None

    def close(self) -> None:
        self._endpoint.close()
