"""A fixed-rate cooperative scheduler, in the manner of ArduPilot's AP_Scheduler.

Each task has a rate and a time budget. ``run_due`` runs every task whose period
has elapsed on the injected clock and records overruns; nothing here sleeps.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

logger = logging.getLogger(__name__)


@dataclass
class Task:
    """One periodic job: ``fn(now_s)`` called at ``rate_hz`` on the vehicle clock."""

    name: str
    rate_hz: float
    fn: Callable[[float], None]
    budget_s: float = 0.002
    next_due_s: float = 0.0
    runs: int = 0
    overruns: int = 0
    failures: int = 0
    worst_s: float = 0.0

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz


@dataclass
class Scheduler:
    """Runs due tasks in table order; a late task runs once, it does not catch up in a burst."""

    tasks: list[Task] = field(default_factory=list)
    measure: bool = True
    _earliest_due_s: float = field(default=0.0, init=False, repr=False)

    def add(self, name: str, rate_hz: float, fn: Callable[[float], None], budget_s: float = 0.002) -> Task:
        """Append a task to the table; order in the table is execution order."""
        if rate_hz <= 0:
            raise ValueError(f"task {name!r}: rate must be positive, got {rate_hz}")
        task = Task(name, rate_hz, fn, budget_s)
        self.tasks.append(task)
        self._earliest_due_s = 0.0
        return task

    def run_due(self, now_s: float) -> None:
        """Run every task whose time has come at ``now_s`` (nothing to look at before the earliest is due)."""
        if now_s + 1e-9 < self._earliest_due_s:
            return
        earliest_s = math.inf
        measure = self.measure
        for task in self.tasks:
            due_s = task.next_due_s
            if now_s + 1e-9 < due_s:
                if due_s < earliest_s:
                    earliest_s = due_s
                continue
            # Next deadline on the task's own grid, skipping missed slots.
            period_s = 1.0 / task.rate_hz
            missed = int((now_s - due_s) / period_s) if due_s else 0
            due_s = task.next_due_s = (due_s or now_s) + (missed + 1) * period_s
            if due_s < earliest_s:
                earliest_s = due_s
            started = time.perf_counter() if measure else 0.0
            try:
                task.fn(now_s)
            except Exception:
                # One task's fault must not stop the boat's loop: log it, count it, go on.
                task.failures += 1
                if task.failures == 1 or task.failures % 1000 == 0:
                    logger.exception("task %s failed (%d times)", task.name, task.failures)
            task.runs += 1
            if measure:
                spent = time.perf_counter() - started
                if spent > task.worst_s:
                    task.worst_s = spent
                if spent > task.budget_s:
                    task.overruns += 1
        self._earliest_due_s = earliest_s if self.tasks else 0.0
