"""Magnetometer calibration (hard and soft iron), the seed's acceptance gate, an ellipsoid fit.

Sensor model (research section 3.4): m = A h + b + noise, with h the field in the
body frame (|h| = F, the local Earth field), A the soft-iron distortion and b the
hard-iron offset. A calibration holds b and a correction W ~ A^-1 so that
h = W (m - b).
"""

import math
from dataclasses import dataclass, field

import numpy as np

TESLA_PER_GAUSS = 1e-4
HMC5883L_COUNTS_PER_GAUSS = 1090.0
"""HMC5883L gain at its 1.3 Ga range (configuration register B = 0x20), counts per gauss."""
TESLA_PER_HMC5883L_COUNT = TESLA_PER_GAUSS / HMC5883L_COUNTS_PER_GAUSS
"""One HMC5883L count at the 1.3 Ga gain, tesla (~91.7 nT)."""

_MIN_FIT_SAMPLES = 12
_MIN_FIT_CONDITIONING = 0.02
"""Least second-smallest / largest singular value of the fit's design matrix. Below it
a family of quadrics fits about equally well: ~0.006 for a yaw-only swing, ~0.02 for
yaw with +-20 deg of heel, ~0.27 for orientations over the whole sphere."""


class MagCalibrationError(ValueError):
    """A calibration cannot be built from the given values or samples."""


@dataclass(frozen=True, eq=False)
class MagCalibration:
    """Hard- and soft-iron correction of a magnetometer: corrected = W (raw - b).

    Attributes
    ----------
    hard_iron_t : ndarray, shape (3,)
        Offset b, body FRD, tesla.
    soft_iron_correction : ndarray, shape (3, 3)
        Correction W (dimensionless), the inverse of the soft-iron distortion.
    fit_residual_rms_t : float or None
        RMS of |corrected| - F over the fitted samples, tesla; None when the
        calibration was not fitted (e.g. identity or typed in).
    """

    hard_iron_t: np.ndarray
    soft_iron_correction: np.ndarray
    fit_residual_rms_t: float | None = None
    _hard_iron_xyz: tuple[float, ...] = field(init=False, repr=False)
    _correction_rows: tuple[tuple[float, ...], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        hard_iron = np.array(self.hard_iron_t, dtype=float)
        soft_iron = np.array(self.soft_iron_correction, dtype=float)
        if hard_iron.shape != (3,) or not np.isfinite(hard_iron).all():
            raise MagCalibrationError(
                f"hard_iron_t must be 3 finite values, got {self.hard_iron_t!r}"
            )
        if soft_iron.shape != (3, 3) or not np.isfinite(soft_iron).all():
            raise MagCalibrationError(
                "soft_iron_correction must be a finite 3x3 matrix, "
                f"got {self.soft_iron_correction!r}"
            )
        if abs(np.linalg.det(soft_iron)) < 1e-6:
            raise MagCalibrationError(
                f"soft_iron_correction is singular (det {np.linalg.det(soft_iron):.3g})"
            )
        hard_iron.flags.writeable = False
        soft_iron.flags.writeable = False
        object.__setattr__(self, "hard_iron_t", hard_iron)
        object.__setattr__(self, "soft_iron_correction", soft_iron)
        object.__setattr__(self, "_hard_iron_xyz", tuple(hard_iron.tolist()))
        object.__setattr__(self, "_correction_rows", tuple(map(tuple, soft_iron.tolist())))

    @classmethod
    def identity(cls) -> "MagCalibration":
        """No correction: zero offset, identity matrix."""
        return cls(hard_iron_t=np.zeros(3), soft_iron_correction=np.eye(3))

    def apply(self, raw_t: np.ndarray) -> np.ndarray:
        """Corrected body field W (raw - b), tesla, shape (3,), from a raw sample in tesla."""
        corrected: np.ndarray = self.soft_iron_correction @ (
            np.asarray(raw_t, dtype=float) - self.hard_iron_t
        )
        return corrected

    def apply_xyz(self, raw_x: float, raw_y: float, raw_z: float) -> tuple[float, float, float]:
        """``apply`` on three floats (tesla, body FRD), in plain float arithmetic.

        The per-sample path of ``GatedMagnetometer``: numpy's per-call overhead on a
        3-vector costs more than the nine products.
        """
        b_x, b_y, b_z = self._hard_iron_xyz
        row_x, row_y, row_z = self._correction_rows
        d_x, d_y, d_z = raw_x - b_x, raw_y - b_y, raw_z - b_z
        return (
            row_x[0] * d_x + row_x[1] * d_y + row_x[2] * d_z,
            row_y[0] * d_x + row_y[1] * d_y + row_y[2] * d_z,
            row_z[0] * d_x + row_z[1] * d_y + row_z[2] * d_z,
        )


@dataclass(frozen=True)
class MagGate:
    """The seed's sample acceptance: a per-axis bound and a shell between two spheres.

    A sample passes when every raw axis lies strictly inside +-axis_limit_t and the
    norm of the corrected vector lies strictly between min_norm_t and max_norm_t.

    Attributes
    ----------
    axis_limit_t : float
        Bound on each raw axis, tesla.
    min_norm_t, max_norm_t : float
        Radii of the inner and outer spheres, tesla.
    """

    axis_limit_t: float
    min_norm_t: float
    max_norm_t: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.axis_limit_t) and self.axis_limit_t > 0.0):
            raise ValueError(
                f"MagGate.axis_limit_t must be finite and > 0, got {self.axis_limit_t!r}"
            )
        if not (0.0 <= self.min_norm_t < self.max_norm_t and math.isfinite(self.max_norm_t)):
            raise ValueError(
                "MagGate needs 0 <= min_norm_t < max_norm_t (finite), "
                f"got {self.min_norm_t!r}, {self.max_norm_t!r}"
            )

    def scaled(self, factor: float) -> "MagGate":
        """This gate with every bound times ``factor`` (the same shell around a field ``factor`` times as strong)."""
        return MagGate(self.axis_limit_t * factor, self.min_norm_t * factor, self.max_norm_t * factor)

    def accepts(self, raw_t: np.ndarray, corrected_t: np.ndarray) -> bool:
        """True when the raw sample and its corrected vector (tesla, shape (3,)) pass both tests."""
        raw_x, raw_y, raw_z = np.asarray(raw_t, dtype=float).tolist()
        return self.accepts_xyz(
            raw_x, raw_y, raw_z, *np.asarray(corrected_t, dtype=float).tolist()
        )

    def accepts_xyz(
        self,
        raw_x: float,
        raw_y: float,
        raw_z: float,
        corrected_x: float,
        corrected_y: float,
        corrected_z: float,
    ) -> bool:
        """``accepts`` on the six components, tesla (NaN anywhere fails)."""
        limit_t = self.axis_limit_t
        if not (abs(raw_x) < limit_t and abs(raw_y) < limit_t and abs(raw_z) < limit_t):
            return False
        return self.min_norm_t < math.hypot(corrected_x, corrected_y, corrected_z) < self.max_norm_t


SEED_MAG_GATE = MagGate(
    axis_limit_t=600 * TESLA_PER_HMC5883L_COUNT,
    min_norm_t=420 * TESLA_PER_HMC5883L_COUNT,
    max_norm_t=585 * TESLA_PER_HMC5883L_COUNT,
)
"""The seed's numbers (axis +-600, spheres 420 and 585 counts) at 1090 counts/G:
+-55.0 uT per axis, norm between 38.5 and 53.7 uT (the Earth field in Italy is ~47 uT)."""

SEED_MAG_GATE_FIELD_T = 47.5e-6
"""The Earth field the seed's gate was set around: Lake Vicchio, 47.5 uT (WMM-2025, 2026)."""

EARTH_FIELD_RANGE_T = (21.0e-6, 68.0e-6)
"""Weakest and strongest main field anywhere at the surface over WMM-2025's life (21.9 uT in the
South Atlantic Anomaly, 67.0 uT south of Australia), with a little margin, tesla."""


def gate_around_field(gate: MagGate, set_for_t: float, expected_t: float | None) -> MagGate:
    """``gate``, set around a field of ``set_for_t``, moved around the field ``expected_t`` at the boat.

    With ``expected_t`` None (the place not known yet) the gate spans every field on Earth:
    its inner sphere scaled to the weakest, its outer sphere and axis bound to the strongest.
    """
    if expected_t is not None:
        return gate.scaled(expected_t / set_for_t)
    weakest_t, strongest_t = EARTH_FIELD_RANGE_T
    strongest = gate.scaled(strongest_t / set_for_t)
    return MagGate(strongest.axis_limit_t, gate.min_norm_t * weakest_t / set_for_t, strongest.max_norm_t)


class GatedMagnetometer:
    """Calibrate each sample, gate it, and keep the last good one (the seed's scheme).

    The seed holds each out-of-bound axis at its previous value and then gates the
    mixed vector; here a sample failing any test is rejected whole, so a held
    sample is always one real measurement.

    Parameters
    ----------
    calibration : MagCalibration
        Applied to every raw sample before the norm test.
    gate : MagGate or None
        Acceptance test; None accepts every finite sample.
    """

    def __init__(self, calibration: MagCalibration, gate: MagGate | None) -> None:
        self._calibration = calibration
        self._gate = gate
        self._last_good_xyz_t: tuple[float, float, float] | None = None
        self._last_good_array_t: np.ndarray | None = None

    def set_gate(self, gate: MagGate | None) -> None:
        """Judge the samples from now on by ``gate`` (None accepts every finite sample)."""
        self._gate = gate

    def reset(self) -> None:
        """Forget the last good sample."""
        self._last_good_xyz_t = None
        self._last_good_array_t = None

    def offer(self, raw_t: np.ndarray) -> bool:
        """Calibrate and gate one raw sample (tesla, body FRD); True if it was accepted."""
        raw = np.asarray(raw_t, dtype=float)
        if raw.shape != (3,):
            raise ValueError(f"magnetometer sample must have shape (3,), got {raw.shape}")
        raw_x, raw_y, raw_z = raw.tolist()
        return self.offer_xyz(raw_x, raw_y, raw_z)

    def offer_xyz(self, raw_x: float, raw_y: float, raw_z: float) -> bool:
        """``offer`` on the three raw components, tesla, body FRD."""
        if not (math.isfinite(raw_x) and math.isfinite(raw_y) and math.isfinite(raw_z)):
            return False
        corrected = self._calibration.apply_xyz(raw_x, raw_y, raw_z)
        if self._gate is not None and not self._gate.accepts_xyz(raw_x, raw_y, raw_z, *corrected):
            return False
        self._last_good_xyz_t = corrected
        self._last_good_array_t = None
        return True

    @property
    def last_good_t(self) -> np.ndarray | None:
        """The last accepted corrected sample, tesla, shape (3,) read-only; None before any."""
        if self._last_good_array_t is None and self._last_good_xyz_t is not None:
            held = np.array(self._last_good_xyz_t)
            held.flags.writeable = False
            self._last_good_array_t = held
        return self._last_good_array_t

    @property
    def last_good_xyz_t(self) -> tuple[float, float, float] | None:
        """``last_good_t`` as three floats, tesla; None before any."""
        return self._last_good_xyz_t


def fit_ellipsoid(samples_t: np.ndarray, field_t: float) -> MagCalibration:
    """Fit hard and soft iron to raw samples spread over many orientations.

    Linear least squares on the general quadric (research section 3.4; the
    conic-fit family of Li & Griffiths 2004): rows [x^2, y^2, z^2, 2xy, 2xz, 2yz,
    2x, 2y, 2z, 1] times v = 0, v the right singular vector of the smallest
    singular value, giving m^T M m + 2 n^T m + d = 0. Then b = -M^-1 n,
    s = b^T M b - d and W = F (M / s)^(1/2) with the symmetric square root, so
    that |W (m - b)| = F on the fitted surface. The samples are centred and
    scaled before the fit for conditioning. A rotation of the sensor against the
    body cannot be seen by any such fit (W is the rotation-free solution).

    Parameters
    ----------
    samples_t : ndarray, shape (N, 3)
        Raw magnetometer samples, tesla, N >= 12, covering the sphere of
        orientations (a yaw-only swing leaves the fit undetermined).
    field_t : float
        Local Earth field magnitude F, tesla (e.g. from the WMM).

    Returns
    -------
    MagCalibration
        With ``fit_residual_rms_t`` = RMS(|W (m - b)| - F) over the samples, tesla.

    Raises
    ------
    MagCalibrationError
        Too few or non-finite samples, a non-positive field, or samples that do not
        determine an ellipsoid (too little coverage, or a quadric that is not one).
    """
    samples = np.asarray(samples_t, dtype=float)
    if samples.ndim != 2 or samples.shape[1] != 3:
        raise MagCalibrationError(f"samples_t must have shape (N, 3), got {samples.shape}")
    if samples.shape[0] < _MIN_FIT_SAMPLES:
        raise MagCalibrationError(
            f"fit_ellipsoid needs at least {_MIN_FIT_SAMPLES} samples, got {samples.shape[0]}"
        )
    bad_rows = np.flatnonzero(~np.isfinite(samples).all(axis=1))
    if bad_rows.size:
        raise MagCalibrationError(
            f"samples_t row {bad_rows[0]} is not finite: {samples[bad_rows[0]]!r}"
        )
    if not (math.isfinite(field_t) and field_t > 0.0):
        raise MagCalibrationError(f"field_t must be finite and > 0, got {field_t!r}")

    centre = samples.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((samples - centre) ** 2, axis=1))))
    if scale <= 1e-9 * float(np.max(np.abs(samples))):
        raise MagCalibrationError(
            "samples do not spread: rotate the sensor through more orientations"
        )
    unit = (samples - centre) / scale
    x, y, z = unit[:, 0], unit[:, 1], unit[:, 2]
    design = np.column_stack(
        [x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y, 2 * z, np.ones_like(x)]
    )
    _, singular_values, right_vectors = np.linalg.svd(design, full_matrices=False)
    conditioning = singular_values[-2] / singular_values[0]
    if conditioning < _MIN_FIT_CONDITIONING:
        raise MagCalibrationError(
            f"samples do not determine an ellipsoid (conditioning {conditioning:.3g} < "
            f"{_MIN_FIT_CONDITIONING}): rotate the sensor through more orientations"
        )
    v = right_vectors[-1]
    quadratic = np.array([[v[0], v[3], v[4]], [v[3], v[1], v[5]], [v[4], v[5], v[2]]])
    linear, constant = v[6:9], v[9]
    if np.linalg.eigvalsh(quadratic)[0] < 0.0:
        quadratic, linear, constant = -quadratic, -linear, -constant
    if np.linalg.eigvalsh(quadratic)[0] <= 0.0:
        raise MagCalibrationError(
            "the fitted quadric is not an ellipsoid: rotate the sensor through more orientations"
        )
    centre_unit = -np.linalg.solve(quadratic, linear)
    level = float(centre_unit @ quadratic @ centre_unit - constant)
    if level <= 0.0:
        raise MagCalibrationError("the fitted quadric is not an ellipsoid (empty surface)")
    eigenvalues, eigenvectors = np.linalg.eigh(quadratic / level)
    root = eigenvectors @ np.diag(np.sqrt(eigenvalues)) @ eigenvectors.T

    hard_iron_t = centre + scale * centre_unit
    correction = (field_t / scale) * root
    corrected_norms = np.linalg.norm((samples - hard_iron_t) @ correction.T, axis=1)
    residual_rms_t = float(np.sqrt(np.mean((corrected_norms - field_t) ** 2)))
    return MagCalibration(
        hard_iron_t=hard_iron_t,
        soft_iron_correction=correction,
        fit_residual_rms_t=residual_rms_t,
    )
