"""Reading back what ``benchmarks.figures.print_against_baseline`` printed."""

import re

_UNIT_S = {"us": 1e-6, "ms": 1e-3}
_BASELINE = re.compile(r"\s([0-9.]+) (us|ms)  \(the baseline\)$")
_COST = re.compile(r"\s([0-9.]+) (us|ms)\s+([0-9.]+) x the baseline$")


def printed_costs(output: str) -> tuple[float, list[tuple[float, float]]]:
    """The baseline's seconds and each other cost's (seconds, ratio to the baseline), in printed order."""
    (baseline,) = [float(m.group(1)) * _UNIT_S[m.group(2)] for line in output.splitlines()
                   if (m := _BASELINE.search(line))]
    costs = [(float(m.group(1)) * _UNIT_S[m.group(2)], float(m.group(3))) for line in output.splitlines()
             if (m := _COST.search(line))]
    return baseline, costs
