"""The output-error fit of a first-order lag against known answers."""

import math

import numpy as np
import pytest

from mavboat.tuning.first_order import fit_first_order

STEP_S = 0.05


def lag(inputs: np.ndarray, gain: float, time_constant_s: float, offset: float, delay: int) -> np.ndarray:
    """T y' + y = K u(t - delay) + b from y = 0, zero-order hold, exact discretisation."""
    a = math.exp(-STEP_S / time_constant_s)
    output = np.zeros(len(inputs))
    for k in range(len(inputs) - 1):
        held = inputs[k - delay] if k >= delay else 0.0
        output[k + 1] = a * output[k] + (1.0 - a) * (gain * held + offset)
    return output


def doublets(count: int) -> np.ndarray:
    """+5 deg 3 s, -5 deg 6 s, +5 deg 3 s, centred 3 s, repeated."""
    phase = (STEP_S * np.arange(count)) % 15.0
    rudder = np.where(phase < 3.0, 1.0, np.where(phase < 9.0, -1.0, np.where(phase < 12.0, 1.0, 0.0)))
    return math.radians(5.0) * rudder


@pytest.mark.parametrize("gain, time_constant_s, delay", [(0.9, 0.38, 0), (1.95, 0.28, 1), (0.5, 1.5, 2)])
def test_nomoto_from_noisy_doublets(gain, time_constant_s, delay):
    rudder = doublets(600)
    clean = lag(rudder, gain, time_constant_s, 0.003, delay)
    noisy = clean + np.random.default_rng(3).normal(0.0, 0.02, len(clean))
    fit = fit_first_order(STEP_S * np.arange(600), rudder, noisy)
    assert fit.gain == pytest.approx(gain, rel=0.05)
    assert fit.time_constant_s == pytest.approx(time_constant_s, rel=0.08)
    assert fit.delay_s == pytest.approx(delay * STEP_S)
    assert fit.offset == pytest.approx(0.003, abs=0.002)
    assert fit.rms_residual == pytest.approx(0.02, rel=0.1)
    assert 0.5 < fit.r_squared < 1.0


def test_noise_free_data_is_fitted_exactly():
    rudder = doublets(400)
    fit = fit_first_order(STEP_S * np.arange(400), rudder, lag(rudder, 2.3, 0.23, 0.0, 0))
    assert fit.gain == pytest.approx(2.3, rel=1e-3)
    assert fit.time_constant_s == pytest.approx(0.23, rel=1e-3)
    assert fit.r_squared > 0.9999


def test_step_response_with_constant_input_gives_final_value():
    """A speed step: u = 1, no offset, so K is where the speed settles and y0 where it started."""
    count = 200
    time_s = STEP_S * np.arange(count)
    speed = 1.4 + (0.8 - 1.4) * np.exp(-time_s / 1.5)
    noisy = speed + np.random.default_rng(1).normal(0.0, 0.05, count)
    fit = fit_first_order(time_s, np.ones(count), noisy, 0, with_offset=False)
    assert fit.gain == pytest.approx(1.4, abs=0.02)
    assert fit.initial == pytest.approx(0.8, abs=0.06)
    assert fit.time_constant_s == pytest.approx(1.5, rel=0.2)


def test_refuses_what_cannot_be_identified():
    with pytest.raises(ValueError, match="too few"):
        fit_first_order(np.arange(5.0), np.arange(5.0), np.arange(5.0))
    with pytest.raises(ValueError, match="never changes"):
        fit_first_order(STEP_S * np.arange(100), np.ones(100), np.ones(100))
