"""HMC5883L magnetometer: the local Earth field seen through hard and soft iron.

m = A_si (R_b^n)^T m_ned + b_hi + k_motor I + n (research §2.1; ArduPilot models the motor
term as an offset proportional to current, COMPASS_MOT_X/Y/Z in mG/A with COMPASS_MOTCT = 2).
The Earth field m_ned comes from the World Magnetic Model 2025 (pygeomag) at the start
position, once per run. Units: tesla (1 G = 1e-4 T, 1 mG = 1e-7 T).
"""

from dataclasses import dataclass

from pygeomag import GeoMag

from sitl.frames import Matrix3, Vector3, ned_to_body

_IDENTITY: Matrix3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class MagnetometerParams:
    """Iron, motor and noise settings (SI)."""

    hard_iron_t: Vector3 = (0.0, 0.0, 0.0)
    """b_hi: constant offset; 5-30 uT is usual near a LiPo and ESC (research)."""
    soft_iron: Matrix3 = _IDENTITY
    """A_si: diagonal 0.95-1.05 and off-diagonal +-0.03 are usual (research)."""
    motor_t_per_a: Vector3 = (1.5e-7, -0.5e-7, 2.0e-7)
    """k_motor: field per amp of battery current; about 20 mG at 8 A full throttle."""
    noise_t: float = 2e-7
    """White noise per axis, the HMC5883L's 2 mG resolution."""
    decimal_year: float = 2026.0
    """Epoch for the World Magnetic Model (WMM-2025 is valid 2025.0-2030.0)."""


def earth_field_ned_t(lat_deg: float, lon_deg: float, alt_m: float, decimal_year: float) -> Vector3:
    """Main geomagnetic field (north, east, down) in tesla from WMM-2025."""
    result = GeoMag().calculate(glat=lat_deg, glon=lon_deg, alt=alt_m / 1000.0, time=decimal_year)
    return (result.x * 1e-9, result.y * 1e-9, result.z * 1e-9)


class Magnetometer:
    """Samples the field in body axes with iron, motor field and noise."""

    NOISE_DRAWS = 3
    """Standard normal draws consumed per sample."""

    def __init__(self, params: MagnetometerParams, earth_field_ned: Vector3) -> None:
        self._params = params
        self._earth_field_ned = earth_field_ned

    def sample(self, body_to_ned: Matrix3, battery_current_a: float, noise: list[float]) -> Vector3:
        """Measured field in tesla (body FRD axes) for the attitude and current given."""
        params = self._params
        bx, by, bz = ned_to_body(body_to_ned, self._earth_field_ned)
        (a11, a12, a13), (a21, a22, a23), (a31, a32, a33) = params.soft_iron
        hx, hy, hz = params.hard_iron_t
        kx, ky, kz = params.motor_t_per_a
        sigma = params.noise_t
        current = battery_current_a
        return (
            a11 * bx + a12 * by + a13 * bz + hx + kx * current + sigma * noise[0],
            a21 * bx + a22 * by + a23 * bz + hy + ky * current + sigma * noise[1],
            a31 * bx + a32 * by + a33 * bz + hz + kz * current + sigma * noise[2],
        )
