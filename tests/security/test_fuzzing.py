"""Short fuzzing runs in the default suite; ``python benchmarks/fuzz.py`` is the long one."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from benchmarks import fuzz

ROOT = fuzz.ROOT


def test_random_campaign_of_hostile_frames_breaks_nothing(tmp_path):
    result = fuzz.campaign(5000, seed=7, state_dir=tmp_path)
    assert result["frames"] == 5000 and result["received"] > 2000
    assert result["crashes"] == [] and result["violations"] == []


def test_coverage_guided_fuzzer_from_the_corpus_finds_nothing(tmp_path):
    pytest.importorskip("atheris")
    (tmp_path / "grown").mkdir()
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "fuzz_coverage.py"), "-runs=300", "-seed=16", "-max_len=2048",
         str(tmp_path / "grown"), str(fuzz.CORPUS)], capture_output=True, text=True, cwd=ROOT, timeout=120,
        env={**os.environ, "MAVBOAT_FUZZ_STATE_DIR": str(tmp_path)})
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Done 300 runs" in done.stderr


def test_corpus_holds_a_seed_of_every_conversation():
    frames = fuzz.corpus_frames()
    assert len(frames) >= 20 and any(frame[0] == 0xFE for frame in frames)  # MAVLink 1 among them
