"""``python benchmarks/fuzz.py`` prints the frames tried, crashes, violations and the loop rate held."""

import re

from benchmarks import fuzz


def test_prints_the_campaign_and_the_loop_rate_under_a_flood(capsys):
    assert fuzz.main(["--frames", "2000", "--flood-s", "0.3", "--coverage-runs", "0"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"2000 datagrams tried .* crashes 0, invariant violations 0", out)
    ratio = float(re.search(r"([\d.]+) x the rate without traffic", out).group(1))
    assert ratio > 0
