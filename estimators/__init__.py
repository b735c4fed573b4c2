"""Pure estimation maths for mavboat: attitude filters, compass, magnetometer, declination.

Imports only numpy, filterpy, pygeomag and the standard library. Inputs are SI,
body frame FRD, world frame NED; angles are radians, heading 0 = north,
clockwise positive, wrapped to (-pi, pi].
"""

from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman, AngleBiasTuning
from estimators.angles import wrap_angle_rad
from estimators.base import AttitudeEstimate, AttitudeEstimator
from estimators.declination import (
    SEED_FIXED_DECLINATION_RAD,
    GeomagneticField,
    GeomagneticModelError,
    WorldMagneticModel,
    decimal_year,
    declination_rad,
    earth_field_ned_t,
)
from estimators.magnetometer import (
    SEED_MAG_GATE,
    TESLA_PER_HMC5883L_COUNT,
    GatedMagnetometer,
    MagCalibration,
    MagCalibrationError,
    MagGate,
    fit_ellipsoid,
)
from estimators.seed_attitude import SeedAttitudeConfig, SeedAttitudeEstimator
from estimators.tilt_compass import (
    accel_tilt,
    accel_tilt_xyz,
    tilt_compensated_heading,
    tilt_compensated_heading_seed,
    tilt_compensated_heading_seed_xyz,
    tilt_compensated_heading_xyz,
)

__all__ = [
    "SEED_FIXED_DECLINATION_RAD",
    "SEED_MAG_GATE",
    "SEED_TUNING",
    "TESLA_PER_HMC5883L_COUNT",
    "AngleBiasKalman",
    "AngleBiasTuning",
    "AttitudeEstimate",
    "AttitudeEstimator",
    "GatedMagnetometer",
    "GeomagneticField",
    "GeomagneticModelError",
    "MagCalibration",
    "MagCalibrationError",
    "MagGate",
    "SeedAttitudeConfig",
    "SeedAttitudeEstimator",
    "WorldMagneticModel",
    "accel_tilt",
    "accel_tilt_xyz",
    "decimal_year",
    "declination_rad",
    "earth_field_ned_t",
    "fit_ellipsoid",
    "tilt_compensated_heading",
    "tilt_compensated_heading_seed",
    "tilt_compensated_heading_seed_xyz",
    "tilt_compensated_heading_xyz",
    "wrap_angle_rad",
]
