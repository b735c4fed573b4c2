"""``python benchmarks/lossy_link.py`` prints failures and time per transfer, lossy against lossless."""

import re

from benchmarks import lossy_link


def test_prints_failures_and_the_ratio_to_the_lossless_link(capsys):
    assert lossy_link.main(["--transfers", "1", "--baseline-transfers", "1", "--items", "6"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"lossy\s+1 uploads\+downloads\s+failures\s+0", out)
    assert re.search(r"lossy / lossless: upload [\d.]+ x, download [\d.]+ x", out)
