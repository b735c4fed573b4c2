"""EST_TYPE 0: mavboat's estimator, the thin edge around the gyro-aided AHRS and the position filter.

Per IMU sample: the compass corrected as ArduPilot's AP_Compass does (COMPASS_OFS_*, the
soft-iron COMPASS_DIA_* / COMPASS_ODI_*, the motor's field per ampere COMPASS_MOT_* when
COMPASS_MOTCT = 2, with the battery current), the attitude filter advanced, and the IMU's
horizontal acceleration handed to the position filter. Per GPS fix: the first one fixes the
local frame, the World Magnetic Model's declination and the field the compass gate expects;
every one is fused at its own time (GPS_DELAY_MS before it arrived) with glitch gates
(EK3_POS_I_GATE, EK3_VEL_I_GATE). On straight runs the fixes tell the water's current
(``estimators.water_current``); the course through the water (the velocity over ground less
the current) then corrects the heading above EST_COG_SPEED when it agrees with it, and the
turn's centripetal acceleration is taken from the velocity through the water.
"""

from __future__ import annotations

import math
from collections import deque
from datetime import datetime, timezone

from estimators.base import AttitudeEstimate
from estimators.compass_correction import CompassCorrection
from estimators.declination import decimal_year, geomagnetic_field
from estimators.gyro_attitude import FieldGate, GyroAttitudeFilter, velocity_slope
from estimators.water_current import WaterCurrentEstimator
from estimators.position_velocity import (
    PositionVelocityEstimate,
    PositionVelocityFilter,
    PositionVelocityTuning,
    horizontal_acceleration_ne,
)
from mavboat.estimation import MILLIGAUSS_TO_TESLA, EstimatorStatus, imu_step_s, nav_state_of
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import BatteryState, GpsFix, ImuSample, NavState
from mission.geodesy import LocalFrame

MOTCT_CURRENT = 2

PARAMS = (
    *(ParamSpec(f"COMPASS_DIA_{axis}", ParamType.REAL32, 1.0, 0.8, 1.2, "",
                f"Compass soft-iron diagonal, {axis}") for axis in "XYZ"),
    ParamSpec("COMPASS_ODI_X", ParamType.REAL32, 0.0, -0.2, 0.2, "", "Compass soft-iron off-diagonal, XY"),
    ParamSpec("COMPASS_ODI_Y", ParamType.REAL32, 0.0, -0.2, 0.2, "", "Compass soft-iron off-diagonal, XZ"),
    ParamSpec("COMPASS_ODI_Z", ParamType.REAL32, 0.0, -0.2, 0.2, "", "Compass soft-iron off-diagonal, YZ"),
    *(ParamSpec(f"COMPASS_MOT_{axis}", ParamType.REAL32, 0.0, -1000.0, 1000.0, "mGauss/A",
                f"Motor interference compensation, {axis} (added per ampere of battery current)") for axis in "XYZ"),
    ParamSpec("COMPASS_MOTCT", ParamType.INT8, 0, 0, 2, "",
              "Motor interference compensation: 0 off, 2 by battery current (1, by throttle, is not offered: off)"),
    ParamSpec("GPS_DELAY_MS", ParamType.INT16, 150, 0, 250, "ms", "Age of a GPS fix when it arrives"),
    ParamSpec("EK3_POS_I_GATE", ParamType.INT16, 500, 100, 1000, "%",
              "GPS position innovation gate, in hundredths of a standard deviation"),
    ParamSpec("EK3_VEL_I_GATE", ParamType.INT16, 500, 100, 1000, "%",
              "GPS velocity innovation gate, in hundredths of a standard deviation"),
    ParamSpec("EST_GLITCH_S", ParamType.REAL32, 15.0, 1.0, 120.0, "s",
              "GPS positions refused this long reset the position to the GPS"),
    ParamSpec("EST_COG_SPEED", ParamType.REAL32, 1.0, 0.0, 10.0, "m/s",
              "Ground speed above which the course over ground on straight runs corrects the heading; 0 = never"),
)

_VELOCITY_SIGMA_M_S = 0.2
"""Doppler velocity noise assumed per axis (the receiver does not report it)."""
_MIN_POSITION_SIGMA_M = 0.05
_STRAIGHT_RATE_RAD_S = math.radians(2.0)
_STRAIGHT_FOR_S = 3.0
_COURSE_GATE_RAD = math.radians(4.0)
_CURRENT_MIN_SPEED_M_S = 0.5
"""Slower, the bow and the way through the water part (leeway, a turn): no current estimate."""
_POSITION_OK_VARIANCE_M2 = 15.0 ** 2
_ACCEL_WINDOW_FIXES = 5
"""GPS velocities over which the acceleration is fitted (0.4 s at 10 Hz: longer lags, shorter is noisier)."""


class FusedEstimator:
    """The gyro-aided attitude filter, the compass corrections and the position/velocity filter."""

    def __init__(self, params: ParamRegistry, date: datetime | None = None) -> None:
        self._params = params
        self._year = decimal_year(date or datetime.now(timezone.utc))
        self._attitude_filter = GyroAttitudeFilter()
        self._water_current = WaterCurrentEstimator()
        self._position_filter = PositionVelocityFilter(self._position_tuning())
        self._estimate: AttitudeEstimate | None = None
        self._last_imu_time_s: float | None = None
        self._current_a = 0.0
        self._gps: GpsFix | None = None
        self._frame: LocalFrame | None = None
        self._wmm_declination_rad: float | None = None
        self._declination_in_use_rad = 0.0
        self._straight_since_s: float | None = None
        self._notices: list[str] = []
        self._recent_velocities: deque[tuple[float, tuple[float, float]]] = deque(maxlen=_ACCEL_WINDOW_FIXES)
        self._gps_accel_ne = (0.0, 0.0)
        self._gps_accel_time_s = 0.0
        """When the fitted GPS acceleration was true: the middle of its window, in data time."""
        self._glitching = False
        self._correction = CompassCorrection()
        params.on_change(self._on_param)
        self._load_correction()
        self._choose_declination()

    # ------------------------------------------------------------------ what it offers
    @property
    def attitude(self) -> AttitudeEstimate | None:
        """The latest attitude estimate (None before the first IMU sample)."""
        return self._estimate

    @property
    def declination_rad(self) -> float:
        """Declination in use: WMM at the first fix, COMPASS_DEC when overridden, 0 until known."""
        return self._declination_in_use_rad

    def on_imu(self, sample: ImuSample) -> None:
        """Correct the compass, advance the attitude, hand the acceleration to the position filter."""
        dt = imu_step_s(self._last_imu_time_s, sample.time_s)
        self._last_imu_time_s = sample.time_s
        mag = self._correction.apply(sample.mag_t, self._current_a)
        position = self._position_filter
        if position.initialised:
            # through an outage the dead-reckoned velocity still takes a turn out of the accelerometer
            accel_age_s = sample.time_s - self._gps_accel_time_s
            self._attitude_filter.set_ground_motion(self._through_water(position.velocity_ne_m_s),
                                                    self._gps_accel_ne, accel_age_s)
        else:
            self._attitude_filter.set_ground_motion(None)
        est = self._estimate = self._attitude_filter.update(sample.accel_m_s2, sample.gyro_rad_s, mag, dt,
                                                            self._declination_in_use_rad)
        if abs(est.yaw_rate_rad_s) > _STRAIGHT_RATE_RAD_S:
            self._straight_since_s = None
        elif self._straight_since_s is None:
            self._straight_since_s = sample.time_s
        if est.healthy:
            accel = horizontal_acceleration_ne(sample.accel_m_s2, est.roll_rad, est.pitch_rad, est.yaw_rad)
            position.predict(sample.time_s, dt, accel)

    def on_gps(self, fix: GpsFix) -> None:
        """Fuse one fix (the first one places the frame and the magnetic model)."""
        self._gps = fix
        if not fix.has_fix:
            self._recent_velocities.clear()
            self._gps_accel_ne = (0.0, 0.0)
            return
        recent = self._recent_velocities
        recent.append((fix.time_s, (fix.vel_ned_m_s[0], fix.vel_ned_m_s[1])))
        times = [t for t, _ in recent]
        self._gps_accel_ne = velocity_slope(times, [v for _, v in recent])
        self._gps_accel_time_s = 0.5 * (times[0] + times[-1]) - self._params["GPS_DELAY_MS"] * 1e-3
        if self._frame is None:
            self._frame = LocalFrame(fix.lat_deg, fix.lon_deg)
        if self._wmm_declination_rad is None:
            field = geomagnetic_field(fix.lat_deg, fix.lon_deg, fix.alt_m, self._year)
            self._wmm_declination_rad = field.declination_rad
            self._attitude_filter.expect_field(FieldGate(field.total_t, field.inclination_rad))
            self._choose_declination()
        north, east = self._frame.to_ne(fix.lat_deg, fix.lon_deg)
        sigma = max(_MIN_POSITION_SIGMA_M, fix.eph_m / math.sqrt(2.0)) if math.isfinite(fix.eph_m) else 2.0
        data_time_s = fix.time_s - self._params["GPS_DELAY_MS"] * 1e-3
        result = self._position_filter.fuse(data_time_s, (north, east), fix.vel_ned_m_s[:2], sigma,
                                            _VELOCITY_SIGMA_M_S)
        if not result.position_accepted and not self._glitching:
            self._glitching = True
            self._notices.append("GPS glitch: position refused")
        elif result.position_accepted and self._glitching:
            self._glitching = False
            self._notices.append("GPS glitch cleared")
        if result.position_reset:
            self._glitching = False
            self._notices.append("GPS position reset after a lasting jump")
        if result.velocity_accepted and self._straight_for(fix.time_s) and fix.ground_speed_m_s >= _CURRENT_MIN_SPEED_M_S:
            heading = self._attitude_filter.heading_rad
            if heading is not None:
                self._water_current.add(fix.time_s, fix.vel_ned_m_s[:2], heading)
            self._fuse_course(fix)

    def on_battery(self, battery: BatteryState) -> None:
        """The battery current drives the motor interference compensation."""
        if math.isfinite(battery.current_a):
            self._current_a = battery.current_a

    def take_notices(self) -> list[str]:
        """What the estimator has to announce since the last call (a GPS glitch refused or cleared)."""
        notices, self._notices = self._notices, []
        return notices

    def position_ok(self, now_s: float) -> bool:
        """A 3D fix no older than GPS_TIMEOUT and a position variance within bounds."""
        gps = self._gps
        if gps is None or not gps.has_fix or now_s - gps.time_s > self._params["GPS_TIMEOUT"]:
            return False
        estimate = self._position_filter.estimate(now_s)
        return estimate is not None and estimate.position_variance_m2 <= _POSITION_OK_VARIANCE_M2

    def nav_state(self, now_s: float) -> NavState | None:
        """The combined estimate, or None before the first IMU sample."""
        est = self._estimate
        if est is None:
            return None
        position = self._position_filter.estimate(now_s)
        if position is not None and self._frame is not None:
            point = self._frame.to_latlon(position.north_m, position.east_m)
            lat, lon = point.lat_deg, point.lon_deg
            gps = self._gps
            has_fix = gps is not None and gps.has_fix
            alt = gps.alt_m if has_fix else math.nan
            vel = (position.v_north_m_s, position.v_east_m_s, gps.vel_ned_m_s[2] if has_fix else 0.0)
        else:
            lat = lon = alt = math.nan
            vel = (0.0, 0.0, 0.0)
        return nav_state_of(now_s, lat, lon, alt, vel, est, self.position_ok(now_s))

    def status(self, now_s: float) -> EstimatorStatus:
        """Health and variances for EKF_STATUS_REPORT."""
        est = self._estimate
        position: PositionVelocityEstimate | None = self._position_filter.estimate(now_s)
        position_ok = self.position_ok(now_s)
        return EstimatorStatus(
            attitude_ok=est is not None and est.healthy,
            velocity_ok=position is not None and position_ok,
            position_ok=position_ok,
            gps_glitching=self._glitching,
            velocity_variance_m2_s2=position.velocity_variance_m2_s2 if position else math.nan,
            position_variance_m2=position.position_variance_m2 if position else math.nan,
            heading_variance_rad2=est.angle_variances_rad2[2] if est else math.nan,
        )

    # ------------------------------------------------------------------ inside
    def _straight_for(self, time_s: float) -> bool:
        """The boat has not turned for _STRAIGHT_FOR_S."""
        return self._straight_since_s is not None and time_s - self._straight_since_s >= _STRAIGHT_FOR_S

    def _through_water(self, velocity_ne_m_s: tuple[float, float]) -> tuple[float, float]:
        """A velocity over ground less the current, once the current is known."""
        current = self._water_current.current_ne_m_s
        if current is None:
            return velocity_ne_m_s
        return velocity_ne_m_s[0] - current[0], velocity_ne_m_s[1] - current[1]

    def _fuse_course(self, fix: GpsFix) -> None:
        """The course through the water (over ground until the current is known) as the heading,
        above EST_COG_SPEED and when it agrees with the heading to _COURSE_GATE_RAD."""
        threshold = self._params["EST_COG_SPEED"]
        if threshold <= 0.0 or fix.ground_speed_m_s < threshold:
            return
        heading = self._attitude_filter.heading_rad
        north, east = self._through_water(fix.vel_ned_m_s[:2])
        course = math.atan2(east, north)
        if heading is None or abs(math.remainder(course - heading, 2.0 * math.pi)) > _COURSE_GATE_RAD:
            return
        self._attitude_filter.fuse_course(course)

    def _position_tuning(self) -> PositionVelocityTuning:
        p = self._params
        return PositionVelocityTuning(position_gate_sigmas=p["EK3_POS_I_GATE"] / 100.0,
                                      velocity_gate_sigmas=p["EK3_VEL_I_GATE"] / 100.0,
                                      glitch_reset_s=float(p["EST_GLITCH_S"]))

    def _load_correction(self) -> None:
        p = self._params
        motor = (0.0, 0.0, 0.0)
        if int(p["COMPASS_MOTCT"]) == MOTCT_CURRENT:
            motor = tuple(p[f"COMPASS_MOT_{axis}"] * MILLIGAUSS_TO_TESLA for axis in "XYZ")
        self._correction = CompassCorrection(
            offsets_t=tuple(p[f"COMPASS_OFS_{axis}"] * MILLIGAUSS_TO_TESLA for axis in "XYZ"),
            diagonal=tuple(float(p[f"COMPASS_DIA_{axis}"]) for axis in "XYZ"),
            off_diagonal=tuple(float(p[f"COMPASS_ODI_{axis}"]) for axis in "XYZ"),
            motor_t_per_a=motor,
        )

    def _choose_declination(self) -> None:
        if not self._params["COMPASS_AUTODEC"]:
            self._declination_in_use_rad = float(self._params["COMPASS_DEC"])
        else:
            self._declination_in_use_rad = self._wmm_declination_rad or 0.0

    def _on_param(self, name: str, value: float) -> None:
        if name.startswith("COMPASS_") and name not in ("COMPASS_AUTODEC", "COMPASS_DEC"):
            self._load_correction()
        elif name in ("COMPASS_AUTODEC", "COMPASS_DEC"):
            self._choose_declination()
        elif name in ("EK3_POS_I_GATE", "EK3_VEL_I_GATE", "EST_GLITCH_S"):
            self._position_filter = PositionVelocityFilter(self._position_tuning())
