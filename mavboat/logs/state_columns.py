"""What the state log holds: its columns, and one row read off the vehicle after a control step.

Every group of columns sits beside the function that reads its values, in the same order.
A value that does not exist at that step (no guidance while holding, no battery monitor)
is NaN; integer columns use -1 or 0 instead. Angles in rad (heading 0 = north,
clockwise positive), positions in degrees, speeds in m/s, as everywhere in mavboat.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mavboat.logs.state_log import ColumnSpec
from mavboat.modes.base import ModeNumber

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle

_NAN = math.nan
F8, F4, U1, I2 = "<f8", "<f4", "|u1", "<i2"


def _c(name: str, dtype: str, unit: str, description: str) -> ColumnSpec:
    return ColumnSpec(name, dtype, unit, description)


TIME_COLUMNS = (
    _c("time_s", F8, "s", "vehicle time (simulated time in SITL)"),
    _c("mode", U1, "", "HEARTBEAT custom_mode (Rover numbers: 0 MANUAL, 4 HOLD, 5 LOITER, 10 AUTO, 11 RTL, 15 GUIDED)"),
    _c("armed", U1, "", "1 when armed"),
)

NAV_COLUMNS = (
    _c("est_lat_deg", F8, "deg", "estimated latitude"),
    _c("est_lon_deg", F8, "deg", "estimated longitude"),
    _c("est_vel_north_m_s", F4, "m/s", "estimated velocity over ground, north"),
    _c("est_vel_east_m_s", F4, "m/s", "estimated velocity over ground, east"),
    _c("est_roll_rad", F4, "rad", "estimated roll, starboard down positive"),
    _c("est_pitch_rad", F4, "rad", "estimated pitch, bow up positive"),
    _c("est_yaw_rad", F4, "rad", "estimated true heading, 0 north, clockwise positive"),
    _c("est_roll_rate_rad_s", F4, "rad/s", "body x rate, bias removed"),
    _c("est_pitch_rate_rad_s", F4, "rad/s", "body y rate, bias removed"),
    _c("est_yaw_rate_rad_s", F4, "rad/s", "body z rate, bias removed"),
    _c("est_attitude_ok", U1, "", "1 when the attitude estimate is healthy"),
    _c("est_position_ok", U1, "", "1 when the position is trusted (fresh 3D fix)"),
)
_NO_NAV = (_NAN,) * 10 + (0, 0)

ATTITUDE_COLUMNS = (
    _c("est_gyro_bias_x_rad_s", F4, "rad/s", "estimated gyro bias, body x"),
    _c("est_gyro_bias_y_rad_s", F4, "rad/s", "estimated gyro bias, body y"),
    _c("est_gyro_bias_z_rad_s", F4, "rad/s", "estimated gyro bias, body z"),
    _c("est_roll_var_rad2", F4, "rad^2", "variance of the roll estimate"),
    _c("est_pitch_var_rad2", F4, "rad^2", "variance of the pitch estimate"),
    _c("est_yaw_var_rad2", F4, "rad^2", "variance of the heading estimate"),
    _c("est_mag_accepted", U1, "", "1 when this step's compass sample passed calibration and gating"),
)
_NO_ATTITUDE = (_NAN,) * 6 + (0,)

GPS_COLUMNS = (
    _c("gps_fix_type", U1, "", "GPS_FIX_TYPE of the latest fix (0 none, 3 3D)"),
    _c("gps_satellites", U1, "", "satellites used"),
    _c("gps_eph_m", F4, "m", "horizontal position uncertainty"),
    _c("gps_age_s", F4, "s", "age of the latest fix"),
)

LEG_COLUMNS = (
    _c("home_lat_deg", F8, "deg", "home (NaN until set)"),
    _c("home_lon_deg", F8, "deg", "home (NaN until set)"),
    _c("mission_seq", I2, "", "current mission item (MISSION_CURRENT.seq), -1 without a mission"),
    _c("leg_seq", I2, "", "NAV item of the leg being followed (0 for RTL and GUIDED), -1 for none"),
    _c("leg_origin_lat_deg", F8, "deg", "where the leg starts"),
    _c("leg_origin_lon_deg", F8, "deg", "where the leg starts"),
    _c("leg_target_lat_deg", F8, "deg", "the point to reach"),
    _c("leg_target_lon_deg", F8, "deg", "the point to reach"),
    _c("leg_radius_m", F4, "m", "acceptance radius of the target"),
    _c("hold_remaining_s", F4, "s", "hold time left at the target (NaN when not holding)"),
)
_NO_LEG = (-1, _NAN, _NAN, _NAN, _NAN, _NAN)

GUIDANCE_COLUMNS = (
    _c("guid_heading_rad", F4, "rad", "guidance's desired heading (NaN when no leg is being followed)"),
    _c("guid_speed_m_s", F4, "m/s", "guidance's desired speed"),
    _c("guid_distance_m", F4, "m", "distance to the target"),
    _c("guid_cross_track_m", F4, "m", "cross-track error from the estimate, positive right of the leg"),
    _c("guid_bearing_rad", F4, "rad", "bearing to the target"),
)
_NO_GUIDANCE = (_NAN,) * 5

SETPOINT_COLUMNS = (
    _c("sp_heading_rad", F4, "rad", "heading the mode asked for (NaN: none)"),
    _c("sp_speed_m_s", F4, "m/s", "speed over ground the mode asked for (NaN: none)"),
    _c("sp_rudder", F4, "", "direct rudder the mode asked for, -1..1 (NaN: none)"),
    _c("sp_throttle", F4, "", "direct throttle the mode asked for, 0..1 (NaN: none)"),
)


def _pid_columns(prefix: str, what: str, units: str) -> tuple[ColumnSpec, ...]:
    terms = (("setpoint", "set point"), ("measurement", "measurement"), ("error", "error (wrapped for angles)"),
             ("p", "proportional term"), ("i", "integral term"), ("d", "derivative term"),
             ("ff", "feed-forward term"), ("output", "output"))
    columns = tuple(_c(f"{prefix}_{name}", F4, units, f"{what}: {text}") for name, text in terms)
    return columns + (_c(f"{prefix}_saturated", U1, "", f"{what}: 1 when the output saturated"),)


STEERING_COLUMNS = _pid_columns("steer_pid", "heading controller", "rad (heading in, rudder angle out)")
SPEED_COLUMNS = _pid_columns("speed_pid", "speed controller", "m/s in, throttle fraction out")
_NO_TERMS = (_NAN,) * 8 + (0,)

ACTUATOR_COLUMNS = (
    _c("out_rudder", F4, "", "rudder command, -1..1, positive turns to starboard"),
    _c("out_throttle", F4, "", "throttle command, 0..1 (forward only)"),
)

BATTERY_COLUMNS = (
    _c("batt_voltage_v", F4, "V", "battery voltage"),
    _c("batt_current_a", F4, "A", "battery current, positive discharging"),
    _c("batt_consumed_mah", F4, "mAh", "charge drawn since start, as the monitor reports"),
    _c("batt_remaining", F4, "", "state of charge 0..1 (NaN: unknown)"),
)
_NO_BATTERY = (_NAN,) * 4

STATE_COLUMNS: tuple[ColumnSpec, ...] = (
    TIME_COLUMNS + NAV_COLUMNS + ATTITUDE_COLUMNS + GPS_COLUMNS + LEG_COLUMNS + GUIDANCE_COLUMNS
    + SETPOINT_COLUMNS + STEERING_COLUMNS + SPEED_COLUMNS + ACTUATOR_COLUMNS + BATTERY_COLUMNS
)
"""Every column of the vehicle's state log, in row order."""


def _none_nan(value: float | None) -> float:
    return _NAN if value is None else value


def state_row(vehicle: "Vehicle", now_s: float) -> list[float]:
    """One row of ``STATE_COLUMNS`` from the vehicle just after its control step at ``now_s``.

    A list extended group by group (extending a tuple would copy the row at every group).
    """
    state, helm = vehicle.state, vehicle.helm
    mode = state.mode
    row = [now_s, int(mode.number), 1 if state.armed else 0]

    nav = state.nav
    if nav is None:
        row += _NO_NAV
    else:
        vel = nav.vel_ned_m_s
        rates = nav.rates_rad_s
        row += (nav.lat_deg, nav.lon_deg, vel[0], vel[1], nav.roll_rad, nav.pitch_rad, nav.yaw_rad,
                rates[0], rates[1], rates[2], 1 if nav.attitude_ok else 0, 1 if nav.position_ok else 0)

    attitude = vehicle.algorithms.estimator.attitude
    if attitude is None:
        row += _NO_ATTITUDE
    else:
        bias = attitude.gyro_bias_rad_s
        variance = attitude.angle_variances_rad2
        row += (float(bias[0]), float(bias[1]), float(bias[2]), float(variance[0]), float(variance[1]),
                float(variance[2]), 1 if attitude.mag_accepted else 0)

    gps = state.gps
    if gps is None:
        row += (0, 0, _NAN, _NAN)
    else:
        row += (gps.fix_type, min(gps.satellites, 255), gps.eph_m, now_s - gps.time_s)

    row += _leg_values(vehicle)

    guidance = helm.guidance
    row += _NO_GUIDANCE if guidance is None else (
        guidance.heading_rad, guidance.speed_m_s, guidance.distance_m, guidance.cross_track_m, guidance.bearing_rad)

    setpoint = helm.setpoint
    row += (_none_nan(setpoint.heading_rad), _none_nan(setpoint.speed_m_s), _none_nan(setpoint.rudder),
            _none_nan(setpoint.throttle))

    for terms in (helm.steering_terms, helm.speed_terms):
        row += _NO_TERMS if terms is None else (
            terms.setpoint, terms.measurement, terms.error, terms.p, terms.i, terms.d, terms.ff, terms.output,
            1 if terms.saturated else 0)

    actuators = state.actuators
    row += (actuators.rudder, actuators.throttle)

    battery = state.battery
    row += _NO_BATTERY if battery is None else (
        battery.voltage_v, battery.current_a, battery.consumed_mah, _none_nan(battery.remaining))
    return row


def _leg_values(vehicle: "Vehicle") -> tuple[float, ...]:
    """Home, mission_seq, then the leg being followed: AUTO's from the sequencer, RTL's and GUIDED's their own."""
    home = vehicle.state.home
    home_values = (_NAN, _NAN) if home is None else (home.lat_deg, home.lon_deg)
    last = vehicle.missions.last
    mission_seq = last.current_seq if last is not None else -1
    mode = vehicle.state.mode
    if mode.number == ModeNumber.AUTO:
        leg = last.leg if last is not None else None
        hold = last.hold_remaining_s if last is not None else None
    else:
        leg = getattr(mode, "leg", None)
        hold = None
    if leg is None:
        return home_values + (mission_seq,) + _NO_LEG + (_NAN,)
    origin, target = leg.origin, leg.target
    return home_values + (mission_seq, leg.seq, origin.lat_deg, origin.lon_deg, target.lat_deg, target.lon_deg,
            leg.acceptance_radius_m, _none_nan(hold))
