"""Repeated and late frames dropped by their sequence number, as a radio may repeat and reorder.

Every MAVLink sender numbers its frames 0-255 in turn. A frame whose number is the newest
seen from its sender on that link, or up to ``LATE_WINDOW`` behind it, is a copy or a late
arrival: a stale command applied after a newer one (an old "mode HOLD" after "mode MANUAL")
would undo what the ground station asked last. A ground station's own retry is a new frame
with a new number and passes. A number further behind is a sender that restarted: it is
taken as the new newest; so is any number after ``FORGET_S`` of silence from the sender (a
script that connects again starts again at 0), while a radio's copies follow within a fraction of it.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

LATE_WINDOW = 16
"""How far behind the newest a frame is still taken for a late copy (deeper reordering is a restart)."""
FORGET_S = 0.5
"""Silence after which a sender's numbers are forgotten."""
MAX_SENDERS = 256


@dataclass
class SequenceCounts:
    """Frames dropped as repeats or late arrivals."""

    repeated: int = 0
    late: int = 0


class SequenceFilter:
    """Remembers the newest sequence number of each sender on each link."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._newest: OrderedDict[tuple[int, int, int], tuple[int, float]] = OrderedDict()
        self.counts = SequenceCounts()

    def fresh(self, link: int, sysid: int, compid: int, seq: int) -> bool:
        """True for a frame to handle; False (and counted) for a repeat or a late one."""
        sender = (link, sysid, compid)
        now = self._clock()
        heard = self._newest.get(sender)
        if heard is not None and now - heard[1] < FORGET_S:
            behind = (heard[0] - seq) & 0xFF
            if behind == 0:
                self.counts.repeated += 1
                return False
            if behind <= LATE_WINDOW:
                self.counts.late += 1
                return False
        self._newest[sender] = (seq, now)
        self._newest.move_to_end(sender)
        if len(self._newest) > MAX_SENDERS:
            self._newest.popitem(last=False)
        return True
