"""The vehicle's state estimate: what every estimator offers, and the compass-and-GPS one.

``StateEstimator`` is the interface EST_TYPE chooses behind (``mavboat.algorithms``).
``CompassGpsEstimator`` is the thin edge between sensor samples and the pure maths in
``estimators``: it applies the compass calibration parameters, finds the declination
(World Magnetic Model unless COMPASS_AUTODEC is off, or the thesis' fixed value) and
assembles a NavState with the latest GPS fix as the position.
"""

from __future__ import annotations

import math
from datetime import datetime, timezone
from dataclasses import dataclass
from typing import Protocol

from estimators.declination import decimal_year, geomagnetic_field
from estimators.base import AttitudeEstimate
from estimators.seed_attitude import SeedAttitudeConfig, SeedAttitudeEstimator
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import BatteryState, GpsFix, ImuSample, NavState

MILLIGAUSS_TO_TESLA = 1e-7

PARAMS = (
    ParamSpec("COMPASS_OFS_X", ParamType.REAL32, 0.0, -1000.0, 1000.0, "mGauss", "Compass hard-iron offset, X (added to the raw field)"),
    ParamSpec("COMPASS_OFS_Y", ParamType.REAL32, 0.0, -1000.0, 1000.0, "mGauss", "Compass hard-iron offset, Y (added to the raw field)"),
    ParamSpec("COMPASS_OFS_Z", ParamType.REAL32, 0.0, -1000.0, 1000.0, "mGauss", "Compass hard-iron offset, Z (added to the raw field)"),
    ParamSpec("COMPASS_AUTODEC", ParamType.INT8, 1, 0, 1, "", "1: declination from the World Magnetic Model; 0: use COMPASS_DEC"),
    ParamSpec("COMPASS_DEC", ParamType.REAL32, 0.0, -3.142, 3.142, "rad", "Magnetic declination used when COMPASS_AUTODEC is 0"),
    ParamSpec("GPS_TIMEOUT", ParamType.REAL32, 1.0, 0.2, 10.0, "s", "GPS silence after which the position is no longer trusted"),
)

_NOMINAL_IMU_DT_S = 0.01
_MAX_IMU_DT_S = 0.2


def nav_state_of(now_s: float, lat_deg: float, lon_deg: float, alt_m: float,
                 vel_ned_m_s: tuple[float, float, float], attitude: AttitudeEstimate, position_ok: bool) -> NavState:
    """A NavState from a position and velocity and an attitude estimate (rates with the bias removed)."""
    return NavState(
        time_s=now_s, lat_deg=lat_deg, lon_deg=lon_deg, alt_m=alt_m, vel_ned_m_s=vel_ned_m_s,
        roll_rad=attitude.roll_rad, pitch_rad=attitude.pitch_rad, yaw_rad=attitude.yaw_rad,
        rates_rad_s=(attitude.roll_rate_rad_s, attitude.pitch_rate_rad_s, attitude.yaw_rate_rad_s),
        attitude_ok=attitude.healthy, position_ok=position_ok,
    )


def imu_step_s(previous_s: float | None, time_s: float) -> float:
    """Seconds since the previous IMU sample, in whole microseconds as the sensor stamps them (the
    same step gives the same dt bit for bit, which lets a filter reuse its matrices); the nominal
    10 ms for the first sample, a repeated or backward stamp, or a gap over 0.2 s."""
    if previous_s is None:
        return _NOMINAL_IMU_DT_S
    dt = round((time_s - previous_s) * 1e6) * 1e-6
    return dt if 0.0 < dt <= _MAX_IMU_DT_S else _NOMINAL_IMU_DT_S


SEED_DECLINATION_RAD = math.radians(2.0)
"""The thesis' fixed declination (Italy), used whatever the place."""


@dataclass(frozen=True)
class EstimatorStatus:
    """The estimator's health and uncertainty, as EKF_STATUS_REPORT carries them (SI units)."""

    attitude_ok: bool
    velocity_ok: bool
    position_ok: bool
    gps_glitching: bool
    """The latest GPS positions are refused by the innovation gate."""
    velocity_variance_m2_s2: float
    position_variance_m2: float
    """Horizontal position variance per axis, m^2 (NaN before a fix)."""
    heading_variance_rad2: float


class StateEstimator(Protocol):
    """An estimator of where the boat is and where it points, fed sample by sample."""

    @property
    def attitude(self) -> AttitudeEstimate | None:
        """The latest attitude estimate (None before the first IMU sample)."""
        ...

    @property
    def declination_rad(self) -> float:
        """The magnetic declination in use, rad (east positive)."""
        ...

    def on_imu(self, sample: ImuSample) -> None:
        """Advance the estimate by one IMU sample."""
        ...

    def on_gps(self, fix: GpsFix) -> None:
        """Take one GPS fix."""
        ...

    def on_battery(self, battery: BatteryState) -> None:
        """Take one battery reading (its current bends the compass)."""
        ...

    def take_notices(self) -> list[str]:
        """Messages for the ground station since the last call (a GPS glitch refused...)."""
        ...

    def status(self, now_s: float) -> EstimatorStatus:
        """Health flags and variances now."""
        ...

    def position_ok(self, now_s: float) -> bool:
        """True while the position can be trusted."""
        ...

    def nav_state(self, now_s: float) -> NavState | None:
        """The combined estimate at ``now_s``, or None before the first IMU sample."""
        ...


class CompassGpsEstimator:
    """Feeds IMU samples to an attitude filter and pairs the result with the latest GPS fix.

    ``fixed_declination_rad`` replaces the World Magnetic Model and COMPASS_DEC (the
    thesis' variant); None chooses by COMPASS_AUTODEC.
    """

    def __init__(self, params: ParamRegistry, attitude: SeedAttitudeEstimator, date: datetime | None = None,
                 fixed_declination_rad: float | None = None) -> None:
        self._params = params
        self._attitude = attitude
        self._fixed_declination_rad = fixed_declination_rad
        self._year = decimal_year(date or datetime.now(timezone.utc))
        self._last_imu_time_s: float | None = None
        self._estimate = None
        self._gps: GpsFix | None = None
        self._wmm_declination_rad: float | None = None
        self._mag_offset_t = (0.0, 0.0, 0.0)
        self._declination_in_use_rad = 0.0
        params.on_change(self._on_param)
        self._load_offsets()
        self._choose_declination()

    @property
    def attitude(self):
        """The latest attitude estimate (None before the first IMU sample)."""
        return self._estimate

    @property
    def declination_rad(self) -> float:
        """Declination in use: WMM at the first fix, COMPASS_DEC when overridden, 0 until known."""
        return self._declination_in_use_rad

    def _choose_declination(self) -> None:
        if self._fixed_declination_rad is not None:
            self._declination_in_use_rad = self._fixed_declination_rad
        elif not self._params["COMPASS_AUTODEC"]:
            self._declination_in_use_rad = float(self._params["COMPASS_DEC"])
        else:
            self._declination_in_use_rad = self._wmm_declination_rad or 0.0

    def on_imu(self, sample: ImuSample) -> None:
        """Advance the attitude estimate by one IMU sample."""
        dt = imu_step_s(self._last_imu_time_s, sample.time_s)
        self._last_imu_time_s = sample.time_s
        offset = self._mag_offset_t
        mag_x, mag_y, mag_z = sample.mag_t
        mag = (mag_x + offset[0], mag_y + offset[1], mag_z + offset[2])
        self._estimate = self._attitude.update(sample.accel_m_s2, sample.gyro_rad_s, mag, dt,
                                               self._declination_in_use_rad)

    def on_gps(self, fix: GpsFix) -> None:
        """Keep the latest fix; its velocity corrects the accelerometer in turns; the first good
        one fixes the declination and the field strength the compass gate expects."""
        self._gps = fix
        self._attitude.set_ground_velocity(fix.vel_ned_m_s[:2] if fix.has_fix else None)
        if fix.has_fix and self._wmm_declination_rad is None:
            field = geomagnetic_field(fix.lat_deg, fix.lon_deg, fix.alt_m, self._year)
            self._wmm_declination_rad = field.declination_rad
            self._attitude.expect_field(field.total_t)
            self._choose_declination()

    def on_battery(self, battery: BatteryState) -> None:
        """Ignored: the thesis' filters have no motor compensation."""

    def take_notices(self) -> list[str]:
        """Nothing to announce: the latest fix is taken as it comes."""
        return []

    def status(self, now_s: float) -> EstimatorStatus:
        """The attitude filter's health and heading variance; the receiver's own accuracy for position."""
        est = self._estimate
        gps = self._gps
        position_ok = self.position_ok(now_s)
        position_variance = gps.eph_m ** 2 / 2.0 if gps is not None and gps.has_fix else math.nan
        return EstimatorStatus(
            attitude_ok=est is not None and bool(est.healthy), velocity_ok=position_ok, position_ok=position_ok,
            gps_glitching=False, velocity_variance_m2_s2=math.nan, position_variance_m2=position_variance,
            heading_variance_rad2=est.angle_variances_rad2[2] if est is not None else math.nan)

    def position_ok(self, now_s: float) -> bool:
        """A 3D fix no older than GPS_TIMEOUT."""
        return self._gps is not None and self._gps.has_fix and now_s - self._gps.time_s <= self._params["GPS_TIMEOUT"]

    def nav_state(self, now_s: float) -> NavState | None:
        """The combined estimate, or None before the first IMU sample."""
        est = self._estimate
        if est is None:
            return None
        gps = self._gps
        position_ok = self.position_ok(now_s)
        if gps is not None:
            lat, lon, alt, vel = gps.lat_deg, gps.lon_deg, gps.alt_m, gps.vel_ned_m_s
        else:
            lat = lon = alt = math.nan
            vel = (0.0, 0.0, 0.0)
        return nav_state_of(now_s, lat, lon, alt, vel, est, position_ok)

    def _load_offsets(self) -> None:
        self._mag_offset_t = tuple(self._params[f"COMPASS_OFS_{axis}"] * MILLIGAUSS_TO_TESLA for axis in "XYZ")

    def _on_param(self, name: str, value: float) -> None:
        if name.startswith("COMPASS_OFS_"):
            self._load_offsets()
        elif name in ("COMPASS_AUTODEC", "COMPASS_DEC"):
            self._choose_declination()


def seed_estimator(params: ParamRegistry, date: datetime | None = None) -> CompassGpsEstimator:
    """EST_TYPE 1: the thesis' estimation: its three filters and constants, its tilt projection
    (cross terms dropped), the accelerometer taken as gravity alone in turns, its hard-iron-only
    calibration (COMPASS_OFS_*) and its fixed +2 deg declination wherever the boat is.

    Its two-sphere compass gate keeps the thesis' proportions but is centred on the local field
    strength (the thesis set it for Italy's 47 uT: taken literally it rejects the Earth's field
    in Sydney, the Andes or Alaska, and the boat could never arm there)."""
    attitude = SeedAttitudeEstimator(SeedAttitudeConfig(tilt_compensation="seed", centripetal_correction=False))
    return CompassGpsEstimator(params, attitude, date, fixed_declination_rad=SEED_DECLINATION_RAD)
