"""A serial port that may disappear and come back: opened with pyserial, read and written without blocking.

pyserial opens the device and sets it raw at the baud rate; the bytes then go through the
descriptor directly (``os.read``/``os.write``, non-blocking), one system call each. A read or
write error (a USB adapter pulled out, a pty whose other end closed) closes the port and
says so; ``service`` opens the same path again every ``retry_s`` (a ``/dev/serial/by-id``
symlink is followed again, so the device may come back under another ttyUSB number).
"""

from __future__ import annotations

import errno
import os
import termios
from pathlib import Path
from typing import NamedTuple

import serial

RETRY_S = 0.5
"""Time between two attempts to open a lost port."""
READ_CHUNK = 4096
MAX_PENDING_WRITE = 65536
"""Bytes held for a port that cannot take them yet; older ones are dropped beyond this."""


class PortChange(NamedTuple):
    """A port went away (``up`` False, with the reason) or came back (``up`` True)."""

    name: str
    path: Path
    up: bool
    reason: str = ""


class SerialPort:
    """One device path at one baud rate, reopened whenever it comes back."""

    def __init__(self, name: str, path: Path, baud: int, retry_s: float = RETRY_S) -> None:
        self.name, self.path, self.baud, self.retry_s = name, path, baud, retry_s
        self._serial: serial.Serial | None = None
        self._next_try_s = 0.0
        self._pending = bytearray()
        self.dropped_bytes = 0
        """Bytes discarded because the port could not take them (closed, or its buffer full)."""
        self._changes: list[PortChange] = []

    @property
    def fd(self) -> int | None:
        """The open descriptor, or None while the port is away."""
        return self._serial.fileno() if self._serial is not None else None

    @property
    def is_open(self) -> bool:
        return self._serial is not None

    def open(self) -> None:
        """Open the port now; OSError (or serial.SerialException) when it cannot be."""
        port = serial.Serial(str(self.path), self.baud, timeout=0, write_timeout=0, exclusive=True)
        attributes = termios.tcgetattr(port.fileno())
        attributes[6][termios.VMIN], attributes[6][termios.VTIME] = 1, 0  # empty: EAGAIN; hung up: EIO or EOF
        termios.tcsetattr(port.fileno(), termios.TCSANOW, attributes)
        self._serial = port
        self._pending.clear()

    def service(self, now_s: float) -> None:
        """Try to open a lost port again once ``retry_s`` has passed since the last try."""
        if self._serial is not None or now_s < self._next_try_s:
            return
        self._next_try_s = now_s + self.retry_s
        try:
            self.open()
        except (OSError, serial.SerialException):
            return
        self._changes.append(PortChange(self.name, self.path, True))

    def changes(self) -> list[PortChange]:
        """The ups and downs since the last call, oldest first."""
        changes, self._changes = self._changes, []
        return changes

    def read(self) -> bytes:
        """What has arrived (b"" when nothing has, or the port is away)."""
        if self._serial is None:
            return b""
        try:
            data = os.read(self._serial.fileno(), READ_CHUNK)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError as exc:
            self._lose(exc.strerror or str(exc))
            return b""
        if not data:
            self._lose("end of file")
        return data

    def write(self, data: bytes) -> None:
        """Send ``data`` after anything still pending, as much as the port takes now; the rest waits."""
        if self._serial is None:
            self.dropped_bytes += len(data)
            return
        self._pending += data
        self.flush()

    def flush(self) -> None:
        """Write what is pending, without blocking."""
        if self._serial is None or not self._pending:
            return
        try:
            written = os.write(self._serial.fileno(), self._pending)
        except (BlockingIOError, InterruptedError):
            written = 0
        except OSError as exc:
            if exc.errno == errno.EAGAIN:
                written = 0
            else:
                self._lose(exc.strerror or str(exc))
                return
        del self._pending[:written]
        if len(self._pending) > MAX_PENDING_WRITE:
            excess = len(self._pending) - MAX_PENDING_WRITE
            del self._pending[:excess]
            self.dropped_bytes += excess

    @property
    def pending_bytes(self) -> int:
        """Bytes waiting for the port to take them."""
        return len(self._pending)

    def _lose(self, reason: str) -> None:
        self.close()
        self._changes.append(PortChange(self.name, self.path, False, reason))

    def close(self) -> None:
        """Let the device go (it is tried again by ``service``)."""
        if self._serial is None:
            return
        self.dropped_bytes += len(self._pending)
        self._pending.clear()
        try:
            self._serial.close()
        except (OSError, serial.SerialException):
            pass
        self._serial = None
