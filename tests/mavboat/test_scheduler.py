"""The fixed-rate scheduler and the simulated clock."""

import pytest

from mavboat.clock import SimClock
from mavboat.scheduler import Scheduler


def run_for(scheduler: Scheduler, seconds: float, step_s: float) -> None:
    t = 0.0
    while t < seconds - 1e-12:
        scheduler.run_due(t)
        t += step_s


def test_tasks_run_at_their_rates_on_a_100hz_tick():
    calls = {"fast": 0, "slow": 0}
    scheduler = Scheduler()
    scheduler.add("fast", 50.0, lambda now: calls.__setitem__("fast", calls["fast"] + 1))
    scheduler.add("slow", 1.0, lambda now: calls.__setitem__("slow", calls["slow"] + 1))
    run_for(scheduler, 10.0, 0.01)
    assert calls["fast"] == 500
    assert calls["slow"] == 10


def test_a_late_tick_runs_a_task_once_not_in_a_burst():
    times = []
    scheduler = Scheduler()
    scheduler.add("t", 10.0, times.append)
    scheduler.run_due(0.0)
    scheduler.run_due(1.0)  # 0.9 s late: nine slots were missed
    scheduler.run_due(1.05)
    scheduler.run_due(1.1)
    assert times == [0.0, 1.0, 1.1]


def test_tasks_run_in_table_order():
    order = []
    scheduler = Scheduler()
    scheduler.add("a", 10.0, lambda now: order.append("a"))
    scheduler.add("b", 10.0, lambda now: order.append("b"))
    scheduler.run_due(0.0)
    assert order == ["a", "b"]


def test_overruns_are_counted():
    import time

    scheduler = Scheduler()
    task = scheduler.add("slow", 10.0, lambda now: time.sleep(0.003), budget_s=0.001)
    scheduler.run_due(0.0)
    assert task.overruns == 1 and task.worst_s >= 0.003


def test_rate_must_be_positive():
    with pytest.raises(ValueError):
        Scheduler().add("bad", 0.0, lambda now: None)


def test_sim_clock_never_runs_backwards():
    clock = SimClock()
    clock.advance_to(2.5)
    clock.advance_to(1.0)
    assert clock.now_s() == 2.5
