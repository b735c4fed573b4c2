"""A serial ground-station link (a telemetry radio) that may be unplugged and plugged back.

pymavlink keeps a dead serial port open and its descriptor stays readable, so a loop waiting
on it would spin. ``SerialLinkWatch`` asks the port's terminal settings every CHECK_S (a
device that is gone answers EIO), takes a dead port out of the loop's wait, announces it,
and has pymavlink reopen the same path (a by-id symlink followed again) every CHECK_S until
it answers.
"""

from __future__ import annotations

import termios
from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.mavlink import mavlink

CHECK_S = 0.5

Announce = Callable[[int, str], None]
"""(MAV_SEVERITY_*, text): how the watch tells the ground stations."""


class SerialLinkWatch:
    """Whether one serial endpoint's port is there, and its revival when it comes back."""

    def __init__(self, endpoint: Endpoint, announce: Announce) -> None:
        self.endpoint, self._announce = endpoint, announce
        self.up = True
        self._next_check_s = 0.0

    @property
    def dead_fd(self) -> int | None:
        """The descriptor to leave out of the wait while the port is gone."""
        return None if self.up else self.endpoint.fd

    def check(self, now_s: float) -> None:
        """Every CHECK_S: notice a port gone, or try to open it again."""
        if now_s < self._next_check_s:
            return
        self._next_check_s = now_s + CHECK_S
        name = f"Serial link {self.endpoint.index}"
        if self.up:
            if not self._answers():
                self.up = False
                self._announce(mavlink.MAV_SEVERITY_CRITICAL, f"{name} lost")
            return
        if self.endpoint.conn.reset() and self._answers():
            self.up = True
            self._announce(mavlink.MAV_SEVERITY_INFO, f"{name} back")

    def _answers(self) -> bool:
        fd = self.endpoint.fd
        if fd is None or getattr(self.endpoint.conn, "portdead", False):
            return False
        try:
            termios.tcgetattr(fd)
        except (termios.error, OSError):
            return False
        return True
