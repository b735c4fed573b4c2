"""Cost of the estimators on this machine: ``python -m estimators.bench``.

Prints microseconds per call (best of several repeats, so other load on a shared
machine shows less) for the seed attitude update and its parts, the filterpy
filter as one 6-state block against three 2-state filters, the WMM with and
without its cache, and one ellipsoid fit.
"""

import argparse
import math
import timeit
from collections.abc import Callable

import numpy as np

from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman
from estimators.declination import WorldMagneticModel
from estimators.magnetometer import fit_ellipsoid
from estimators.seed_attitude import SeedAttitudeEstimator
from estimators.tilt_compass import accel_tilt, tilt_compensated_heading

_FIELD_BODY_T = np.array([23.4e-6, 1.6e-6, 41.3e-6])
_LEVEL_ACCEL_M_S2 = np.array([0.0, 0.0, -9.80665])


def _best_us_per_call(call: Callable[[], object], calls: int, repeats: int) -> float:
    return min(timeit.repeat(call, number=calls, repeat=repeats)) / calls * 1e6


def _noisy_inputs(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    accel = _LEVEL_ACCEL_M_S2 + rng.normal(0.0, 0.04, (count, 3))
    gyro = np.radians([0.5, -0.4, 0.5]) + rng.normal(0.0, math.radians(0.2), (count, 3))
    mag = _FIELD_BODY_T + rng.normal(0.0, 0.2e-6, (count, 3))
    return accel, gyro, mag


def _seed_update_cost(calls: int, repeats: int) -> float:
    estimator = SeedAttitudeEstimator()
    accel, gyro, mag = _noisy_inputs(calls)
    declination_rad = math.radians(4.0)

    def run() -> None:
        for k in range(calls):
            estimator.update(accel[k], gyro[k], mag[k], 0.01, declination_rad)

    run()
    return min(timeit.repeat(run, number=1, repeat=repeats)) / calls * 1e6


def _kalman_costs(calls: int, repeats: int) -> tuple[float, float]:
    block = AngleBiasKalman(SEED_TUNING, wraps=(False, False, True))
    singles = [AngleBiasKalman(SEED_TUNING, wraps=(w,)) for w in (False, False, True)]
    rates, angles = np.array([0.01, -0.02, 0.03]), np.array([0.02, -0.01, 1.0])

    def block_step() -> None:
        block.predict(rates, 0.01)
        block.update(angles)

    def singles_step() -> None:
        for channel, single in enumerate(singles):
            single.predict(rates[channel : channel + 1], 0.01)
            single.update(angles[channel : channel + 1])

    return _best_us_per_call(block_step, calls, repeats), _best_us_per_call(
        singles_step, calls, repeats
    )


def _wmm_costs(calls: int, repeats: int) -> tuple[float, float]:
    model = WorldMagneticModel()
    positions = iter(np.linspace(-80.0, 80.0, calls * repeats + 1))

    def uncached() -> None:
        model.field(float(next(positions)), 11.5, 0.0, 2026.5)

    def cached() -> None:
        model.field(43.9364, 11.4656, 200.0, 2026.5)

    return _best_us_per_call(uncached, calls, repeats), _best_us_per_call(cached, calls, repeats)


def _fit_cost_ms(repeats: int) -> float:
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    samples = (
        directions * 47.5e-6 + np.array([12e-6, -8e-6, 25e-6]) + rng.normal(0.0, 0.2e-6, (400, 3))
    )
    return _best_us_per_call(lambda: fit_ellipsoid(samples, 47.5e-6), 1, repeats) / 1000.0


def main(argv: list[str] | None = None) -> None:
    """Run the benchmarks and print one line per figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=5000, help="calls per timed repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the best is reported")
    args = parser.parse_args(argv)
    calls, repeats = args.calls, args.repeats

    block_us, singles_us = _kalman_costs(calls, repeats)
    uncached_us, cached_us = _wmm_costs(max(calls // 20, 1), repeats)
    figures = [
        ("SeedAttitudeEstimator.update", _seed_update_cost(calls, repeats), "us"),
        ("AngleBiasKalman 3 channels, one 6-state filterpy predict+update", block_us, "us"),
        ("AngleBiasKalman as 3 separate 2-state filters, predict+update", singles_us, "us"),
        (
            "accel_tilt",
            _best_us_per_call(lambda: accel_tilt(_LEVEL_ACCEL_M_S2), calls, repeats),
            "us",
        ),
        (
            "tilt_compensated_heading",
            _best_us_per_call(
                lambda: tilt_compensated_heading(_FIELD_BODY_T, 0.1, -0.05), calls, repeats
            ),
            "us",
        ),
        ("WorldMagneticModel.field, computed", uncached_us, "us"),
        ("WorldMagneticModel.field, cached", cached_us, "us"),
        ("fit_ellipsoid, 400 samples", _fit_cost_ms(repeats), "ms"),
    ]
    width = max(len(name) for name, _, _ in figures)
    for name, value, unit in figures:
        print(f"{name:<{width}}  {value:8.2f} {unit}")


if __name__ == "__main__":
    main()
