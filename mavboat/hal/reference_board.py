"""A reference IO board in Python: the firmware side of docs/io-board.md, small enough to port.

The loop a microcontroller runs, written out plainly:

1. every ``1 / imu_hz`` s send SCALED_IMU (accelerometer mG, gyro mrad/s, magnetometer mgauss);
2. every 40 ms send RC_CHANNELS while the receiver has a signal (none while it has not);
3. every second send HEARTBEAT;
4. take SERVO_OUTPUT_RAW: servo1 drives the rudder servo, servo3 the ESC, in microseconds;
5. 0.5 s without SERVO_OUTPUT_RAW (or 3 s without the computer's HEARTBEAT): safe outputs,
   rudder centred (1500 us) and motor stopped (1500 us), until SERVO_OUTPUT_RAW comes again.

What the board measures and drives is a ``BoardHardware``; ``StillBoat`` is a boat at rest
(level, pointing north, sticks centred), for trying a computer without a boat. The tests put
the SITL physics behind it. On a pty for a try-out:

    python -m mavboat.hal.reference_board --link /tmp/io-board     # then [io] port = "/dev/..."
"""

from __future__ import annotations

import argparse
import os
import select
import sys
import time
import tty
from pathlib import Path
from typing import Protocol

from mavboat.hal.io_board import (BOARD_COMPID, BOARD_SAFE_AFTER_S, HEARTBEAT_PERIOD_S, MILLI_G_M_S2, MILLI_GAUSS_T,
                                  MILLI_RAD)
from mavboat.mavlink import mavlink
from mavboat.state import Vector3

RC_PERIOD_S = 0.04
COMPUTER_SILENT_AFTER_S = 3.0
"""No HEARTBEAT from the computer for this long: outputs safe as well."""
SAFE_US = 1500
"""Rudder centred; the ESC's stop (forward only above it)."""
RUDDER_SERVO, THROTTLE_SERVO = 1, 3
INT16 = 32767


class BoardHardware(Protocol):
    """What the board's pins see and drive, in SI."""

    def imu(self) -> tuple[Vector3, Vector3, Vector3]:
        """Specific force (m/s^2), body rates (rad/s), magnetic field (tesla), in the board's axes."""
        ...

    def rc(self) -> tuple[int, ...] | None:
        """The receiver's channels in microseconds, or None while it has no signal."""
        ...

    def drive(self, rudder_us: int, throttle_us: int) -> None:
        """Set the rudder servo and the ESC pulses."""
        ...


class StillBoat:
    """A boat at rest: level, north, in a 48 uT field dipping 60 degrees; sticks centred, MANUAL."""

    def __init__(self) -> None:
        self.outputs_us = (SAFE_US, SAFE_US)

    def imu(self) -> tuple[Vector3, Vector3, Vector3]:
        return (0.0, 0.0, -9.80665), (0.0, 0.0, 0.0), (24e-6, 0.0, 41.6e-6)

    def rc(self) -> tuple[int, ...] | None:
        return (1500, 1500, 1500, 1500, 1500, 1500, 1500, 1000)

    def drive(self, rudder_us: int, throttle_us: int) -> None:
        self.outputs_us = (rudder_us, throttle_us)


def _clamp16(value: float) -> int:
    return max(-INT16, min(INT16, int(round(value))))


class ReferenceBoard:
    """The board's firmware: call ``step(now_s)`` often (every millisecond or so) with the board's clock."""

    def __init__(self, fd: int, hardware: BoardHardware, sysid: int = 1, imu_hz: float = 50.0) -> None:
        self.fd, self.hardware = fd, hardware
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=BOARD_COMPID)
        self._mav.robust_parsing = True
        self._imu_period_s = 1.0 / imu_hz
        self._next_imu_s = self._next_rc_s = self._next_heartbeat_s = 0.0
        self._last_servo_s = self._last_computer_s = -1e9
        self._start_s: float | None = None
        self.safe = True
        """True while the outputs are held safe."""
        self.servo_frames = 0

    def step(self, now_s: float) -> None:
        """Read what the computer sent, send what is due, fall back to safe outputs on silence."""
        if self._start_s is None:
            self._start_s = now_s
        self._receive(now_s)
        if now_s >= self._next_imu_s:
            self._next_imu_s = max(self._next_imu_s + self._imu_period_s, now_s)
            self._send_imu(now_s)
        if now_s >= self._next_rc_s:
            self._next_rc_s = now_s + RC_PERIOD_S
            channels = self.hardware.rc()
            if channels is not None:
                self._send_rc(now_s, channels)
        if now_s >= self._next_heartbeat_s:
            self._next_heartbeat_s = now_s + HEARTBEAT_PERIOD_S
            self._send(self._mav.heartbeat_encode(
                mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE))
        silent = (now_s - self._last_servo_s > BOARD_SAFE_AFTER_S
                  or now_s - self._last_computer_s > COMPUTER_SILENT_AFTER_S)
        if silent and not self.safe:
            self.safe = True
            self.hardware.drive(SAFE_US, SAFE_US)

    def _boot_ms(self, now_s: float) -> int:
        return int((now_s - (self._start_s or now_s)) * 1000) & 0xFFFFFFFF

    def _send_imu(self, now_s: float) -> None:
        accel, gyro, mag = self.hardware.imu()
        self._send(self._mav.scaled_imu_encode(
            self._boot_ms(now_s),
            *(_clamp16(a / MILLI_G_M_S2) for a in accel),
            *(_clamp16(g / MILLI_RAD) for g in gyro),
            *(_clamp16(m / MILLI_GAUSS_T) for m in mag),
        ))

    def _send_rc(self, now_s: float, channels: tuple[int, ...]) -> None:
        values = list(channels[:18]) + [65535] * (18 - min(len(channels), 18))
        self._send(self._mav.rc_channels_encode(self._boot_ms(now_s), min(len(channels), 18), *values, 255))

    def _send(self, msg: mavlink.MAVLink_message) -> None:
        try:
            os.write(self.fd, msg.pack(self._mav))
        except (BlockingIOError, InterruptedError):
            pass  # the computer is not reading: a sample lost, as on a UART
        except OSError:
            pass  # nobody on the other end (a pty with its port closed)

    def _receive(self, now_s: float) -> None:
        try:
            data = os.read(self.fd, 4096)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            return
        for msg in self._mav.parse_buffer(data) or []:
            kind = msg.get_type()
            if kind == "HEARTBEAT":
                self._last_computer_s = now_s
            elif kind == "SERVO_OUTPUT_RAW":
                self._last_servo_s = now_s
                self.servo_frames += 1
                self.safe = False
                self.hardware.drive(getattr(msg, f"servo{RUDDER_SERVO}_raw"), getattr(msg, f"servo{THROTTLE_SERVO}_raw"))


def open_pty(link: Path | None) -> tuple[int, str]:
    """A raw, non-blocking pseudo-terminal: (the board's end, the computer's device path), linked at ``link``."""
    board_fd, computer_fd = os.openpty()
    tty.setraw(board_fd)
    tty.setraw(computer_fd)
    os.set_blocking(board_fd, False)
    path = os.ttyname(computer_fd)
    os.close(computer_fd)
    if link is not None:
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(path)
    return board_fd, path


def main(argv: list[str] | None = None) -> int:
    """``python -m mavboat.hal.reference_board``: a still boat's IO board on a new pty."""
    parser = argparse.ArgumentParser(prog="python -m mavboat.hal.reference_board", description=__doc__.split("\n")[0])
    parser.add_argument("--link", type=Path, default=None, help="make this symlink point at the pty")
    parser.add_argument("--imu-hz", type=float, default=50.0, help="SCALED_IMU rate (50-200)")
    parser.add_argument("--sysid", type=int, default=1)
    args = parser.parse_args(argv)
    fd, path = open_pty(args.link)
    print(f"reference IO board on {path}" + (f" ({args.link})" if args.link else ""), file=sys.stderr, flush=True)
    board = ReferenceBoard(fd, StillBoat(), args.sysid, args.imu_hz)
    try:
        while True:
            select.select([fd], [], [], 0.002)
            board.step(time.monotonic())
    except KeyboardInterrupt:
        return 0
    finally:
        os.close(fd)


if __name__ == "__main__":
    sys.exit(main())
