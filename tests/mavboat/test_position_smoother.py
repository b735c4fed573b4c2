"""The guidance position: dead-reckoned with the ground velocity, pulled towards each new fix."""

import math

import numpy as np
import pytest

from mission.geodesy import LocalFrame
from mavboat.navigation.position_smoother import PositionSmoother
from mavboat.state import NavState

ORIGIN = (43.936445, 11.465400)


def fix(north_m: float, east_m: float, velocity=(0.0, 0.0)) -> tuple[float, float, NavState]:
    point = LocalFrame(*ORIGIN).to_latlon(north_m, east_m)
    nav = NavState(0.0, point.lat_deg, point.lon_deg, 0.0, (*velocity, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), True, True)
    return north_m, east_m, nav


def test_the_first_fix_is_taken_as_it_is():
    assert PositionSmoother().update(*fix(3.0, -2.0), 0.1, 3.0) == (3.0, -2.0)


def test_a_steady_velocity_is_followed_without_lag():
    """1 m/s north, a fix every 0.1 s on the true track: the smoothed position stays on it."""
    smoother = PositionSmoother()
    for step in range(100):
        north, east = smoother.update(*fix(0.1 * step, 0.0, (1.0, 0.0)), 0.1 if step else 0.0, 3.0)
    assert north == pytest.approx(9.9, abs=1e-6) and east == pytest.approx(0.0, abs=1e-9)


def test_white_noise_on_the_fixes_is_reduced_as_sqrt_of_the_fix_period_over_twice_tau():
    """0.3 m white noise at 10 Hz, tau 3 s, boat at rest: about 0.3 * sqrt(0.1 / 6) = 0.04 m left."""
    rng = np.random.default_rng(1)
    smoother = PositionSmoother()
    out = [smoother.update(*fix(*rng.normal(0.0, 0.3, 2)), 0.1, 3.0)[0] for _ in range(20000)]
    assert np.std(out[1000:]) == pytest.approx(0.3 * math.sqrt(0.1 / 6.0), rel=0.2)


def test_a_repeated_fix_is_not_counted_twice_and_no_time_constant_means_raw():
    smoother = PositionSmoother()
    smoother.update(*fix(0.0, 0.0), 0.0, 3.0)
    first = smoother.update(*fix(1.0, 0.0), 0.05, 3.0)
    assert smoother.update(*fix(1.0, 0.0), 0.05, 3.0) == first
    assert PositionSmoother().update(*fix(1.0, 0.0), 0.1, 0.0) == (1.0, 0.0)
    raw = PositionSmoother()
    raw.update(*fix(0.0, 0.0), 0.0, 0.0)
    assert raw.update(*fix(2.0, 1.0), 0.1, 0.0) == (2.0, 1.0)
