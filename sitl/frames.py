"""Rotations between the NED world frame and the FRD body frame.

Attitude is the ZYX Euler triple (roll, pitch, yaw): yaw 0 = north, clockwise positive,
roll positive = starboard side down, pitch positive = bow up (Fossen 2021, ch. 2,
"Kinematics": R_b^n = R_z(yaw) R_y(pitch) R_x(roll)). Plain floats: these run every step.
"""

import math

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]
Quaternion = tuple[float, float, float, float]

_TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] (radians)."""
    return math.pi - (math.pi - angle_rad) % _TWO_PI


def body_to_ned_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Matrix3:
    """Rotation matrix R_b^n taking FRD body vectors to NED (rows are NED axes)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def ned_to_body(matrix: Matrix3, vector_ned: Vector3) -> Vector3:
    """Express a NED vector in the body frame: R_b^n transposed times the vector."""
    (a, b, c), (d, e, f), (g, h, i) = matrix
    x, y, z = vector_ned
    return (a * x + d * y + g * z, b * x + e * y + h * z, c * x + f * y + i * z)


def attitude_quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quaternion:
    """Hamilton quaternion [w, x, y, z] of the NED-to-body attitude (MAVLink convention)."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def body_rates_from_euler_rates(
    roll_rad: float,
    pitch_rad: float,
    roll_rate_rad_s: float,
    pitch_rate_rad_s: float,
    yaw_rate_rad_s: float,
) -> Vector3:
    """Body angular rates (p, q, r) in rad/s from ZYX Euler angle rates.

    Inverse of the Euler-rate transformation T(Theta) (Fossen 2021, ch. 2):
    p = roll' - yaw' sin(pitch), q = pitch' cos(roll) + yaw' cos(pitch) sin(roll),
    r = -pitch' sin(roll) + yaw' cos(pitch) cos(roll).
    """
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    return (
        roll_rate_rad_s - yaw_rate_rad_s * sp,
        pitch_rate_rad_s * cr + yaw_rate_rad_s * cp * sr,
        -pitch_rate_rad_s * sr + yaw_rate_rad_s * cp * cr,
    )
