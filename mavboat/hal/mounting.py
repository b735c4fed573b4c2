"""How the sensors sit in the hull: the IMU board's rotation, the GPS antenna's lever arm."""

from __future__ import annotations

import math
from dataclasses import replace

from mavboat.state import GpsFix, Vector3

Matrix3 = tuple[Vector3, Vector3, Vector3]
EARTH_RADIUS_M = 6_378_137.0
"""WGS-84 equatorial radius: a lever arm of metres needs no better."""


def rotation_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Matrix3:
    """Board axes to boat axes: R = Rz(yaw) Ry(pitch) Rx(roll), the board's attitude in the hull."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def rotate(matrix: Matrix3, vector: Vector3) -> Vector3:
    """``matrix @ vector``."""
    x, y, z = vector
    r0, r1, r2 = matrix
    return (r0[0] * x + r0[1] * y + r0[2] * z, r1[0] * x + r1[1] * y + r1[2] * z, r2[0] * x + r2[1] * y + r2[2] * z)


def is_identity(matrix: Matrix3) -> bool:
    """True when the board sits square in the hull (nothing to rotate)."""
    return all(abs(matrix[i][j] - (1.0 if i == j else 0.0)) < 1e-12 for i in range(3) for j in range(3))


def at_imu(fix: GpsFix, antenna_offset_m: Vector3, yaw_rad: float | None) -> GpsFix:
    """The fix moved from the antenna to the IMU, given the boat's heading (unchanged without one).

    ``antenna_offset_m`` is the antenna from the IMU, forward, starboard, down; the boat is
    taken level (a boat's roll and pitch move a low antenna by centimetres).
    """
    forward, starboard, down = antenna_offset_m
    if yaw_rad is None or not fix.has_fix or (forward == 0.0 and starboard == 0.0 and down == 0.0):
        return fix
    cos_yaw, sin_yaw = math.cos(yaw_rad), math.sin(yaw_rad)
    north = cos_yaw * forward - sin_yaw * starboard
    east = sin_yaw * forward + cos_yaw * starboard
    lat = fix.lat_deg - math.degrees(north / EARTH_RADIUS_M)
    lon = fix.lon_deg - math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(fix.lat_deg))))
    lon = (lon + 180.0) % 360.0 - 180.0
    return replace(fix, lat_deg=lat, lon_deg=lon, alt_m=fix.alt_m + down)
