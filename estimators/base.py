"""What every attitude estimator takes and gives, so one can replace another by a parameter."""

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np


class AttitudeEstimate(NamedTuple):
    """Attitude, body rates and health after one estimator update.

    Angles are ZYX Euler angles of body FRD against NED; body rates are about the
    FRD axes. An immutable typed record built once per IMU sample: a NamedTuple is
    built in C, a third of a frozen dataclass's cost. Do not compare two with ``==``:
    they hold arrays.

    Attributes
    ----------
    roll_rad : float
        Roll, starboard side down positive, rad.
    pitch_rad : float
        Pitch, bow up positive, rad.
    yaw_rad : float
        Heading of the bow from true north, clockwise positive, rad in (-pi, pi].
    roll_rate_rad_s, pitch_rate_rad_s, yaw_rate_rad_s : float
        Gyro rates about body x, y, z with the estimated bias removed, rad/s.
    gyro_bias_rad_s : tuple of 3 floats
        Estimated gyro bias about body x, y, z, rad/s.
    angle_variances_rad2 : tuple of 3 floats
        Variances of roll, pitch and yaw, rad^2.
    mag_accepted : bool
        The magnetometer sample of this update passed calibration and gating.
    healthy : bool
        The inputs of this update were valid and every angle is trustworthy
        (initialised, variances finite and within the estimator's bound).
    """

    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    gyro_bias_rad_s: tuple[float, float, float]
    angle_variances_rad2: tuple[float, float, float]
    mag_accepted: bool
    healthy: bool


@runtime_checkable
class AttitudeEstimator(Protocol):
    """An attitude filter fed at the IMU rate with SI body-frame samples."""

    def update(
        self,
        accel_m_s2: np.ndarray,
        gyro_rad_s: np.ndarray,
        mag_t: np.ndarray | None,
        dt_s: float,
        declination_rad: float,
    ) -> AttitudeEstimate:
        """Advance by dt with one IMU sample and return the new estimate.

        Parameters
        ----------
        accel_m_s2 : ndarray, shape (3,)
            Specific force, body FRD, m/s^2 (level at rest (0, 0, -9.81)).
        gyro_rad_s : ndarray, shape (3,)
            Angular rate, body FRD, rad/s.
        mag_t : ndarray, shape (3,), or None
            Raw magnetic field, body FRD, tesla; None when no new sample arrived.
        dt_s : float
            Time since the previous update, s.
        declination_rad : float
            Magnetic declination, east positive, rad (magnetic to true heading).
        """
        ...

    def reset(self) -> None:
        """Forget all state, as at power-up."""
        ...
