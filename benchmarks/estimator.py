"""``python benchmarks/estimator.py``: cost of the estimators on this machine, printed, never asserted.

Prints the cost per call (best of several repeats, so other load on a shared machine
shows less) for the seed attitude update and its parts, the filterpy filter as one
6-state block and as three 2-state filters, the WMM with and without its cache, and one
ellipsoid fit, each as a ratio to the baseline: the same 6-state filter driven through
filterpy the generic way, timed in the same run.

The attitude filters cost less once their covariance has settled (after ~1150
steps at 100 Hz; see ``estimators.angle_bias_kalman``), so both regimes are
timed: "settling" is the first 1000 steps after a reset, "settled" the steps
after that. The baseline is the same 6-state model run through filterpy's
generic predict/update with ``np.linalg.inv`` and arrays built per call, as the
block filter did before these savings (the whole update then cost ~63 us here).
"""

from __future__ import annotations

import argparse
import math
import sys
import timeit
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from filterpy.kalman import KalmanFilter  # noqa: E402

from benchmarks.figures import Cost, print_against_baseline  # noqa: E402
from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman  # noqa: E402
from estimators.angles import wrap_angle_rad  # noqa: E402
from estimators.declination import WorldMagneticModel  # noqa: E402
from estimators.magnetometer import fit_ellipsoid  # noqa: E402
from estimators.seed_attitude import SeedAttitudeEstimator  # noqa: E402
from estimators.tilt_compass import accel_tilt, tilt_compensated_heading  # noqa: E402

_FIELD_BODY_T = np.array([23.4e-6, 1.6e-6, 41.3e-6])
_LEVEL_ACCEL_M_S2 = np.array([0.0, 0.0, -9.80665])
_DT_S = 0.01
_SETTLING_STEPS = 1000
"""Steps timed after each reset: all before the covariance settles (~1150 at 100 Hz)."""


def _best_s_per_call(call: Callable[[], object], calls: int, repeats: int) -> float:
    return min(timeit.repeat(call, number=calls, repeat=repeats)) / calls


def _noisy_inputs(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    accel = _LEVEL_ACCEL_M_S2 + rng.normal(0.0, 0.04, (count, 3))
    gyro = np.radians([0.5, -0.4, 0.5]) + rng.normal(0.0, math.radians(0.2), (count, 3))
    mag = _FIELD_BODY_T + rng.normal(0.0, 0.2e-6, (count, 3))
    return accel, gyro, mag


def _seed_update_costs(calls: int, repeats: int) -> tuple[float, float]:
    """Seconds per update while settling and once settled."""
    estimator = SeedAttitudeEstimator()
    accel, gyro, mag = _noisy_inputs(max(calls, _SETTLING_STEPS))
    declination_rad = math.radians(4.0)

    def settling() -> None:
        estimator.reset()
        for k in range(_SETTLING_STEPS):
            estimator.update(accel[k], gyro[k], mag[k], _DT_S, declination_rad)
        if estimator.covariance_settled:
            raise RuntimeError("the covariance settled early: the settling figure is wrong")

    def settled() -> None:
        for k in range(calls):
            estimator.update(accel[k], gyro[k], mag[k], _DT_S, declination_rad)

    settling_s = min(timeit.repeat(settling, number=1, repeat=repeats)) / _SETTLING_STEPS
    while not estimator.covariance_settled:
        settled()
    settled_s = min(timeit.repeat(settled, number=1, repeat=repeats)) / calls
    if not estimator.covariance_settled:
        raise RuntimeError("the covariance left its fixed point: the settled figure is wrong")
    return settling_s, settled_s


def _rates_and_angles(count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(2)
    rates = rng.normal(0.0, 0.02, (count, 3))
    angles = np.array([0.02, -0.01, 1.0]) + rng.normal(0.0, 0.01, (count, 3))
    return list(zip(rates, angles, strict=True))


def _block_costs(calls: int, repeats: int) -> tuple[float, float, float]:
    """Seconds per predict+update: AngleBiasKalman settling and settled, and three 2-state ones."""
    block = AngleBiasKalman(SEED_TUNING, wraps=(False, False, True))
    singles = [AngleBiasKalman(SEED_TUNING, wraps=(w,)) for w in (False, False, True)]
    steps = _rates_and_angles(max(calls, _SETTLING_STEPS))

    def block_steps(count: int) -> None:
        for rates, angles in steps[:count]:
            block.predict(rates, _DT_S)
            block.update(angles)

    def settling() -> None:
        block.reset()
        block_steps(_SETTLING_STEPS)

    def singles_steps() -> None:
        for rates, angles in steps[:calls]:
            for channel, single in enumerate(singles):
                single.predict(rates[channel : channel + 1], _DT_S)
                single.update(angles[channel : channel + 1])

    settling_s = min(timeit.repeat(settling, number=1, repeat=repeats)) / _SETTLING_STEPS
    block_steps(_SETTLING_STEPS * 2)
    settled_s = min(timeit.repeat(lambda: block_steps(calls), number=1, repeat=repeats)) / calls
    singles_steps()
    singles_s = min(timeit.repeat(singles_steps, number=1, repeat=repeats)) / calls
    return settling_s, settled_s, singles_s


def _generic_filterpy_cost(calls: int, repeats: int) -> float:
    """Seconds per predict+update of the same 6-state model through filterpy's generic calls."""
    n = 3
    kalman = KalmanFilter(dim_x=2 * n, dim_z=n, dim_u=n)
    kalman.x = np.zeros((2 * n, 1))
    kalman.P = np.zeros((2 * n, 2 * n))
    kalman.R = np.eye(n) * SEED_TUNING.measurement_variance_rad2
    q_diagonal = np.tile([SEED_TUNING.angle_noise_rad2_s, SEED_TUNING.bias_noise_rad2_s3], n)
    measurement_matrix = np.zeros((n, 2 * n))
    measurement_matrix[range(n), range(0, 2 * n, 2)] = 1.0
    steps = _rates_and_angles(calls)

    def generic_steps() -> None:
        for rates, angles in steps:
            transition = np.eye(2 * n)
            control = np.zeros((2 * n, n))
            for channel in range(n):
                transition[2 * channel, 2 * channel + 1] = -_DT_S
                control[2 * channel, channel] = _DT_S
            kalman.F, kalman.B, kalman.Q = transition, control, np.diag(q_diagonal * _DT_S)
            kalman.predict(u=np.asarray(rates, dtype=float).reshape(n, 1))
            predicted = measurement_matrix @ kalman.x
            innovation = np.asarray(angles, dtype=float).reshape(n, 1) - predicted
            innovation[2, 0] = wrap_angle_rad(innovation[2, 0])
            kalman.update(predicted + innovation, R=kalman.R, H=measurement_matrix)

    generic_steps()
    return min(timeit.repeat(generic_steps, number=1, repeat=repeats)) / calls


def _wmm_costs(calls: int, repeats: int) -> tuple[float, float]:
    model = WorldMagneticModel()
    positions = iter(np.linspace(-80.0, 80.0, calls * repeats + 1))

    def uncached() -> None:
        model.field(float(next(positions)), 11.5, 0.0, 2026.5)

    def cached() -> None:
        model.field(43.9364, 11.4656, 200.0, 2026.5)

    return _best_s_per_call(uncached, calls, repeats), _best_s_per_call(cached, calls, repeats)


def _fit_cost_s(repeats: int) -> float:
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(400, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    samples = (
        directions * 47.5e-6 + np.array([12e-6, -8e-6, 25e-6]) + rng.normal(0.0, 0.2e-6, (400, 3))
    )
    return _best_s_per_call(lambda: fit_ellipsoid(samples, 47.5e-6), 1, repeats)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks and print one line per figure, against the baseline; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=5000, help="calls per timed repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the best is reported")
    args = parser.parse_args(argv)
    calls, repeats = args.calls, args.repeats

    baseline = Cost("same 6-state filter, filterpy generic calls", _generic_filterpy_cost(calls, repeats))
    update_settling_s, update_settled_s = _seed_update_costs(calls, repeats)
    block_settling_s, block_settled_s, singles_s = _block_costs(calls, repeats)
    uncached_s, cached_s = _wmm_costs(max(calls // 20, 1), repeats)
    costs = [
        Cost("SeedAttitudeEstimator.update, settled", update_settled_s),
        Cost("SeedAttitudeEstimator.update, settling", update_settling_s),
        Cost("AngleBiasKalman 3 channels predict+update, settled", block_settled_s),
        Cost("AngleBiasKalman 3 channels predict+update, settling", block_settling_s),
        Cost("AngleBiasKalman as 3 separate 2-state filters, settled", singles_s),
        Cost("accel_tilt", _best_s_per_call(lambda: accel_tilt(_LEVEL_ACCEL_M_S2), calls, repeats)),
        Cost("tilt_compensated_heading",
             _best_s_per_call(lambda: tilt_compensated_heading(_FIELD_BODY_T, 0.1, -0.05), calls, repeats)),
        Cost("WorldMagneticModel.field, computed", uncached_s),
        Cost("WorldMagneticModel.field, cached", cached_s),
        Cost("fit_ellipsoid, 400 samples", _fit_cost_s(repeats)),
    ]
    print_against_baseline(f"estimators: cost per call, best of {repeats} repeats of {calls} calls", baseline, costs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
