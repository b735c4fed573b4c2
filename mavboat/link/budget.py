"""Telemetry on a serial radio held within what the radio carries, and slowed further when it backs up.

A radio link's streams cost ``sum(frame bytes / interval)``; the budget is a share of the
serial byte rate (10 bits a byte at 8N1), the rest left for missions, parameters and the
ground's own traffic. Over budget, every stream's interval is stretched by the same factor.
On top, backpressure stretches them further while the radio backs up and lets go as it
drains, as ArduPilot does with ``stream_slowdown``: from RADIO_STATUS ``txbuf`` (percent of
the radio's buffer free, sent by SiK radios) or, for radios that send none (the XBee), from
the bytes still queued in the computer's serial driver (TIOCOUTQ).

The ground station's requests stay as asked: the endpoint's interval table is replaced by
a ``BudgetedIntervals`` that answers with the stretched figure.
"""

from __future__ import annotations

import fcntl
import struct
import termios
from collections.abc import Callable, Iterable

from mavboat.link.endpoint import DEFAULT_SERIAL_BAUD, Endpoint, is_serial_url
from mavboat.mavlink import mavlink

BITS_PER_BYTE = 10
"""8N1: a start bit, eight data bits, a stop bit."""
TELEMETRY_SHARE = 0.5
"""Of the serial byte rate, what the streams may use (SiK: half duplex with TDM windows)."""
MAVLINK2_OVERHEAD_BYTES = 12
"""Header (10) and checksum (2) of an unsigned MAVLink 2 frame."""
TXBUF_LOW_PERCENT, TXBUF_HALF_PERCENT, TXBUF_HIGH_PERCENT = 20, 50, 90
"""RADIO_STATUS txbuf thresholds (percent free), ArduPilot's."""
BACKOFF_STEEP, BACKOFF_GENTLE, RECOVERY = 1.5, 1.1, 1.1
MAX_BACKOFF = 8.0
QUEUE_HIGH_S, QUEUE_LOW_S = 0.25, 0.05
"""Driver queue (in seconds of the link's byte rate) above which to slow down, below which to recover."""
RADIO_STATUS_STALE_S = 5.0
"""Without RADIO_STATUS for this long the serial queue speaks for the radio again."""


def frame_bytes(name: str) -> int:
    """The largest MAVLink 2 frame of message ``name`` (payload untrimmed)."""
    message_class = getattr(mavlink, f"MAVLink_{name.lower()}_message")
    return MAVLINK2_OVERHEAD_BYTES + message_class.unpacker.size


class BudgetedIntervals(dict):
    """An endpoint's interval table: what was asked stays stored; what is read is stretched by ``factor()``."""

    def __init__(self, requested: dict[str, float], defaults: dict[str, float], factor: Callable[[], float]) -> None:
        super().__init__(requested)
        self._defaults, self._factor = defaults, factor

    def asked_s(self, name: str) -> float:
        """The interval asked for (or the default), unstretched; 0 = off."""
        return dict.get(self, name, self._defaults.get(name, 0.0))

    def __contains__(self, name: object) -> bool:
        return dict.__contains__(self, name) or name in self._defaults

    def __getitem__(self, name: str) -> float:
        return self.asked_s(name) * self._factor()

    def get(self, name: str, default: float | None = None) -> float | None:  # type: ignore[override]
        return self[name] if name in self else default


class LinkBudget:
    """The stretch factor of one serial link's streams: byte budget times backpressure."""

    def __init__(self, endpoint: Endpoint, baud: int, names: Iterable[str], defaults: dict[str, float]) -> None:
        self.endpoint = endpoint
        self.capacity_bytes_s = baud / BITS_PER_BYTE * TELEMETRY_SHARE
        self._names = tuple(names)
        self._sizes = {name: frame_bytes(name) for name in self._names}
        self.backoff = 1.0
        self._budget_factor = 1.0
        self._last_radio_status_s: float | None = None
        self.intervals = BudgetedIntervals(dict(endpoint.stream_intervals_s), defaults, self.factor)
        endpoint.stream_intervals_s = self.intervals

    def factor(self) -> float:
        """How much longer than asked every interval is now (1 = as asked)."""
        return self._budget_factor * self.backoff

    def demand_bytes_s(self) -> float:
        """What the streams as asked would cost the link."""
        total = 0.0
        for name in self._names:
            interval = self.intervals.asked_s(name)
            if interval > 0:
                total += self._sizes[name] / interval
        return total

    def on_radio_status(self, txbuf_percent: int, now_s: float) -> None:
        """A SiK radio's report of its free buffer."""
        self._last_radio_status_s = now_s
        if txbuf_percent < TXBUF_LOW_PERCENT:
            self.backoff = min(MAX_BACKOFF, self.backoff * BACKOFF_STEEP)
        elif txbuf_percent < TXBUF_HALF_PERCENT:
            self.backoff = min(MAX_BACKOFF, self.backoff * BACKOFF_GENTLE)
        elif txbuf_percent > TXBUF_HIGH_PERCENT:
            self.backoff = max(1.0, self.backoff / RECOVERY)

    def update(self, now_s: float) -> None:
        """Recompute the budget from what is asked; without a radio's reports, judge by the serial queue."""
        self._budget_factor = max(1.0, self.demand_bytes_s() / self.capacity_bytes_s)
        reported = self._last_radio_status_s is not None and now_s - self._last_radio_status_s < RADIO_STATUS_STALE_S
        if reported:
            return
        queued = queued_bytes(self.endpoint.fd)
        if queued is None:
            return
        rate = self.capacity_bytes_s / TELEMETRY_SHARE
        if queued > QUEUE_HIGH_S * rate:
            self.backoff = min(MAX_BACKOFF, self.backoff * BACKOFF_STEEP)
        elif queued < QUEUE_LOW_S * rate:
            self.backoff = max(1.0, self.backoff / RECOVERY)


def queued_bytes(fd: int | None) -> int | None:
    """Bytes written to a serial port that the driver has not sent yet (None when it cannot say)."""
    if fd is None:
        return None
    try:
        raw = fcntl.ioctl(fd, termios.TIOCOUTQ, b"\0\0\0\0")
    except OSError:
        return None
    return struct.unpack("i", raw)[0]


def serial_baud(url: str) -> int | None:
    """The baud rate of a serial connection string (``/dev/ttyUSB0,57600``), None for a network one."""
    if not is_serial_url(url):
        return None
    _, _, baud = url.partition(",")
    return int(baud) if baud.isdigit() else DEFAULT_SERIAL_BAUD
