"""The hardware backend: the GPS and the IO board on their serial ports, behind the same Backend as SITL.

Every sample is stamped on the vehicle's clock (the monotonic clock on the boat) when it
arrives. A port that fails is closed, announced (``drain_notices``) and opened again on its
path every half second until it answers; the receiver is configured again each time. The
IO board counts as gone when its port is, or when its IMU samples stop; it holds its own
outputs safe after 0.5 s without SERVO_OUTPUT_RAW, so the motor stops either way.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import serial

from mavboat.clock import Clock
from mavboat.hal.base import SensorEvent
from mavboat.hal.config import BoatConfig
from mavboat.hal.io_board import HEARTBEAT_PERIOD_S, IoBoardProtocol
from mavboat.hal.mounting import at_imu, rotation_matrix
from mavboat.hal.nmea_gps import NmeaGps
from mavboat.hal.rtcm import RtcmReassembler
from mavboat.hal.serial_port import PortChange, SerialPort
from mavboat.hal.ubx_gps import UbxGps
from mavboat.mavlink import mavlink
from mavboat.state import ActuatorCommand

BOARD_LOST_TEXT = "IO board lost: motor stopped"
"""What the ground stations hear when the IO board goes (the launcher puts an armed boat in HOLD on it)."""
SERVO_PERIOD_S = 0.02
"""SERVO_OUTPUT_RAW at most at the 50 Hz control rate, however fast the IMU comes."""


class PortOpenError(Exception):
    """A port that cannot be opened at start; ``port`` is the one."""

    def __init__(self, port: SerialPort, reason: str) -> None:
        super().__init__(f"{port.path}: cannot open: {reason}")
        self.port = port


class Notice(NamedTuple):
    """Something the ground stations should hear of (a STATUSTEXT)."""

    severity: int
    text: str


class HardwareBackend:
    """Sensors from the serial ports, actuators to the IO board; RTK corrections to the GPS."""

    def __init__(self, config: BoatConfig, clock: Clock, sysid: int, compid: int = 1) -> None:
        self.config, self._clock = config, clock
        self.gps_port = SerialPort("GPS", config.gps.port, config.gps.baud)
        self.io_port = SerialPort("IO board", config.io.port, config.io.baud)
        driver = NmeaGps if config.gps.protocol == "nmea" else UbxGps
        self.gps = driver(clock.now_s, config.gps.latency_s)
        self.board = IoBoardProtocol(sysid, compid, rotation_matrix(*config.io.imu_rotation_rad))
        self.rtcm = RtcmReassembler()
        self.heading_rad: Callable[[], float | None] = lambda: None
        """The boat's heading for the antenna lever arm (None while unknown)."""
        self._notices: list[Notice] = []
        self._board_alive = False
        self._next_heartbeat_s = 0.0
        self._next_servo_s = 0.0

    def open(self) -> None:
        """Open both ports now and configure the GPS; PortOpenError naming the port that cannot be opened."""
        for port in (self.gps_port, self.io_port):
            try:
                port.open()
            except (OSError, serial.SerialException) as exc:
                self.close()
                raise PortOpenError(port, str(exc)) from None
        self._configure_gps()

    def fds(self) -> list[int]:
        return [fd for fd in (self.gps_port.fd, self.io_port.fd) if fd is not None]

    @property
    def board_alive(self) -> bool:
        """True while the IO board's samples keep coming."""
        return self._board_alive

    def poll(self) -> list[SensorEvent]:
        now_s = self._clock.now_s()
        events: list[SensorEvent] = []
        for port in (self.gps_port, self.io_port):
            port.service(now_s)
        data = self.gps_port.read()
        if data:
            heading = self.heading_rad()
            offset = self.config.gps.antenna_offset_m
            events += [at_imu(fix, offset, heading) for fix in self.gps.feed(data)]
        data = self.io_port.read()
        if data:
            events += self.board.feed(data, now_s)
        for change in self.gps_port.changes() + self.io_port.changes():
            self._on_change(change)
        self._watch_board(now_s)
        return events

    def _on_change(self, change: PortChange) -> None:
        if change.up:
            self._notices.append(Notice(mavlink.MAV_SEVERITY_INFO, f"{change.name} port back"))
            if change.name == self.gps_port.name:
                self._configure_gps()
        else:
            self._notices.append(Notice(mavlink.MAV_SEVERITY_CRITICAL, f"{change.name} port lost"))
            if change.name == self.io_port.name:
                self.board.forget()

    def _watch_board(self, now_s: float) -> None:
        alive = self.board.alive(now_s)
        if alive != self._board_alive:
            self._board_alive = alive
            if alive:
                self._notices.append(Notice(mavlink.MAV_SEVERITY_INFO, "IO board up"))
            else:
                self._notices.append(Notice(mavlink.MAV_SEVERITY_CRITICAL, BOARD_LOST_TEXT))

    def drain_notices(self) -> list[Notice]:
        """What happened to the ports since the last call, oldest first."""
        notices, self._notices = self._notices, []
        return notices

    def _configure_gps(self) -> None:
        for command in self.gps.configure_commands():
            self.gps_port.write(command)

    def write(self, command: ActuatorCommand, armed: bool) -> None:
        now_s = self._clock.now_s()
        if now_s >= self._next_heartbeat_s:
            self._next_heartbeat_s = now_s + HEARTBEAT_PERIOD_S
            self.io_port.write(self.board.heartbeat_frame(armed))
        if now_s >= self._next_servo_s:
            self._next_servo_s = now_s + SERVO_PERIOD_S
            self.io_port.write(self.board.servo_frame(command, now_s))
        self.gps_port.flush()

    def inject_rtcm(self, flags: int, data: bytes) -> None:
        """One GPS_RTCM_DATA's payload; what it completes goes to the receiver as it came."""
        checked = self.rtcm.add(flags, data)
        if checked:
            self.gps_port.write(checked)

    def close(self) -> None:
        """Rudder centred and motor stopped on the board, then both ports closed."""
        if self.io_port.is_open:
            self.io_port.write(self.board.servo_frame(ActuatorCommand.safe(), self._clock.now_s()))
            self.io_port.write(self.board.heartbeat_frame(False))
        self.gps_port.close()
        self.io_port.close()
