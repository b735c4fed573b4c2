"""Output-error fit of a first-order lag, T y' + y = K u + b, to sampled input and output.

The model is simulated from the input alone (zero-order hold between evenly spaced samples, a
dead time of whole samples) and compared with the measured output; the squared error is minimised. Unlike
a regression of y' on y and u (equation error), measurement noise on y then biases neither K
nor T, and no derivative of a noisy signal is taken. For a given T the simulated output is
linear in (y0, K, b), so those come from linear least squares and only T is searched (on
log T, bounded); the dead time is tried over a few samples and the best kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.signal import lfilter

MIN_TIME_CONSTANT_S = 0.01
MAX_TIME_CONSTANT_S = 30.0


@dataclass(frozen=True)
class FirstOrderFit:
    """T y' + y = K u(t - delay) + b fitted to one record."""

    gain: float
    """K: output per unit of input in steady state."""
    time_constant_s: float
    offset: float
    """b: the steady output with no input (a gyro bias left over, rudder trim, a current)."""
    initial: float
    """y at the first sample."""
    delay_s: float
    rms_residual: float
    r_squared: float
    """1 - residual variance / output variance: the share of the output the model explains."""
    samples: int


def _lag_responses(step_s: float, inputs: np.ndarray, time_constant_s: float) -> np.ndarray:
    """(N, 3): the responses of the lag to y0 = 1, to the input (K = 1) and to b = 1, from zero."""
    a = math.exp(-step_s / time_constant_s)
    numerator, denominator = [0.0, 1.0 - a], [1.0, -a]
    return np.column_stack([a ** np.arange(len(inputs)), lfilter(numerator, denominator, inputs),
                            lfilter(numerator, denominator, np.ones_like(inputs))])


def _solve(step_s: float, inputs: np.ndarray, output: np.ndarray, time_constant_s: float,
           with_offset: bool) -> tuple[np.ndarray, float]:
    """Best (y0, K, b) for this T and the residual sum of squares."""
    design = _lag_responses(step_s, inputs, time_constant_s)
    if not with_offset:
        design = design[:, :2]
    coefficients, *_ = np.linalg.lstsq(design, output, rcond=None)
    residual = output - design @ coefficients
    if not with_offset:
        coefficients = np.append(coefficients, 0.0)
    return coefficients, float(residual @ residual)


def fit_first_order(time_s: np.ndarray, inputs: np.ndarray, output: np.ndarray, max_delay_samples: int = 3,
                    with_offset: bool = True) -> FirstOrderFit:
    """Fit T y' + y = K u(t - delay) + b; ``inputs[k]`` holds from ``time_s[k]`` to the next sample.

    The samples are taken as evenly spaced at their median interval (a record with gaps is
    to be split first: ``mavboat.tuning.segments`` does).

    Raises
    ------
    ValueError
        With fewer than 10 samples, or when an offset is fitted and the input never changes.
        (With a constant input and no offset, K u is the steady output and y0 where it started:
        a step response.)
    """
    time_s, inputs, output = (np.asarray(a, dtype=float) for a in (time_s, inputs, output))
    if len(time_s) < 10 + max_delay_samples:
        raise ValueError(f"{len(time_s)} samples: too few to fit a first-order lag")
    if with_offset and np.ptp(inputs) <= 0.0:
        raise ValueError("the input never changes: its gain and the offset cannot be told apart")
    step_s = float(np.median(np.diff(time_s)))
    best: FirstOrderFit | None = None
    for delay in range(max_delay_samples + 1):
        u = inputs[: len(inputs) - delay]
        y = output[delay:]

        def cost(log_tc: float) -> float:
            return _solve(step_s, u, y, math.exp(log_tc), with_offset)[1]

        search = minimize_scalar(cost, bounds=(math.log(MIN_TIME_CONSTANT_S), math.log(MAX_TIME_CONSTANT_S)),
                                 method="bounded", options={"xatol": 1e-4})
        time_constant = math.exp(float(search.x))
        (initial, gain, offset), squares = _solve(step_s, u, y, time_constant, with_offset)
        spread = float(np.sum((y - y.mean()) ** 2))
        fit = FirstOrderFit(
            gain=float(gain), time_constant_s=time_constant, offset=float(offset), initial=float(initial),
            delay_s=delay * step_s, rms_residual=math.sqrt(squares / len(y)),
            r_squared=1.0 - squares / spread if spread > 0 else 0.0, samples=len(y))
        if best is None or fit.rms_residual < best.rms_residual:
            best = fit
    assert best is not None
    return best
