"""The injected clock: monotonic time on the boat, simulation time in SITL.

Every timer, timeout and rate in the vehicle reads the same clock, so that a run
in lockstep with the simulator is deterministic and can go faster than real time.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """A source of vehicle time in seconds since boot."""

    def now_s(self) -> float:
        """Seconds since the vehicle started."""
        ...

    def advance_to(self, time_s: float) -> None:
        """A sensor sample stamped ``time_s`` arrived (lockstep clocks move; others ignore it)."""
        ...


class MonotonicClock:
    """Wall-clock time from ``time.monotonic``, zeroed at construction."""

    def __init__(self) -> None:
        self._start = time.monotonic()

    def now_s(self) -> float:
        return time.monotonic() - self._start

    def advance_to(self, time_s: float) -> None:
        """Wall time moves by itself: nothing to do."""


class SimClock:
    """Time that only moves when the simulator says so (lockstep)."""

    def __init__(self, start_s: float = 0.0) -> None:
        self._now_s = start_s

    def now_s(self) -> float:
        return self._now_s

    def advance_to(self, time_s: float) -> None:
        """Move to ``time_s``; time never runs backwards."""
        if time_s > self._now_s:
            self._now_s = time_s
