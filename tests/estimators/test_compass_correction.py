"""The compass correction as AP_Compass applies it, and the motor's field per ampere measured."""

import numpy as np
import pytest

from estimators.compass_correction import CompassCorrection, motor_compensation_t_per_a


def test_offsets_then_the_soft_iron_matrix_then_the_motor_term():
    """raw (10, 20, 30) + offsets (1, -2, 3) = (11, 18, 33); S = [[1.1, 0.1, 0], [0.1, 0.9, 0.2],
    [0, 0.2, 1]] gives (13.9, 23.9, 36.6); 4 A of (0.5, -1, 0) per ampere adds (2, -4, 0)."""
    correction = CompassCorrection(offsets_t=(1.0, -2.0, 3.0), diagonal=(1.1, 0.9, 1.0),
                                   off_diagonal=(0.1, 0.0, 0.2), motor_t_per_a=(0.5, -1.0, 0.0))
    assert correction.apply((10.0, 20.0, 30.0), 4.0) == pytest.approx((15.9, 19.9, 36.6))
    assert CompassCorrection().apply((10.0, 20.0, 30.0), 4.0) == (10.0, 20.0, 30.0)


def test_a_throttle_ramp_at_a_fixed_attitude_gives_the_motor_compensation():
    """The Earth field in body axes held at (20, -5, 40) uT, the motor adding (0.15, -0.05, 0.2) uT
    per ampere over a 0-8 A ramp, 0.2 uT of noise: the compensation is the negative slope, and it
    explains nearly all of the change."""
    rng = np.random.default_rng(5)
    currents = np.linspace(0.0, 8.0, 200)
    per_ampere = np.array([0.15e-6, -0.05e-6, 0.2e-6])
    fields = np.array([20e-6, -5e-6, 40e-6]) + np.outer(currents, per_ampere) + rng.normal(0.0, 0.2e-7, (200, 3))
    compensation, explained = motor_compensation_t_per_a(fields, currents)
    assert compensation == pytest.approx(tuple(-per_ampere), abs=2e-9)
    assert explained > 0.99


def test_a_ramp_without_current_change_is_refused():
    with pytest.raises(ValueError, match="ramp the throttle"):
        motor_compensation_t_per_a(np.zeros((20, 3)), np.full(20, 2.0))
