"""The current from the slip across the bow, and the crab angle a path needs in it."""

import math

import pytest

from mavboat.navigation.current_estimate import CurrentEstimator, crab_for_path

CURRENT = (0.2, -0.1)  # m/s north, east


def slip(heading_rad: float, water_speed_m_s: float = 1.4) -> tuple[float, float]:
    """Ground velocity of a boat making ``water_speed_m_s`` along its bow in CURRENT."""
    return (water_speed_m_s * math.cos(heading_rad) + CURRENT[0], water_speed_m_s * math.sin(heading_rad) + CURRENT[1])


def test_one_heading_sees_only_the_current_across_the_bow():
    """Sailing north, only the east component (-0.1) is seen; north stays unknown (0)."""
    estimator = CurrentEstimator()
    for _ in range(200):
        estimator.update(0.0, slip(0.0), 0.1)
    assert estimator.current_ne == pytest.approx((0.0, -0.1), abs=1e-3)


def test_two_headings_see_the_whole_current():
    estimator = CurrentEstimator()
    for heading in (0.0, math.pi / 2, 0.0, math.pi / 2):
        for _ in range(100):
            estimator.update(heading, slip(heading), 0.1)
    assert estimator.current_ne == pytest.approx(CURRENT, abs=0.01)


def test_reset_forgets_the_current():
    estimator = CurrentEstimator()
    estimator.update(0.0, slip(0.0), 0.1)
    estimator.reset()
    assert estimator.current_ne == (0.0, 0.0)


def test_the_crab_angle_cancels_the_current_across_the_path():
    """0.3 m/s toward the north on an eastbound path at 1.5 m/s over ground (no along-path
    component): asin(0.3 / 1.5); with 0.3 m/s against the boat too, the water speed is 1.8."""
    assert crab_for_path((0.3, 0.0), math.pi / 2, 1.5) == pytest.approx(-math.asin(0.3 / 1.5))
    assert crab_for_path((0.3, -0.3), math.pi / 2, 1.5) == pytest.approx(-math.asin(0.3 / 1.8))
    assert crab_for_path((0.0, 0.0), 1.0, 1.5) == 0.0
