"""The compass's swing test: a still boat, a boat swinging to the wind, a swing through north."""

import math

import numpy as np

from estimators.angles import wrap_angle_rad
from estimators.heading_swing import HeadingSwing


def swing_of(rate_deg_s: float, noise_deg: float, start_deg: float = 30.0, seconds: float = 2.0, seed: int = 1):
    """A HeadingSwing fed 100 compass headings a second turning at ``rate_deg_s`` with white noise."""
    rng = np.random.default_rng(seed)
    swing = HeadingSwing()
    for k in range(round(seconds * 100)):
        t = k * 0.01
        swing.add(t, wrap_angle_rad(math.radians(start_deg + rate_deg_s * t + noise_deg * rng.standard_normal())))
    return swing


def test_a_still_compass_is_no_swing_and_its_rate_is_zero_within_its_standard_error():
    for seed in range(20):
        swing = swing_of(0.0, 1.2, seed=seed)
        assert not swing.swung(0.0)
    slope, standard_error = swing_of(0.0, 1.2).rate()
    # 1.2 deg a sample over 2 s at 100 Hz: sqrt(12 / (N T^2)) x 1.2 deg = 0.13 deg/s
    assert 0.1 < math.degrees(standard_error) < 0.17
    assert abs(slope) < 3.0 * standard_error


def test_a_boat_swinging_to_the_wind_at_a_degree_a_second_is_seen_through_the_noise():
    """1 deg/s under 1.2 deg of compass noise: a swing, unless the caller cares only from 2 deg/s."""
    swing = swing_of(1.0, 1.2)
    slope, _ = swing.rate()
    assert swing.swung(math.radians(0.1)) and not swing.swung(math.radians(2.0)) and abs(math.degrees(slope) - 1.0) < 0.4


def test_a_noiseless_compass_that_does_not_move_is_no_swing():
    """No scatter, no slope: nothing swung (a rate under the caller's floor never is)."""
    assert not swing_of(0.0, 0.0).swung(math.radians(0.1))


def test_a_swing_through_north_stays_continuous():
    """From 359 deg on at -2 deg/s the headings wrap through north; the slope is still -2 deg/s."""
    slope, _ = swing_of(-2.0, 0.0, start_deg=1.0).rate()
    assert abs(math.degrees(slope) + 2.0) < 1e-6
