"""A one-line progress bar for reading long logs, drawn on a terminal only.

Redrawn at most ten times a second with a carriage return; nothing is written when the
stream is not a terminal (a file or a pipe would collect every redraw) or when the log is
short enough to be read at once.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

LONG_LOG_BYTES = 4 * 1024 * 1024
"""Logs at least this large get a bar."""


class ProgressBar:
    """Call with (bytes done, total bytes); ``finish`` ends the line.

    Parameters
    ----------
    label : str
        Shown before the bar.
    stream : text stream
        Where to draw (stderr by default).
    force : bool or None
        Draw even when ``stream`` is not a terminal (True), never (False), or decide (None).
    min_total_bytes : int
        Below this size nothing is drawn.
    """

    def __init__(self, label: str, stream: TextIO | None = None, force: bool | None = None,
                 min_total_bytes: int = LONG_LOG_BYTES, width: int = 40, min_interval_s: float = 0.1) -> None:
        self._label = label
        self._stream = stream if stream is not None else sys.stderr
        self._enabled = force if force is not None else self._stream.isatty()
        self._min_total_bytes = min_total_bytes
        self._width = width
        self._min_interval_s = min_interval_s
        self._last_draw_s = -1e9
        self._drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self._enabled or total < self._min_total_bytes:
            return
        now = time.monotonic()
        if done < total and now - self._last_draw_s < self._min_interval_s:
            return
        self._last_draw_s = now
        fraction = min(1.0, done / total) if total else 1.0
        filled = int(round(fraction * self._width))
        bar = "#" * filled + "-" * (self._width - filled)
        self._stream.write(f"\r{self._label} [{bar}] {100.0 * fraction:5.1f}% of {total / 1e6:.1f} MB")
        self._stream.flush()
        self._drawn = True

    def finish(self) -> None:
        """End the bar's line (if one was drawn)."""
        if self._drawn:
            self._stream.write("\n")
            self._stream.flush()
            self._drawn = False
