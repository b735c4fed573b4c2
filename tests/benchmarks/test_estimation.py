"""``python benchmarks/estimation.py`` prints its table: one short case, mavboat's row beside the thesis'."""

from benchmarks import estimation


def test_prints_a_row_per_estimator_for_a_case(capsys):
    assert estimation.main(["--only", "calm, straight", "--duration", "30"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line.startswith("calm, straight")]
    estimators = [row[4] for row in rows]
    assert estimators.count("mavboat") == 2 and estimators.count("thesis") == 2  # Vicchio and Sydney
