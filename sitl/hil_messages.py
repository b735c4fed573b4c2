"""Readings to MAVLink HIL messages (ardupilotmega dialect, MAVLink 2): the unit edge.

Each ``*_fields`` function turns one SI reading into the payload fields of the message the
vehicle or a scoring tool reads, in wire order with arrays flattened (what
sitl.mavlink_wire frames without building a message object): degrees x 1e7, millimetres,
centimetres per second, gauss, hectopascals, milli-g. Integer fields are rounded and
clamped to their wire type; values the reading does not know (NaN) become the field's
"unknown" value. The functions without the suffix return the same message as a pymavlink
object, for in-process use.
"""

import functools
import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.battery import BatteryReading
from sitl.constants import GRAVITY_M_S2
from sitl.gps import GpsReading
from sitl.imu import ImuReading
from sitl.mavlink_wire import Fields, MessageClass
from sitl.rc import RcReading
from sitl.simulation import Truth

HIL_SENSOR_ALL_FIELDS = 0x1FFF
"""fields_updated: accel, gyro, mag, pressures, altitude and temperature all fresh."""
UINT16_MAX = 65535
_INT16_MIN, _INT16_MAX = -(2**15), 2**15 - 1
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1
_UNUSED_CELLS = (UINT16_MAX,) * 9
"""BATTERY_STATUS voltages[1..9]: no further cell reported."""
_MILLI_G_PER_M_S2 = 1000.0 / GRAVITY_M_S2


def _clamped(value: float, low: int, high: int, unknown: int = 0) -> int:
    """value rounded to an integer within low..high; unknown for NaN."""
    if value != value:  # NaN; math.isnan costs a lookup and a call on this hot path
        return unknown
    rounded = round(value)
    return low if rounded < low else high if rounded > high else rounded


def _int16(value: float) -> int:
    return _clamped(value, _INT16_MIN, _INT16_MAX)


def _uint16(value: float) -> int:
    return _clamped(value, 0, UINT16_MAX, UINT16_MAX)


def _deg_e7(degrees: float) -> int:
    return _clamped(degrees * 1e7, _INT32_MIN, _INT32_MAX)


@functools.cache
def _field_spans(message_class: MessageClass) -> tuple[tuple[str, int, int], ...]:
    """(name, first index in the flat fields, array length or 0) of each wire-order field."""
    spans = []
    index = 0
    for name, length in zip(message_class.ordered_fieldnames, message_class.array_lengths):
        spans.append((name, index, length))
        index += max(length, 1)
    return tuple(spans)


def message_from_fields(message_class: MessageClass, fields: Fields) -> mavlink.MAVLink_message:
    """The pymavlink message of message_class whose payload fields (wire order, flat) are fields."""
    values = {
        name: list(fields[start : start + length]) if length else fields[start]
        for name, start, length in _field_spans(message_class)
    }
    return message_class(**values)


def hil_sensor_fields(reading: ImuReading, time_usec: int) -> Fields:
    """HIL_SENSOR: accel m/s^2, gyro rad/s, mag gauss, pressure hPa, temperature deg C."""
    ax, ay, az = reading.accel_m_s2
    gx, gy, gz = reading.gyro_rad_s
    mx, my, mz = reading.mag_t
    pressure_pa = reading.pressure_pa
    pressure_alt_m = 44330.8 * (1.0 - (pressure_pa / 101325.0) ** 0.190263)
    return (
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
        pressure_pa * 0.01,
        0.0,
        pressure_alt_m,
        reading.temperature_c,
        HIL_SENSOR_ALL_FIELDS,
        0,
    )


def hil_gps_fields(reading: GpsReading, time_usec: int) -> Fields:
    """HIL_GPS: lat/lon degE7, alt mm, eph/epv cm, speeds cm/s, course over ground cdeg."""
    vn, ve, vd = reading.vel_ned_m_s
    ground_speed = math.hypot(vn, ve)
    if math.isnan(ground_speed):
        course_cdeg = UINT16_MAX
    else:
        course_cdeg = round(math.degrees(math.atan2(ve, vn)) * 100.0) % 36000
    return (
        time_usec,
        _deg_e7(reading.lat_deg),
        _deg_e7(reading.lon_deg),
        _clamped(reading.alt_m * 1000.0, _INT32_MIN, _INT32_MAX),
        _uint16(reading.eph_m * 100.0),
        _uint16(reading.epv_m * 100.0),
        _uint16(ground_speed * 100.0),
        _int16(vn * 100.0),
        _int16(ve * 100.0),
        _int16(vd * 100.0),
        course_cdeg,
        reading.fix_type,
        reading.satellites,
        0,  # id
        0,  # yaw: not reported
    )


def hil_rc_inputs_raw_fields(reading: RcReading, time_usec: int) -> Fields:
    """HIL_RC_INPUTS_RAW: channels 1-12 in us and rssi."""
    return (time_usec, *reading.channels_us[:12], reading.rssi)


def battery_status_fields(reading: BatteryReading) -> Fields:
    """BATTERY_STATUS for battery 0: pack voltage in the first cell slot, cA, mAh, hJ, %."""
    return (
        round(reading.consumed_mah),  # current_consumed
        round(reading.energy_consumed_j / 100.0),  # energy_consumed
        32767,  # temperature: unknown
        _uint16(reading.voltage_v * 1000.0),  # voltages[0]
        *_UNUSED_CELLS,  # voltages[1..9]
        _int16(reading.current_a * 100.0),  # current_battery
        0,  # id
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        _clamped(reading.remaining * 100.0, 0, 100),  # battery_remaining
        0,  # time_remaining: not estimated
        0,  # charge_state: undefined
        0,  # voltages_ext[0..3]
        0,
        0,
        0,
        0,  # mode
        0,  # fault_bitmask
    )


def hil_state_quaternion_fields(truth: Truth, time_usec: int) -> Fields:
    """HIL_STATE_QUATERNION of the truth: attitude, rates, position, velocity, accelerations.

    true_airspeed (and ind_airspeed) carry the speed through the water; accelerations are
    the true specific force in body axes, mG.
    """
    vn, ve, vd = truth.vel_ned_m_s
    fx, fy, fz = truth.specific_force_m_s2
    water_speed_cm_s = _uint16(truth.speed_through_water_m_s * 100.0)
    return (
        time_usec,
        *truth.quaternion,
        *truth.body_rates_rad_s,
        _deg_e7(truth.lat_deg),
        _deg_e7(truth.lon_deg),
        round(truth.alt_m * 1000.0),
        _int16(vn * 100.0),
        _int16(ve * 100.0),
        _int16(vd * 100.0),
        water_speed_cm_s,
        water_speed_cm_s,
        _int16(fx * _MILLI_G_PER_M_S2),
        _int16(fy * _MILLI_G_PER_M_S2),
        _int16(fz * _MILLI_G_PER_M_S2),
    )


def sim_state_fields(truth: Truth) -> Fields:
    """SIM_STATE of the truth: quaternion, Euler angles, specific force, rates, position."""
    return (
        *truth.quaternion,
        truth.roll_rad,
        truth.pitch_rad,
        truth.yaw_rad,
        *truth.specific_force_m_s2,
        *truth.body_rates_rad_s,
        truth.lat_deg,
        truth.lon_deg,
        truth.alt_m,
        0.0,
        0.0,
        *truth.vel_ned_m_s,
        _deg_e7(truth.lat_deg),
        _deg_e7(truth.lon_deg),
    )


def hil_sensor(reading: ImuReading, time_usec: int) -> mavlink.MAVLink_hil_sensor_message:
    """HIL_SENSOR as a pymavlink message (see hil_sensor_fields)."""
    return message_from_fields(mavlink.MAVLink_hil_sensor_message, hil_sensor_fields(reading, time_usec))


def hil_gps(reading: GpsReading, time_usec: int) -> mavlink.MAVLink_hil_gps_message:
    """HIL_GPS as a pymavlink message (see hil_gps_fields)."""
    return message_from_fields(mavlink.MAVLink_hil_gps_message, hil_gps_fields(reading, time_usec))


def hil_rc_inputs_raw(reading: RcReading, time_usec: int) -> mavlink.MAVLink_hil_rc_inputs_raw_message:
    """HIL_RC_INPUTS_RAW as a pymavlink message (see hil_rc_inputs_raw_fields)."""
    return message_from_fields(mavlink.MAVLink_hil_rc_inputs_raw_message, hil_rc_inputs_raw_fields(reading, time_usec))


def battery_status(reading: BatteryReading) -> mavlink.MAVLink_battery_status_message:
    """BATTERY_STATUS as a pymavlink message (see battery_status_fields)."""
    return message_from_fields(mavlink.MAVLink_battery_status_message, battery_status_fields(reading))


def hil_state_quaternion(truth: Truth, time_usec: int) -> mavlink.MAVLink_hil_state_quaternion_message:
    """HIL_STATE_QUATERNION as a pymavlink message (see hil_state_quaternion_fields)."""
    fields = hil_state_quaternion_fields(truth, time_usec)
    return message_from_fields(mavlink.MAVLink_hil_state_quaternion_message, fields)


def sim_state(truth: Truth) -> mavlink.MAVLink_sim_state_message:
    """SIM_STATE as a pymavlink message (see sim_state_fields)."""
    return message_from_fields(mavlink.MAVLink_sim_state_message, sim_state_fields(truth))
