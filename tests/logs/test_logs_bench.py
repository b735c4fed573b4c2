"""`python -m mavboat.logs.bench` runs against the current vehicle and prints every figure."""

import re

from mavboat.logs import bench


def test_prints_a_positive_cost_for_every_figure(capsys):
    assert bench.main(["--rows", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    costs = [float(m.group(1)) for line in lines if (m := re.search(r"\s([0-9.]+) us$", line))]
    assert len(costs) == 4 and all(cost > 0 for cost in costs)
    assert any(re.search(r"\d+ columns, \d+ bytes", line) for line in lines)
