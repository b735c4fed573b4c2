"""Benchmarks: each module runs from the repository root as ``python benchmarks/<name>.py``.

Each prints its figures beside a baseline measured in the same run, as ratios to it
(``benchmarks.figures``), and asserts nothing. ``scripts/bench`` runs them; ``tests/benchmarks``
runs the in-process ones briefly, to keep them working.
"""
