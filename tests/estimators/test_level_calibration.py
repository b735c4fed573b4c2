"""The on-water compass calibration: circles driven level recover the horizontal iron."""

import math

import numpy as np
import pytest

from estimators.compass_correction import CompassCorrection
from estimators.level_calibration import fit_level_calibration
from tests.estimators.synthetic_attitude import DIP_RAD, EARTH_FIELD_T, earth_field_ned, field_body

HORIZONTAL_T, DOWN_T = EARTH_FIELD_T * math.cos(DIP_RAD), EARTH_FIELD_T * math.sin(DIP_RAD)
SOFT_IRON = np.array([[1.04, 0.03, -0.02], [0.03, 0.97, 0.01], [-0.02, 0.01, 1.01]])
HARD_IRON_T = np.array([12e-6, -8e-6, 25e-6])  # 120, -80, 250 mG (the current-and-wind scenario's)


def circle(headings_rad, rng):
    raw = np.array([SOFT_IRON @ field_body(earth_field_ned(), 0.0, 0.0, h) + HARD_IRON_T for h in headings_rad])
    return raw + rng.normal(0.0, 2e-7, raw.shape)


def heading_errors_deg(correction: CompassCorrection, headings_rad) -> np.ndarray:
    errors = []
    for h in headings_rad:
        raw = tuple(SOFT_IRON @ field_body(earth_field_ned(), 0.0, 0.0, h) + HARD_IRON_T)
        x, y, _ = correction.apply(raw, 0.0)
        errors.append(math.degrees(math.remainder(math.atan2(-y, x) - h, 2 * math.pi)))
    return np.array(errors)


def test_two_circles_level_recover_the_heading_to_a_tenth_of_a_degree():
    """Strong iron (120, -80, 250) mG and a soft-iron matrix with 3 % couplings bend the heading by
    tens of degrees; fitted from two noisy circles the corrected heading is within 0.1 deg
    everywhere, the corrected vertical field is the expected one and the fitness is about the
    2 mG noise."""
    rng = np.random.default_rng(2)
    headings = np.linspace(0.0, 4 * math.pi, 400)
    fit = fit_level_calibration(circle(headings, rng), HORIZONTAL_T, DOWN_T)
    check = np.linspace(-math.pi, math.pi, 73)
    assert np.max(np.abs(heading_errors_deg(CompassCorrection(), check))) > 20.0
    calibrated = CompassCorrection(fit.offsets_t, fit.diagonal, fit.off_diagonal)
    assert np.max(np.abs(heading_errors_deg(calibrated, check))) < 0.1
    vertical = [calibrated.apply(tuple(s), 0.0)[2] for s in circle(check, rng)]
    assert np.mean(vertical) == pytest.approx(DOWN_T, abs=0.05e-6)
    assert fit.fitness_t == pytest.approx(2e-7, rel=0.5)
    assert fit.diagonal[2] == 1.0 and fit.off_diagonal[1:] == (0.0, 0.0)  # the vertical terms level circles cannot see


def test_a_boat_that_did_not_turn_is_refused():
    rng = np.random.default_rng(1)
    with pytest.raises(ValueError, match="circles"):
        fit_level_calibration(circle(np.full(50, 0.3), rng), HORIZONTAL_T, DOWN_T)
