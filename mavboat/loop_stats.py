"""The loop's share of a core, measured once a second for SYS_STATUS's load field."""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass
class LoopStats:
    """The process's share of a core over the last second of wall time, for SYS_STATUS load.

    Read from the process CPU clock once a second, not around each iteration: two clock
    reads per lockstep frame were a measurable part of the loop.
    """

    window_start_cpu_s: float = field(default_factory=time.process_time)
    window_start_wall_s: float = field(default_factory=time.monotonic)
    load_permille: float = 0.0

    def roll(self, wall_s: float) -> None:
        """Close the window at ``wall_s`` (monotonic seconds) and open the next."""
        cpu_s = time.process_time()
        elapsed_s = wall_s - self.window_start_wall_s
        if elapsed_s > 0.0:
            self.load_permille = 1000.0 * (cpu_s - self.window_start_cpu_s) / elapsed_s
        self.window_start_cpu_s, self.window_start_wall_s = cpu_s, wall_s
