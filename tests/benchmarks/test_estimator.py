"""``python benchmarks/estimator.py`` runs and prints every figure against its filterpy baseline."""

import pytest

from benchmarks import estimator
from tests.benchmarks.printed_costs import printed_costs


def test_prints_a_positive_cost_for_every_figure_against_the_generic_filter(capsys):
    assert estimator.main(["--calls", "20", "--repeats", "1"]) == 0
    baseline_s, costs = printed_costs(capsys.readouterr().out)
    assert baseline_s > 0 and len(costs) == 10
    assert all(cost_s > 0 and ratio == pytest.approx(cost_s / baseline_s, rel=0.01, abs=0.002)
               for cost_s, ratio in costs)
