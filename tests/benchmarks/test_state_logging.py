"""``python benchmarks/state_logging.py`` runs against the current vehicle and prints every figure."""

import re

import pytest

from benchmarks import state_logging
from tests.benchmarks.printed_costs import printed_costs


def test_prints_a_positive_cost_for_every_figure_against_the_vehicles_frame(capsys):
    assert state_logging.main(["--rows", "3", "--baseline-seconds", "0.5"]) == 0
    output = capsys.readouterr().out
    baseline_s, costs = printed_costs(output)
    assert baseline_s > 0 and len(costs) == 4
    assert all(cost_s > 0 and ratio == pytest.approx(cost_s / baseline_s, rel=0.01, abs=0.002)
               for cost_s, ratio in costs)
    assert re.search(r"\d+ columns, \d+ bytes", output)
