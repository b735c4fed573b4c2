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

from mavboat.mavlink import mavlink
from mavboat.state import ActuatorCommand, BatteryState, GpsFix, ImuSample, RcInput
from mavboat.hal.base import SensorEvent

logger = logging.getLogger(__name__)

GAUSS_TO_TESLA = 1e-4
HPA_TO_PA = 100.0
RUDDER_CONTROL_INDEX = 2
THROTTLE_CONTROL_INDEX = 3
_LOCKSTEP_FLAG = 1
_UINT16_MAX = 65535


def imu_from_hil(msg: mavlink.MAVLink_message) -> ImuSample:
    """HIL_SENSOR (m/s^2, rad/s, gauss, hPa) as an ImuSample in SI."""
    return ImuSample(
        time_s=msg.time_usec * 1e-6,
        accel_m_s2=(msg.xacc, msg.yacc, msg.zacc),
        gyro_rad_s=(msg.xgyro, msg.ygyro, msg.zgyro),
        mag_t=(msg.xmag * GAUSS_TO_TESLA, msg.ymag * GAUSS_TO_TESLA, msg.zmag * GAUSS_TO_TESLA),
        pressure_pa=msg.abs_pressure * HPA_TO_PA,
        temperature_c=msg.temperature,
    )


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


def rc_from_hil(msg: mavlink.MAVLink_message) -> RcInput:
    """HIL_RC_INPUTS_RAW as an RcInput (12 channels)."""
    channels = tuple(int(getattr(msg, f"chan{i}_raw")) for i in range(1, 13))
    return RcInput(time_s=msg.time_usec * 1e-6, channels_us=channels, rssi=msg.rssi)


def battery_from_status(msg: mavlink.MAVLink_message, now_s: float) -> BatteryState:
    """BATTERY_STATUS (mV per cell or total in cell 0, cA, mAh, %) as a BatteryState."""
    cells = [v for v in msg.voltages if v != _UINT16_MAX]
    voltage_v = sum(cells) * 1e-3 if cells else math.nan
    current_a = msg.current_battery * 0.01 if msg.current_battery >= 0 else math.nan
    remaining = msg.battery_remaining / 100.0 if msg.battery_remaining >= 0 else None
    consumed = float(msg.current_consumed) if msg.current_consumed >= 0 else math.nan
    return BatteryState(now_s, voltage_v, current_a, consumed, remaining)


class HilLink:
    """The vehicle's end of the HIL link: a UDP socket on loopback and a bare MAVLink parser.

    The simulator's frames arrive as one datagram each; parsing a datagram in one
    ``parse_buffer`` call, without pymavlink's connection bookkeeping, keeps the lockstep
    hot path short. Replies go to whoever sent the last datagram.
    """

    def __init__(self, sysid: int, compid: int, host: str = "127.0.0.1", port: int = 0) -> None:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
        except OSError:
            self._sock.close()
            raise
        self._sock.setblocking(False)
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        self._peer: tuple[str, int] | None = None
        self.url = f"udpin:{host}:{self.local_port}"
        self.bad = 0

    @property
    def fd(self) -> int:
        return self._sock.fileno()

    @property
    def local_port(self) -> int:
        return self._sock.getsockname()[1]

    def receive(self) -> list[mavlink.MAVLink_message]:
        """Every message of every waiting datagram; malformed bytes are counted and skipped."""
        messages: list[mavlink.MAVLink_message] = []
        while True:
            try:
                data, self._peer = self._sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return messages
            except OSError as exc:
                if exc.errno == errno.ECONNREFUSED:
                    continue
                raise
            try:
                parsed = self._mav.parse_buffer(data) or []
            except Exception as exc:  # hostile bytes must not end the loop
                self.bad += 1
                logger.debug("undecodable HIL datagram: %s", exc)
                continue
            for msg in parsed:
                if msg.get_type() == "BAD_DATA":
                    self.bad += 1
                else:
                    messages.append(msg)

    def send(self, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` to the simulator (nothing until it has spoken)."""
        if self._peer is not None:
            try:
                self._sock.sendto(msg.pack(self._mav), self._peer)
            except OSError as exc:
                logger.debug("HIL send failed: %s", exc)

    def close(self) -> None:
        self._sock.close()


class HilBackend:
    """Listens on a HIL port for the simulator and answers it in lockstep."""

    def __init__(self, endpoint: HilLink) -> None:
        self._endpoint = endpoint
        self._pending_sensor_usec: int | None = None
        self._answered_usec = -1
        self._last_reply: mavlink.MAVLink_message | None = None
        self._last_time_s = 0.0

    @property
    def url(self) -> str:
        return self._endpoint.url

    def fds(self) -> list[int]:
        fd = self._endpoint.fd
        return [fd] if fd is not None else []

    def poll(self) -> list[SensorEvent]:
        events: list[SensorEvent] = []
        for msg in self._endpoint.receive():
            event = self.convert(msg)
            if event is not None:
                events.append(event)
        return events

    def convert(self, msg: mavlink.MAVLink_message) -> SensorEvent | None:
        """The sensor event a simulator message carries (None for repeats and other messages)."""
        kind = msg.get_type()
        if kind == "HIL_SENSOR":
            if msg.time_usec == self._answered_usec and self._last_reply is not None:
                self._endpoint.send(self._last_reply)  # our answer was lost: say it again
                return None
            if msg.time_usec <= self._answered_usec or msg.time_usec == self._pending_sensor_usec:
                return None  # a stale or repeated step
            sample = imu_from_hil(msg)
            self._pending_sensor_usec = msg.time_usec
            self._last_time_s = sample.time_s
            return sample
        if kind == "HIL_GPS":
            return gps_from_hil(msg)
        if kind == "HIL_RC_INPUTS_RAW":
            return rc_from_hil(msg)
        if kind == "BATTERY_STATUS":
            return battery_from_status(msg, self._last_time_s)
        return None

    def write(self, command: ActuatorCommand, armed: bool) -> None:
        if self._pending_sensor_usec is None:
            return
        controls = [0.0] * 16
        controls[RUDDER_CONTROL_INDEX] = float(command.rudder)
        controls[THROTTLE_CONTROL_INDEX] = float(command.throttle)
        mode = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        reply = mavlink.MAVLink_hil_actuator_controls_message(self._pending_sensor_usec, controls, mode, _LOCKSTEP_FLAG)
        self._endpoint.send(reply)
        self._last_reply = reply
        self._answered_usec = self._pending_sensor_usec
        self._pending_sensor_usec = None

    def close(self) -> None:
        self._endpoint.close()
