"""Compass calibration from circles driven on the water: what a boat that cannot be tumbled can learn.

Level, the body field traces an ellipse in (x, y) as the boat turns, while z stays put. An
algebraic conic fit gives the ellipse's centre (the horizontal hard iron, plus whatever the
soft iron couples in from the constant vertical field) and its shape (the horizontal 2 x 2
soft-iron block), scaled so the corrected circle has the World Magnetic Model's horizontal
strength. What level circles cannot tell apart: the vertical hard iron from the vertical
scale, and the x-z / y-z couplings from the horizontal offsets. So the vertical terms are
fixed (COMPASS_DIA_Z = 1, COMPASS_ODI_Y = COMPASS_ODI_Z = 0) and the vertical offset is what
makes the mean z the model's vertical field. The heading is then right while level; heeled,
the couplings not recovered come back as a heading error of about coupling x tan(dip) per
radian of heel (a 0.02 coupling at 5 deg of heel and 60 deg of dip: 0.2 deg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LevelCalibration:
    """ArduPilot's terms (corrected = S (raw + offsets)), tesla, and the fit's quality.

    ``fitness_t``: RMS of the corrected horizontal strength about the expected one, tesla
    (ArduPilot reports its fitness in mGauss: 1 mG = 1e-7 T).
    """

    offsets_t: tuple[float, float, float]
    diagonal: tuple[float, float, float]
    off_diagonal: tuple[float, float, float]
    fitness_t: float


def fit_level_calibration(samples_t: np.ndarray, horizontal_t: float, down_t: float) -> LevelCalibration:
    """Fit the horizontal ellipse of raw samples (N, 3) taken while circling level.

    ``horizontal_t`` and ``down_t`` are the expected field's horizontal and vertical (down
    positive) parts at the boat, tesla (the World Magnetic Model's).

    Raises
    ------
    ValueError
        Fewer than 20 samples, or samples that do not trace an ellipse (a boat that did not turn).
    """
    samples = np.asarray(samples_t, dtype=float)
    if samples.ndim != 2 or samples.shape[1] != 3 or len(samples) < 20:
        raise ValueError("need at least 20 samples of a 3-axis field")
    scale = float(np.max(np.abs(samples[:, :2]))) or 1.0
    x, y = samples[:, 0] / scale, samples[:, 1] / scale
    # a x^2 + b xy + c y^2 + d x + e y = 1
    design = np.column_stack([x * x, x * y, y * y, x, y])
    (a, b, c, d, e), *_ = np.linalg.lstsq(design, np.ones_like(x), rcond=None)
    shape = np.array([[a, b / 2.0], [b / 2.0, c]])
    eigenvalues = np.linalg.eigvalsh(shape)
    if not np.all(eigenvalues > 0.0):
        raise ValueError("the samples do not trace an ellipse: drive full circles")
    centre = -0.5 * np.linalg.solve(shape, np.array([d, e]))
    level = 1.0 + float(centre @ shape @ centre)
    if level <= 0.0:
        raise ValueError("the samples do not trace an ellipse: drive full circles")
    values, vectors = np.linalg.eigh(shape / level)
    root = vectors @ np.diag(np.sqrt(values)) @ vectors.T  # maps the ellipse onto the unit circle
    soft = root * (horizontal_t / scale)
    offsets_xy = -centre * scale
    offset_z = down_t - float(np.mean(samples[:, 2]))
    corrected = (samples[:, :2] + offsets_xy) @ soft.T
    fitness = float(np.sqrt(np.mean((np.hypot(corrected[:, 0], corrected[:, 1]) - horizontal_t) ** 2)))
    return LevelCalibration(
        offsets_t=(float(offsets_xy[0]), float(offsets_xy[1]), offset_z),
        diagonal=(float(soft[0, 0]), float(soft[1, 1]), 1.0),
        off_diagonal=(float(soft[0, 1]), 0.0, 0.0),
        fitness_t=fitness,
    )
