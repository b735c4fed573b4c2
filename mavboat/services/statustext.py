"""STATUSTEXT: what the boat tells the people watching it, mirrored to the process log.

WARNING and NOTICE texts, which refused requests are announced at, are rate-limited (a
burst of ``BURST``, then ``PER_SECOND``): a ground station's flood of bad requests must not
turn into a flood on every link and in the log. What is held back is counted and the count
told with the next warning that goes. The others (failsafes, mission progress) always go.
"""

from __future__ import annotations

import logging
import time
from typing import Callable

from mavboat.link.router import Router
from mavboat.mavlink import mavlink

logger = logging.getLogger("mavboat.status")

_CHUNK = 50
BURST = 20
PER_SECOND = 5.0
_LIMITED = frozenset({mavlink.MAV_SEVERITY_WARNING, mavlink.MAV_SEVERITY_NOTICE})
_LOG_LEVEL = {
    mavlink.MAV_SEVERITY_EMERGENCY: logging.CRITICAL,
    mavlink.MAV_SEVERITY_ALERT: logging.CRITICAL,
    mavlink.MAV_SEVERITY_CRITICAL: logging.CRITICAL,
    mavlink.MAV_SEVERITY_ERROR: logging.ERROR,
    mavlink.MAV_SEVERITY_WARNING: logging.WARNING,
    mavlink.MAV_SEVERITY_NOTICE: logging.INFO,
    mavlink.MAV_SEVERITY_INFO: logging.INFO,
    mavlink.MAV_SEVERITY_DEBUG: logging.DEBUG,
}


class StatusText:
    """Sends STATUSTEXT to every link; texts over 50 characters go in numbered chunks (MAVLink 2)."""

    def __init__(self, router: Router, clock: Callable[[], float] = time.monotonic) -> None:
        self._router = router
        self._next_id = 1
        self._clock = clock
        self._tokens = float(BURST)
        self._last_s = clock()
        self.held_back = 0
        """Texts not sent since the last one that was."""

    def _may_send(self, severity: int) -> bool:
        if severity not in _LIMITED:
            return True
        now = self._clock()
        self._tokens = min(float(BURST), self._tokens + (now - self._last_s) * PER_SECOND)
        self._last_s = now
        if self._tokens < 1.0:
            self.held_back += 1
            return False
        self._tokens -= 1.0
        return True

    def send(self, severity: int, text: str) -> None:
        """Announce ``text`` at ``severity`` (MAV_SEVERITY_*), unless the rate limit holds it back."""
        if not self._may_send(severity):
            return
        if self.held_back and severity in _LIMITED:
            text = f"{text} ({self.held_back} more not shown)"
            self.held_back = 0
        logger.log(_LOG_LEVEL.get(severity, logging.INFO), "%s", text)
        data = text.encode("utf-8", "replace")
        if len(data) <= _CHUNK:
            self._router.broadcast(mavlink.MAVLink_statustext_message(severity, data, 0, 0))
            return
        text_id = self._next_id
        self._next_id = self._next_id % 65535 + 1
        chunks = [data[i : i + _CHUNK] for i in range(0, len(data), _CHUNK)]
        for seq, chunk in enumerate(chunks):
            self._router.broadcast(mavlink.MAVLink_statustext_message(severity, chunk, text_id, seq))

    def info(self, text: str) -> None:
        """An informational announcement."""
        self.send(mavlink.MAV_SEVERITY_INFO, text)

    def warning(self, text: str) -> None:
        """Something the operator should notice."""
        self.send(mavlink.MAV_SEVERITY_WARNING, text)

    def critical(self, text: str) -> None:
        """A failsafe or an unsafe condition."""
        self.send(mavlink.MAV_SEVERITY_CRITICAL, text)
