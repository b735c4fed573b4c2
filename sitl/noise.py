"""Standard normal draws from one seeded numpy Generator, served in blocks for speed.

Every random number of a simulation comes from one NoiseSource in a fixed order, so a
run is identical bit for bit for a given seed. Drawing a block and slicing a list costs a
fraction of a microsecond per call, against about one microsecond per numpy call.
"""

import numpy as np


class NoiseSource:
    """A stream of independent standard normal floats."""

    def __init__(self, generator: np.random.Generator, block_size: int = 8192) -> None:
        self._generator = generator
        self._block_size = block_size
        self._block: list[float] = []
        self._index = 0

    def normals(self, count: int) -> list[float]:
        """The next count draws from N(0, 1)."""
        start = self._index
        if start + count > len(self._block):
            self._block = self._generator.standard_normal(max(count, self._block_size)).tolist()
            start = 0
        self._index = start + count
        return self._block[start : start + count]

    def uniform(self, low: float, high: float) -> float:
        """One draw from U(low, high), taken straight from the generator."""
        return float(self._generator.uniform(low, high))
