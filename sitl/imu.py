"""The GY-80 board's inertial sensors and barometer: accelerometer, gyro, pressure.

Models (research §2.1, datasheet-level figures):
- gyro (L3G4200D): w_m = w + b_0 + b_rw(t) + n, white noise sigma = density x sqrt(bandwidth),
  bias random walk b_rw(t + dt) = b_rw(t) + sigma_rw sqrt(dt) w;
- accelerometer (ADXL345): f_m = f + b_a + n, f the specific force in body axes;
- barometer (BMP085): the static pressure (ISA at the altitude) plus white noise.
The magnetometer lives in sitl.magnetometer.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

from sitl.frames import Vector3
from sitl.constants import GRAVITY_M_S2


@dataclass(frozen=True)
class ImuParams:
    """Bias and noise settings (SI)."""

    gyro_bias_rad_s: Vector3 = (0.0, 0.0, 0.0)
    """b_0: turn-on bias left after start-up averaging (research: about 0.5 deg/s)."""
    gyro_noise_density_rad_s_per_rt_hz: float = math.radians(0.03)
    """L3G4200D rate noise density 0.03 deg/s/sqrt(Hz) [mem]."""
    gyro_bandwidth_hz: float = 50.0
    """Noise bandwidth at 100 Hz output: sigma = 0.21 deg/s per sample."""
    gyro_bias_walk_rad_s_per_rt_s: float = math.radians(0.02)
    """Bias random walk, research 0.01-0.05 deg/s/sqrt(s)."""
    accel_bias_m_s2: Vector3 = (0.0, 0.0, 0.0)
    """b_a: zero after a six-position calibration (uncalibrated ADXL345: about 40 mg)."""
    accel_noise_m_s2: float = 0.004 * GRAVITY_M_S2
    """ADXL345 at 100 Hz: about 4 mg rms."""
    pressure_noise_pa: float = 5.0
    """BMP085 standard mode: about 0.05 hPa rms [mem]."""
    temperature_c: float = 25.0
    """Board temperature inside the hull, held constant."""

    @property
    def gyro_noise_rad_s(self) -> float:
        """White gyro noise per sample (rad/s)."""
        return self.gyro_noise_density_rad_s_per_rt_hz * math.sqrt(self.gyro_bandwidth_hz)


def isa_pressure_pa(altitude_m: float) -> float:
    """ICAO standard atmosphere static pressure (Pa) in the troposphere."""
    return 101325.0 * (1.0 - 2.25577e-5 * altitude_m) ** 5.25588


class InertialSensors:
    """Accelerometer, gyro and barometer with their noise and the gyro's wandering bias."""

    NOISE_DRAWS = 10
    """Standard normal draws consumed per sample: 3 walk, 3 gyro, 3 accel, 1 pressure."""

    def __init__(self, params: ImuParams, dt_s: float) -> None:
        self._params = params
        self._walk_sigma = params.gyro_bias_walk_rad_s_per_rt_s * math.sqrt(dt_s)
        self._gyro_sigma = params.gyro_noise_rad_s
        self._bias_x, self._bias_y, self._bias_z = params.gyro_bias_rad_s

    @property
    def gyro_bias_rad_s(self) -> Vector3:
        """Present total gyro bias (turn-on plus random walk), rad/s."""
        return (self._bias_x, self._bias_y, self._bias_z)

    def sample(
        self, specific_force_m_s2: Vector3, body_rates_rad_s: Vector3, static_pressure_pa: float, noise: list[float]
    ) -> tuple[Vector3, Vector3, float]:
        """(accelerometer m/s^2, gyro rad/s, pressure Pa) for the true values given.

        static_pressure_pa is the true pressure at the board (isa_pressure_pa of its altitude);
        noise holds NOISE_DRAWS standard normals; the bias walks one step first.
        """
        params = self._params
        walk, gyro_sigma, accel_sigma = self._walk_sigma, self._gyro_sigma, params.accel_noise_m_s2
        self._bias_x += walk * noise[0]
        self._bias_y += walk * noise[1]
        self._bias_z += walk * noise[2]
        p, q, r = body_rates_rad_s
        fx, fy, fz = specific_force_m_s2
        bx, by, bz = params.accel_bias_m_s2
        gyro = (
            p + self._bias_x + gyro_sigma * noise[3],
            q + self._bias_y + gyro_sigma * noise[4],
            r + self._bias_z + gyro_sigma * noise[5],
        )
        accel = (fx + bx + accel_sigma * noise[6], fy + by + accel_sigma * noise[7], fz + bz + accel_sigma * noise[8])
        pressure_pa = static_pressure_pa + params.pressure_noise_pa * noise[9]
        return accel, gyro, pressure_pa


class ImuReading(NamedTuple):
    """One sample of the GY-80 board, as HIL_SENSOR carries it (SI units)."""

    time_s: float
    accel_m_s2: Vector3
    """Specific force in body FRD axes; level and at rest about (0, 0, -9.81)."""
    gyro_rad_s: Vector3
    """Body rates (p, q, r) with bias and noise."""
    mag_t: Vector3
    """Magnetic field in body FRD axes, tesla."""
    pressure_pa: float
    temperature_c: float
