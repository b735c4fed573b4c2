"""The coverage-guided fuzzer: libFuzzer (through atheris) steering inputs into a real vehicle.

    python benchmarks/fuzz_coverage.py -runs=20000 NEW_CORPUS_DIR benchmarks/fuzz_corpus

Each input is records of datagrams (benchmarks.fuzz_frames.records_to_datagrams: most are
framed with a good checksum as one of the handled message types, so that coverage grows in
the handlers rather than in the checksum). mavboat and mission are instrumented (pymavlink's generated dialect would take a minute);
an input that makes the vehicle crash or break an invariant (benchmarks.fuzz_target) is a
crash for libFuzzer, which writes it out (``crash-*``) and stops. Give a scratch directory
first: libFuzzer adds the inputs it finds to the first corpus directory. The vehicle keeps
its parameters and missions in ``$MAVBOAT_FUZZ_STATE_DIR`` (libFuzzer ends the process
without Python's clean-up: the caller removes it), else in a new temporary directory it names.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
from pathlib import Path

import atheris

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

with atheris.instrument_imports(include=["mavboat", "mission"]):
    from benchmarks.fuzz import handled_classes
    from benchmarks.fuzz_frames import records_to_datagrams
    from benchmarks.fuzz_target import FuzzTarget

STATE_DIR_VARIABLE = "MAVBOAT_FUZZ_STATE_DIR"
_CLASSES = handled_classes()
_target: FuzzTarget | None = None


def test_one_input(data: bytes) -> None:
    """Feed one input's datagrams to the (long-lived) vehicle; raise on a crash or a broken invariant."""
    global _target
    if _target is None:
        logging.getLogger("mavboat").setLevel(logging.CRITICAL + 1)
        _target = FuzzTarget(_state_dir())
    _target.feed(records_to_datagrams(data, _CLASSES), per_step=16)
    if _target.crashes or _target.violations:
        problems = _target.crashes + _target.violations
        _target.crashes, _target.violations = [], []
        raise AssertionError(f"the vehicle broke down: {problems[0]}")


def _state_dir() -> Path:
    given = os.environ.get(STATE_DIR_VARIABLE)
    if given:
        return Path(given)
    made = Path(tempfile.mkdtemp(prefix="mavboat-fuzz-"))
    print(f"the fuzzed vehicle's state is in {made} (remove it afterwards)", file=sys.stderr)
    return made


def main() -> None:
    """libFuzzer's command line (``-runs=N``, corpus directories...)."""
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
