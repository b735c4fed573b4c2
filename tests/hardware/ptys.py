"""Pseudo-terminals standing in for serial ports: the device end behind a symlink, the far end held here."""

from __future__ import annotations

import os
import tty
from pathlib import Path


class Pty:
    """One raw pty: ``path`` (a symlink, as /dev/serial/by-id is) for the program under test, ``fd`` for the test.

    ``unplug`` closes the far end (the device path disappears, reads on it fail); ``plug`` makes
    a new pty behind the same symlink, as a USB adapter plugged back in gets a new tty number.
    """

    def __init__(self, link: Path) -> None:
        self.link = link
        self.fd: int | None = None
        self.plug()

    def plug(self) -> None:
        far, near = os.openpty()
        tty.setraw(far)
        tty.setraw(near)
        os.set_blocking(far, False)
        device = os.ttyname(near)
        os.close(near)
        if self.link.is_symlink() or self.link.exists():
            self.link.unlink()
        self.link.symlink_to(device)
        self.fd = far

    def unplug(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        if self.link.is_symlink():
            self.link.unlink()

    def write(self, data: bytes) -> None:
        """Send to the program (dropped while unplugged or while it is not reading)."""
        if self.fd is None:
            return
        try:
            os.write(self.fd, data)
        except (BlockingIOError, OSError):
            pass

    def read(self) -> bytes:
        """What the program sent (b"" if nothing)."""
        return self.read_at_most(65536)

    def read_at_most(self, count: int) -> bytes:
        """Up to ``count`` bytes of what the program sent."""
        if self.fd is None or count <= 0:
            return b""
        try:
            return os.read(self.fd, count)
        except (BlockingIOError, OSError):
            return b""

    @property
    def path(self) -> Path:
        return self.link

    def close(self) -> None:
        self.unplug()
