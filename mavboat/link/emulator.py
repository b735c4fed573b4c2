"""A radio link's faults between two ends: loss, duplication, reordering, delay, a bandwidth cap.

Each direction is a ``Channel``: a datagram put in is dropped with probability ``loss``,
else queued behind the ones before it at ``bytes_per_s`` (with a queue of at most
``queue_bytes``, beyond which it is dropped, as a radio's buffer does), delivered after
``delay_s`` plus up to ``jitter_s``; with probability ``reorder`` it is held back a further
``reorder_s`` (so later ones overtake it), and with probability ``duplicate`` a second copy
follows. Time comes from the clock given (wall time, or a test's own), randomness from a
seeded generator, so a run is repeatable.
"""

from __future__ import annotations

import heapq
import itertools
import random
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Impairments:
    """What one direction of a link does to the datagrams it carries."""

    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    reorder_s: float = 0.05
    bytes_per_s: float | None = None
    queue_bytes: int | None = None

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be a probability in 0..1, not {getattr(self, name)}")
        if min(self.delay_s, self.jitter_s, self.reorder_s) < 0.0:
            raise ValueError("delays must not be negative")
        if self.bytes_per_s is not None and self.bytes_per_s <= 0.0:
            raise ValueError("bytes_per_s must be positive (None: no cap)")


@dataclass
class ChannelCounts:
    """What a channel did: datagrams in, dropped (lost or queue full), duplicated, held back, delivered."""

    sent: int = 0
    lost: int = 0
    overflowed: int = 0
    duplicated: int = 0
    reordered: int = 0
    delivered: int = 0


class Channel:
    """One direction of an emulated link."""

    def __init__(self, impairments: Impairments, rng: random.Random, clock: Callable[[], float]) -> None:
        self.impairments = impairments
        self.counts = ChannelCounts()
        self._rng, self._clock = rng, clock
        self._in_flight: list[tuple[float, int, bytes]] = []
        self._order = itertools.count()
        self._line_free_s = 0.0

    def put(self, datagram: bytes) -> None:
        """Send ``datagram`` into the channel."""
        imp, rng, counts = self.impairments, self._rng, self.counts
        counts.sent += 1
        if rng.random() < imp.loss:
            counts.lost += 1
            return
        now = self._clock()
        start = max(now, self._line_free_s)
        if imp.bytes_per_s is not None:
            if imp.queue_bytes is not None and (start - now) * imp.bytes_per_s + len(datagram) > imp.queue_bytes:
                counts.overflowed += 1
                return
            self._line_free_s = start + len(datagram) / imp.bytes_per_s
            start = self._line_free_s
        due = start + imp.delay_s + rng.random() * imp.jitter_s
        if rng.random() < imp.reorder:
            counts.reordered += 1
            due += imp.reorder_s
        self._schedule(due, datagram)
        if rng.random() < imp.duplicate:
            counts.duplicated += 1
            self._schedule(due + rng.random() * imp.reorder_s, datagram)

    def get(self) -> bytes | None:
        """The next datagram due now, or None."""
        if self._in_flight and self._in_flight[0][0] <= self._clock():
            self.counts.delivered += 1
            return heapq.heappop(self._in_flight)[2]
        return None

    @property
    def in_flight(self) -> int:
        """Datagrams sent and not yet delivered."""
        return len(self._in_flight)

    def _schedule(self, due_s: float, datagram: bytes) -> None:
        heapq.heappush(self._in_flight, (due_s, next(self._order), datagram))


class EmulatedLink:
    """A ground station and a vehicle joined by two channels (``up`` to the vehicle, ``down`` from it)."""

    def __init__(self, up: Impairments, down: Impairments, clock: Callable[[], float], seed: int = 1) -> None:
        rng = random.Random(seed)
        self.up = Channel(up, random.Random(rng.getrandbits(64)), clock)
        self.down = Channel(down, random.Random(rng.getrandbits(64)), clock)
