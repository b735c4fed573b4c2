"""A benchmark's costs printed beside the baseline measured in the same run, as ratios to it.

A cost alone says as much about the machine as about the code; its ratio to a baseline
timed moments before on the same machine is what carries over from one machine, or one
busy afternoon, to another.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple


class Cost(NamedTuple):
    """What was timed and what it cost, in seconds (per call, per step: the label says)."""

    label: str
    seconds: float


def _readable(seconds: float) -> str:
    """``seconds`` in us below a millisecond, else in ms, right-aligned in 11 characters."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:8.2f} us"
    return f"{seconds * 1e3:8.2f} ms"


def print_against_baseline(title: str, baseline: Cost, costs: Sequence[Cost]) -> None:
    """Print ``title``, the baseline's cost, then each cost with its ratio to the baseline."""
    width = max(len(cost.label) for cost in (baseline, *costs))
    print(title)
    print(f"  {baseline.label:<{width}}  {_readable(baseline.seconds)}  (the baseline)")
    for cost in costs:
        ratio = cost.seconds / baseline.seconds
        print(f"  {cost.label:<{width}}  {_readable(cost.seconds)}  {ratio:8.3f} x the baseline")
