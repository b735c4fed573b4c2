"""Roll and pitch from gravity, and the tilt-compensated magnetic heading.

Conventions: body frame FRD (x forward, y right, z down), world NED, attitude as
ZYX Euler angles R_nb = Rz(yaw) Ry(pitch) Rx(roll); roll > 0 starboard side down,
pitch > 0 bow up, yaw (heading) 0 = north, clockwise positive. The accelerometer
gives specific force f_b = R_nb^T (a_n - g_n) with g_n = (0, 0, +g), so at rest
f_b = (g sin(pitch), -g sin(roll) cos(pitch), -g cos(roll) cos(pitch)), level
(0, 0, -g).

Tilt compensation derotates the body field into the level (heading-only) frame:
h = Ry(pitch) Rx(roll) m_b = Rz(yaw)^T m_n. With the horizontal Earth field along
magnetic north, h_x = H cos(yaw) and h_y = -H sin(yaw), so yaw = atan2(-h_y, h_x)
(the standard eCompass equations, e.g. NXP application note AN4248).
"""

import math

import numpy as np

from estimators.angles import wrap_angle_rad


def accel_tilt(accel_m_s2: np.ndarray) -> tuple[float, float]:
    """Roll and pitch of the gravity direction in a specific-force sample.

    Parameters
    ----------
    accel_m_s2 : ndarray, shape (3,)
        Specific force in body FRD, m/s^2 (level at rest reads (0, 0, -9.81)).

    Returns
    -------
    roll_rad, pitch_rad : float
        As ``accel_tilt_xyz``.
    """
    return accel_tilt_xyz(float(accel_m_s2[0]), float(accel_m_s2[1]), float(accel_m_s2[2]))


def accel_tilt_xyz(f_x: float, f_y: float, f_z: float) -> tuple[float, float]:
    """Roll and pitch of the gravity direction from the three specific-force components.

    Parameters
    ----------
    f_x, f_y, f_z : float
        Specific force along body FRD x, y, z, m/s^2.

    Returns
    -------
    roll_rad, pitch_rad : float
        roll = atan2(-f_y, -f_z) in (-pi, pi], pitch = atan2(f_x, hypot(f_y, f_z))
        in [-pi/2, pi/2]. Exact for a vehicle at rest or in uniform motion; any
        other acceleration (turns, surge, waves) tilts the apparent vertical.
    """
    return math.atan2(-f_y, -f_z), math.atan2(f_x, math.hypot(f_y, f_z))


def tilt_compensated_heading(mag_body: np.ndarray, roll_rad: float, pitch_rad: float) -> float:
    """Magnetic heading of the bow from a body-frame field and the exact tilt rotation.

    Parameters
    ----------
    mag_body : ndarray, shape (3,)
        Calibrated magnetic field in body FRD, any unit (tesla in this project).
    roll_rad, pitch_rad : float
        Attitude, rad (ZYX Euler, see the module conventions).

    Returns
    -------
    float
        As ``tilt_compensated_heading_xyz``.
    """
    return tilt_compensated_heading_xyz(
        float(mag_body[0]), float(mag_body[1]), float(mag_body[2]), roll_rad, pitch_rad
    )


def tilt_compensated_heading_xyz(
    m_x: float, m_y: float, m_z: float, roll_rad: float, pitch_rad: float
) -> float:
    """Magnetic heading from the three body-field components and the exact tilt rotation.

    Parameters
    ----------
    m_x, m_y, m_z : float
        Calibrated magnetic field along body FRD x, y, z, any unit.
    roll_rad, pitch_rad : float
        Attitude, rad (ZYX Euler, see the module conventions).

    Returns
    -------
    float
        Heading from magnetic north, clockwise positive, rad in (-pi, pi]:
        atan2(-h_y, h_x) with h = Ry(pitch) Rx(roll) m_b, i.e.
        h_x = cos(p) m_x + sin(p) sin(r) m_y + sin(p) cos(r) m_z,
        h_y = cos(r) m_y - sin(r) m_z.
    """
    sin_roll, cos_roll = math.sin(roll_rad), math.cos(roll_rad)
    sin_pitch, cos_pitch = math.sin(pitch_rad), math.cos(pitch_rad)
    level_y = cos_roll * m_y - sin_roll * m_z
    level_x = cos_pitch * m_x + sin_pitch * (sin_roll * m_y + cos_roll * m_z)
    return wrap_angle_rad(math.atan2(-level_y, level_x))


def tilt_compensated_heading_seed(mag_body: np.ndarray, roll_rad: float, pitch_rad: float) -> float:
    """The seed's tilt compensation, with its fault: kept only as the measured baseline.

    Parameters
    ----------
    mag_body : ndarray, shape (3,)
        Calibrated magnetic field in body FRD, any unit.
    roll_rad, pitch_rad : float
        Attitude, rad.

    Returns
    -------
    float
        As ``tilt_compensated_heading_seed_xyz``.
    """
    return tilt_compensated_heading_seed_xyz(
        float(mag_body[0]), float(mag_body[1]), float(mag_body[2]), roll_rad, pitch_rad
    )


def tilt_compensated_heading_seed_xyz(
    m_x: float, m_y: float, m_z: float, roll_rad: float, pitch_rad: float
) -> float:
    """The seed's tilt compensation from the three body-field components.

    The thesis code projects each axis with one rotation only
    (``CYYY = YYY cos_roll - ZZZ sin_roll``, ``CXXX = XXX cos_pitch - ZZZ sin_pitch``):
    h_x loses the roll terms of the exact product, sin(p) sin(r) m_y and the
    cos(r) factor on sin(p) m_z. It is exact when roll or pitch is zero and wrong
    when both are not, by an error that grows with heel at a given trim.
    Written here in this project's FRD signs (the seed's sensor axes differed).

    Parameters
    ----------
    m_x, m_y, m_z : float
        Calibrated magnetic field along body FRD x, y, z, any unit.
    roll_rad, pitch_rad : float
        Attitude, rad.

    Returns
    -------
    float
        The seed's magnetic heading, rad in (-pi, pi].
    """
    level_y = math.cos(roll_rad) * m_y - math.sin(roll_rad) * m_z
    level_x = math.cos(pitch_rad) * m_x + math.sin(pitch_rad) * m_z
    return wrap_angle_rad(math.atan2(-level_y, level_x))
