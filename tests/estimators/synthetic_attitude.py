"""Known-truth attitude and sensor samples for the estimator tests.

Rotations are built as explicit matrix products, independent of the closed forms
in ``estimators.tilt_compass``: R_nb = Rz(yaw) Ry(pitch) Rx(roll) maps body FRD to NED.
"""

import math
from dataclasses import dataclass

import numpy as np

GRAVITY_M_S2 = 9.80665
EARTH_FIELD_T = 47.5e-6
DIP_RAD = math.radians(60.0)


def rotation_x(angle_rad: float) -> np.ndarray:
    """Active rotation about x by angle (right-handed), 3x3."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle_rad: float) -> np.ndarray:
    """Active rotation about y by angle (right-handed), 3x3."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle_rad: float) -> np.ndarray:
    """Active rotation about z by angle (right-handed), 3x3."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def body_to_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """R_nb for ZYX Euler angles."""
    return rotation_z(yaw_rad) @ rotation_y(pitch_rad) @ rotation_x(roll_rad)


def specific_force_body(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """What an accelerometer at rest reads: -R_nb^T g_n, m/s^2."""
    gravity_ned = np.array([0.0, 0.0, GRAVITY_M_S2])
    return -body_to_ned(roll_rad, pitch_rad, yaw_rad).T @ gravity_ned


def earth_field_ned(
    total_t: float = EARTH_FIELD_T, dip_rad: float = DIP_RAD, declination_rad: float = 0.0
) -> np.ndarray:
    """Field vector in NED for a total intensity, dip (down positive) and declination."""
    horizontal = total_t * math.cos(dip_rad)
    return np.array(
        [
            horizontal * math.cos(declination_rad),
            horizontal * math.sin(declination_rad),
            total_t * math.sin(dip_rad),
        ]
    )


def field_body(
    field_ned: np.ndarray, roll_rad: float, pitch_rad: float, yaw_rad: float
) -> np.ndarray:
    """The NED field seen in body FRD: R_nb^T m_n."""
    return body_to_ned(roll_rad, pitch_rad, yaw_rad).T @ field_ned


def body_rates(
    roll_rad: float,
    pitch_rad: float,
    roll_rate: float,
    pitch_rate: float,
    yaw_rate: float,
) -> np.ndarray:
    """Body angular rate (p, q, r) for ZYX Euler angles and their rates, rad/s."""
    sr, cr = math.sin(roll_rad), math.cos(roll_rad)
    sp, cp = math.sin(pitch_rad), math.cos(pitch_rad)
    return np.array(
        [
            roll_rate - yaw_rate * sp,
            pitch_rate * cr + yaw_rate * sr * cp,
            -pitch_rate * sr + yaw_rate * cr * cp,
        ]
    )


def wrapped_difference_rad(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b wrapped to [-pi, pi), elementwise (independent of estimators.angles)."""
    return (np.asarray(a) - np.asarray(b) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class BoatMotion:
    """Truth of a synthetic run sampled at a fixed rate."""

    time_s: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    yaw_rad: np.ndarray
    body_rate_rad_s: np.ndarray  # (N, 3)

    @property
    def dt_s(self) -> float:
        return float(self.time_s[1] - self.time_s[0])


def wave_and_turn_motion(
    duration_s: float,
    rate_hz: float,
    start_yaw_rad: float,
    yaw_rate_profile: "list[tuple[float, float]]",
    roll_amplitude_rad: float = math.radians(4.0),
    roll_frequency_hz: float = 0.7,
    pitch_amplitude_rad: float = math.radians(2.0),
    pitch_frequency_hz: float = 0.9,
) -> BoatMotion:
    """Wave roll and pitch (sines) with turns given as (start time s, yaw rate rad/s) steps."""
    time_s = np.arange(0.0, duration_s, 1.0 / rate_hz)
    roll_w = 2 * math.pi * roll_frequency_hz
    pitch_w = 2 * math.pi * pitch_frequency_hz
    roll = roll_amplitude_rad * np.sin(roll_w * time_s)
    pitch = pitch_amplitude_rad * np.sin(pitch_w * time_s + 0.4)
    roll_rate = roll_amplitude_rad * roll_w * np.cos(roll_w * time_s)
    pitch_rate = pitch_amplitude_rad * pitch_w * np.cos(pitch_w * time_s + 0.4)
    yaw_rate = np.zeros_like(time_s)
    for start_s, rate in yaw_rate_profile:
        yaw_rate[time_s >= start_s] = rate
    dt_s = 1.0 / rate_hz
    unwrapped_yaw = start_yaw_rad + np.concatenate([[0.0], np.cumsum(yaw_rate[:-1]) * dt_s])
    yaw = wrapped_difference_rad(unwrapped_yaw, 0.0)
    rates = np.array(
        [
            body_rates(r, p, rd, pd, yd)
            for r, p, rd, pd, yd in zip(roll, pitch, roll_rate, pitch_rate, yaw_rate, strict=True)
        ]
    )
    return BoatMotion(time_s, roll, pitch, yaw, rates)


@dataclass(frozen=True)
class SensorErrors:
    """Noise and fixed errors of the synthetic IMU (SI units)."""

    gyro_bias_rad_s: np.ndarray
    gyro_noise_rad_s: float
    accel_noise_m_s2: float
    mag_noise_t: float
    mag_hard_iron_t: np.ndarray
    mag_soft_iron: np.ndarray  # distortion A in m = A h + b


def imu_samples(
    motion: BoatMotion,
    field_ned_t: np.ndarray,
    errors: SensorErrors,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Accelerometer, gyro and raw magnetometer samples (N, 3) along a motion (rotation only)."""
    count = motion.time_s.size
    accel = np.empty((count, 3))
    mag = np.empty((count, 3))
    for k in range(count):
        r, p, y = motion.roll_rad[k], motion.pitch_rad[k], motion.yaw_rad[k]
        accel[k] = specific_force_body(r, p, y)
        mag[k] = errors.mag_soft_iron @ field_body(field_ned_t, r, p, y) + errors.mag_hard_iron_t
    accel += rng.normal(0.0, errors.accel_noise_m_s2, (count, 3))
    mag += rng.normal(0.0, errors.mag_noise_t, (count, 3))
    gyro = (
        motion.body_rate_rad_s
        + errors.gyro_bias_rad_s
        + rng.normal(0.0, errors.gyro_noise_rad_s, (count, 3))
    )
    return accel, gyro, mag


def random_orientations(count: int, rng: np.random.Generator) -> np.ndarray:
    """Uniformly random rotation matrices (count, 3, 3), from normalised quaternions."""
    q = rng.normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )
