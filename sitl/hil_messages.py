"""Readings to MAVLink HIL messages (ardupilotmega dialect, MAVLink 2): the unit edge.

Each function turns one SI reading into the message the vehicle or a scoring tool reads:
degrees x 1e7, millimetres, centimetres per second, gauss, hectopascals, milli-g. Integer
fields are rounded and clamped to their wire type; values the reading does not know (NaN)
become the field's "unknown" value.
"""

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.battery import BatteryReading
from sitl.constants import GRAVITY_M_S2
from sitl.gps import GpsReading
from sitl.imu import ImuReading
from sitl.rc import RcReading
from sitl.simulation import Truth

HIL_SENSOR_ALL_FIELDS = 0x1FFF
"""fields_updated: accel, gyro, mag, pressures, altitude and temperature all fresh."""
UINT16_MAX = 65535


def _clamped(value: float, low: int, high: int, unknown: int = 0) -> int:
    if math.isnan(value):
        return unknown
    return max(low, min(high, round(value)))


def _int16(value: float) -> int:
    return _clamped(value, -32768, 32767)


def _uint16(value: float, unknown: int = UINT16_MAX) -> int:
    return _clamped(value, 0, UINT16_MAX, unknown)


def _deg_e7(degrees: float) -> int:
    return _clamped(degrees * 1e7, -(2**31), 2**31 - 1)


def hil_sensor(reading: ImuReading, time_usec: int) -> mavlink.MAVLink_hil_sensor_message:
    """HIL_SENSOR: accel m/s^2, gyro rad/s, mag gauss, pressure hPa, temperature deg C."""
    ax, ay, az = reading.accel_m_s2
    gx, gy, gz = reading.gyro_rad_s
    mx, my, mz = reading.mag_t
    pressure_alt_m = 44330.8 * (1.0 - (reading.pressure_pa / 101325.0) ** 0.190263)
    return mavlink.MAVLink_hil_sensor_message(
        time_usec,
        ax,
        ay,
        az,
        gx,
        gy,
        gz,
        mx * 1e4,
        my * 1e4,
        mz * 1e4,
        reading.pressure_pa * 0.01,
        0.0,
        pressure_alt_m,
        reading.temperature_c,
        HIL_SENSOR_ALL_FIELDS,
        0,
    )


def hil_gps(reading: GpsReading, time_usec: int) -> mavlink.MAVLink_hil_gps_message:
    """HIL_GPS: lat/lon degE7, alt mm, eph/epv cm, speeds cm/s, course over ground cdeg."""
    vn, ve, vd = reading.vel_ned_m_s
    ground_speed = math.hypot(vn, ve)
    if math.isnan(ground_speed):
        course_cdeg = UINT16_MAX
    else:
        course_cdeg = round(math.degrees(math.atan2(ve, vn)) * 100.0) % 36000
    return mavlink.MAVLink_hil_gps_message(
        time_usec,
        reading.fix_type,
        _deg_e7(reading.lat_deg),
        _deg_e7(reading.lon_deg),
        _clamped(reading.alt_m * 1000.0, -(2**31), 2**31 - 1),
        _uint16(reading.eph_m * 100.0),
        _uint16(reading.epv_m * 100.0),
        _uint16(ground_speed * 100.0),
        _int16(vn * 100.0),
        _int16(ve * 100.0),
        _int16(vd * 100.0),
        course_cdeg,
        reading.satellites,
        0,
        0,
    )


def hil_rc_inputs_raw(reading: RcReading, time_usec: int) -> mavlink.MAVLink_hil_rc_inputs_raw_message:
    """HIL_RC_INPUTS_RAW: channels 1-12 in us and rssi."""
    return mavlink.MAVLink_hil_rc_inputs_raw_message(time_usec, *reading.channels_us[:12], reading.rssi)


def battery_status(reading: BatteryReading) -> mavlink.MAVLink_battery_status_message:
    """BATTERY_STATUS for battery 0: pack voltage in the first cell slot, cA, mAh, hJ, %."""
    voltages = [_uint16(reading.voltage_v * 1000.0)] + [UINT16_MAX] * 9
    return mavlink.MAVLink_battery_status_message(
        0,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        32767,
        voltages,
        _int16(reading.current_a * 100.0),
        round(reading.consumed_mah),
        round(reading.energy_consumed_j / 100.0),
        _clamped(reading.remaining * 100.0, 0, 100),
    )


def hil_state_quaternion(truth: Truth, time_usec: int) -> mavlink.MAVLink_hil_state_quaternion_message:
    """HIL_STATE_QUATERNION of the truth: attitude, rates, position, velocity, accelerations.

    true_airspeed (and ind_airspeed) carry the speed through the water; accelerations are
    the true specific force in body axes, mG.
    """
    vn, ve, vd = truth.vel_ned_m_s
    p, q, r = truth.body_rates_rad_s
    fx, fy, fz = truth.specific_force_m_s2
    milli_g = 1000.0 / GRAVITY_M_S2
    water_speed_cm_s = _uint16(truth.speed_through_water_m_s * 100.0)
    return mavlink.MAVLink_hil_state_quaternion_message(
        time_usec,
        list(truth.quaternion),
        p,
        q,
        r,
        _deg_e7(truth.lat_deg),
        _deg_e7(truth.lon_deg),
        round(truth.alt_m * 1000.0),
        _int16(vn * 100.0),
        _int16(ve * 100.0),
        _int16(vd * 100.0),
        water_speed_cm_s,
        water_speed_cm_s,
        _int16(fx * milli_g),
        _int16(fy * milli_g),
        _int16(fz * milli_g),
    )


def sim_state(truth: Truth) -> mavlink.MAVLink_sim_state_message:
    """SIM_STATE of the truth: quaternion, Euler angles, specific force, rates, position."""
    w, x, y, z = truth.quaternion
    fx, fy, fz = truth.specific_force_m_s2
    p, q, r = truth.body_rates_rad_s
    vn, ve, vd = truth.vel_ned_m_s
    return mavlink.MAVLink_sim_state_message(
        w,
        x,
        y,
        z,
        truth.roll_rad,
        truth.pitch_rad,
        truth.yaw_rad,
        fx,
        fy,
        fz,
        p,
        q,
        r,
        truth.lat_deg,
        truth.lon_deg,
        truth.alt_m,
        0.0,
        0.0,
        vn,
        ve,
        vd,
        _deg_e7(truth.lat_deg),
        _deg_e7(truth.lon_deg),
    )
