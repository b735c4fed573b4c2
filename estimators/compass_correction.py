"""The compass correction ArduPilot applies, and the measurement of the motor's field per ampere.

corrected = S (raw + offsets) + motor_per_a * current, with S the symmetric soft-iron matrix
[[dia_x, odi_x, odi_y], [odi_x, dia_y, odi_z], [odi_y, odi_z, dia_z]] (COMPASS_OFS_*,
COMPASS_DIA_*, COMPASS_ODI_*, COMPASS_MOT_* with COMPASS_MOTCT = 2 in ArduPilot's AP_Compass).
The motor term is the negative of the field the motor's current makes at the sensor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class CompassCorrection:
    """Offsets, soft-iron matrix terms and motor compensation, tesla and tesla per ampere."""

    offsets_t: Vector3 = (0.0, 0.0, 0.0)
    diagonal: Vector3 = (1.0, 1.0, 1.0)
    off_diagonal: Vector3 = (0.0, 0.0, 0.0)
    motor_t_per_a: Vector3 = (0.0, 0.0, 0.0)

    def apply(self, raw_t: Vector3, current_a: float) -> Vector3:
        """The corrected field for one raw sample and the motor current at that time, tesla."""
        o_x, o_y, o_z = self.offsets_t
        x, y, z = raw_t[0] + o_x, raw_t[1] + o_y, raw_t[2] + o_z
        d_x, d_y, d_z = self.diagonal
        xy, xz, yz = self.off_diagonal
        k_x, k_y, k_z = self.motor_t_per_a
        return (d_x * x + xy * y + xz * z + k_x * current_a,
                xy * x + d_y * y + yz * z + k_y * current_a,
                xz * x + yz * y + d_z * z + k_z * current_a)


def motor_compensation_t_per_a(fields_t: np.ndarray, currents_a: np.ndarray) -> tuple[Vector3, float]:
    """COMPASS_MOT from samples taken while the boat keeps its attitude and the throttle ramps.

    ArduPilot's compassmot, on the water: moored (or held straight and level, heading from the
    gyro), the Earth's field in body axes stays put, so whatever changes with the current is the
    motor's. A straight line through (current, field) per axis; returns the compensation (the
    negative slope), tesla per ampere, and the share of the field's change it explains (0..1;
    ArduPilot reports this "interference" in percent of the Earth field instead).

    Raises
    ------
    ValueError
        Fewer than 10 samples, or a current that does not vary by at least 1 A.
    """
    fields = np.asarray(fields_t, dtype=float)
    currents = np.asarray(currents_a, dtype=float)
    if fields.ndim != 2 or fields.shape[1] != 3 or len(fields) != len(currents) or len(currents) < 10:
        raise ValueError("need at least 10 samples of a 3-axis field, each with its current")
    if np.ptp(currents) < 1.0:
        raise ValueError(f"the current varied by {np.ptp(currents):.2f} A: ramp the throttle (>= 1 A)")
    design = np.column_stack([np.ones_like(currents), currents])
    coefficients, *_ = np.linalg.lstsq(design, fields, rcond=None)
    slope = coefficients[1]
    residual = fields - design @ coefficients
    spread = fields - fields.mean(axis=0)
    total = float(np.sum(spread * spread))
    explained = 1.0 - float(np.sum(residual * residual)) / total if total > 0.0 else 0.0
    return (float(-slope[0]), float(-slope[1]), float(-slope[2])), explained
