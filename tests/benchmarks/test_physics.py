"""``python benchmarks/physics.py`` runs and prints the sensors and the HIL side against the physics alone."""

import pytest

from benchmarks import physics
from tests.benchmarks.printed_costs import printed_costs


def test_prints_both_costs_per_step_against_the_physics_baseline(capsys):
    assert physics.main(["--steps", "50"]) == 0
    baseline_s, costs = printed_costs(capsys.readouterr().out)
    assert baseline_s > 0 and len(costs) == 2
    assert all(cost_s > 0 and ratio == pytest.approx(cost_s / baseline_s, rel=0.01, abs=0.002)
               for cost_s, ratio in costs)
