"""STATUSTEXT: what the boat tells the people watching it, mirrored to the process log."""

from __future__ import annotations

import logging

from mavboat.link.router import Router
from mavboat.mavlink import mavlink

logger = logging.getLogger("mavboat.status")

_CHUNK = 50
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

    def __init__(self, router: Router) -> None:
        self._router = router
        self._next_id = 1

    def send(self, severity: int, text: str) -> None:
        """Announce ``text`` at ``severity`` (MAV_SEVERITY_*)."""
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
