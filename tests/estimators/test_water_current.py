"""The water's current from straight runs on several headings."""

import math

import pytest

from estimators.water_current import WaterCurrentEstimator

CURRENT = (0.1, 0.28)  # m/s north, east (0.3 m/s toward 70 deg)


def run(estimator, heading_deg, start_s, heading_error_deg=0.0, speed=1.4, fixes=50):
    """A straight run through the water along ``heading_deg``; the heading told ``heading_error_deg`` off."""
    heading = math.radians(heading_deg)
    velocity = (speed * math.cos(heading) + CURRENT[0], speed * math.sin(heading) + CURRENT[1])
    for k in range(fixes):
        estimator.add(start_s + 0.1 * k, velocity, heading + math.radians(heading_error_deg))


def test_runs_on_one_heading_do_not_tell_the_current_and_runs_on_four_do():
    estimator = WaterCurrentEstimator()
    run(estimator, 0.0, 0.0)
    assert estimator.current_ne_m_s is None  # only its east part is seen
    for index, heading in enumerate((90.0, 180.0, 270.0), start=1):
        run(estimator, heading, 10.0 * index)
    assert estimator.current_ne_m_s == pytest.approx(CURRENT, abs=1e-9)


def test_a_constant_heading_error_is_not_taken_for_a_current():
    """Told the heading 3 deg off on a square of runs: the error's cross-bow part turns with the
    heading and averages out; the current comes out within a centimetre per second."""
    estimator = WaterCurrentEstimator()
    for index, heading in enumerate((0.0, 90.0, 180.0, 270.0)):
        run(estimator, heading, 10.0 * index, heading_error_deg=3.0)
    assert estimator.current_ne_m_s == pytest.approx(CURRENT, abs=0.015)
