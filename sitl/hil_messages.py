"""Readings to MAVLink HIL messages (ardupilotmega dialect, MAVLink 2): the unit edge.

Each ``*_fields`` function turns one SI reading into the payload fields of the message the
vehicle or a scoring tool reads, in wire order with arrays flattened (what
sitl.mavlink_wire frames without building a message object), as a NamedTuple whose field
names carry the wire units: degrees x 1e7, millimetres, centimetres per second, gauss,
hectopascals, milli-g. Integer fields are rounded and clamped to their wire type; values
the reading does not know (NaN) become the field's "unknown" value. The functions without
the suffix return the same message as a pymavlink object, for in-process use.
"""

import functools
import math
from typing import NamedTuple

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
"""BATTERY_STATUS cells 2-10 (voltages[1..9]): no further cell reported."""
_NO_EXTENDED_CELLS = (0,) * 4
"""BATTERY_STATUS cells 11-14 (voltages_ext[0..3]): not reported."""
_MILLI_G_PER_M_S2 = 1000.0 / GRAVITY_M_S2
_record = tuple.__new__
"""``_record(Fields, values)``: a payload record of ``values`` in its class's field order, made
without the class call's argument parsing, which would about double the cost of building a
HIL_SENSOR (a hundred per simulated second)."""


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


class HilSensorFields(NamedTuple):
    """HIL_SENSOR's payload fields, wire order."""

    time_usec: int
    accel_x_m_s2: float
    accel_y_m_s2: float
    accel_z_m_s2: float
    gyro_x_rad_s: float
    gyro_y_rad_s: float
    gyro_z_rad_s: float
    mag_x_gauss: float
    mag_y_gauss: float
    mag_z_gauss: float
    abs_pressure_hpa: float
    diff_pressure_hpa: float
    pressure_alt_m: float
    temperature_c: float
    fields_updated: int
    """Bit mask of the fresh fields (HIL_SENSOR_ALL_FIELDS)."""
    sensor_id: int


class HilGpsFields(NamedTuple):
    """HIL_GPS's payload fields, wire order."""

    time_usec: int
    lat_deg_e7: int
    lon_deg_e7: int
    alt_mm: int
    eph_cm: int
    epv_cm: int
    ground_speed_cm_s: int
    vel_north_cm_s: int
    vel_east_cm_s: int
    vel_down_cm_s: int
    course_cdeg: int
    """Course over ground, 0..35999; UINT16_MAX when unknown."""
    fix_type: int
    satellites_visible: int
    gps_id: int
    yaw_cdeg: int
    """0: not reported."""


class HilRcInputsRawFields(NamedTuple):
    """HIL_RC_INPUTS_RAW's payload fields, wire order."""

    time_usec: int
    chan1_us: int
    chan2_us: int
    chan3_us: int
    chan4_us: int
    chan5_us: int
    chan6_us: int
    chan7_us: int
    chan8_us: int
    chan9_us: int
    chan10_us: int
    chan11_us: int
    chan12_us: int
    rssi: int


class BatteryStatusFields(NamedTuple):
    """BATTERY_STATUS's payload fields, wire order, its voltages[10] and voltages_ext[4] one field per cell."""

    current_consumed_mah: int
    energy_consumed_hj: int
    temperature_cdeg_c: int
    cell1_mv: int
    """The whole pack's voltage: the pack is reported as one cell."""
    cell2_mv: int
    cell3_mv: int
    cell4_mv: int
    cell5_mv: int
    cell6_mv: int
    cell7_mv: int
    cell8_mv: int
    cell9_mv: int
    cell10_mv: int
    current_ca: int
    battery_id: int
    battery_function: int
    battery_type: int
    remaining_percent: int
    time_remaining_s: int
    charge_state: int
    cell11_mv: int
    cell12_mv: int
    cell13_mv: int
    cell14_mv: int
    mode: int
    fault_bitmask: int


class HilStateQuaternionFields(NamedTuple):
    """HIL_STATE_QUATERNION's payload fields, wire order, its attitude_quaternion[4] one field per component."""

    time_usec: int
    quaternion_w: float
    quaternion_x: float
    quaternion_y: float
    quaternion_z: float
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    lat_deg_e7: int
    lon_deg_e7: int
    alt_mm: int
    vel_north_cm_s: int
    vel_east_cm_s: int
    vel_down_cm_s: int
    indicated_airspeed_cm_s: int
    """Carries the speed through the water, as true_airspeed does."""
    true_airspeed_cm_s: int
    specific_force_x_mg: int
    specific_force_y_mg: int
    specific_force_z_mg: int


class SimStateFields(NamedTuple):
    """SIM_STATE's payload fields, wire order."""

    quaternion_w: float
    quaternion_x: float
    quaternion_y: float
    quaternion_z: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    specific_force_x_m_s2: float
    specific_force_y_m_s2: float
    specific_force_z_m_s2: float
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    std_dev_horz_m: float
    std_dev_vert_m: float
    vel_north_m_s: float
    vel_east_m_s: float
    vel_down_m_s: float
    lat_deg_e7: int
    lon_deg_e7: int


def hil_sensor_fields(reading: ImuReading, time_usec: int) -> HilSensorFields:
    """HIL_SENSOR: accel m/s^2, gyro rad/s, mag gauss, pressure hPa, temperature deg C."""
    ax, ay, az = reading.accel_m_s2
    gx, gy, gz = reading.gyro_rad_s
    mx, my, mz = reading.mag_t
    pressure_pa = reading.pressure_pa
    pressure_alt_m = 44330.8 * (1.0 - (pressure_pa / 101325.0) ** 0.190263)
    return _record(HilSensorFields, (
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
        0.0,  # diff_pressure_hpa
        pressure_alt_m,
        reading.temperature_c,
        HIL_SENSOR_ALL_FIELDS,
        0,  # sensor_id
    ))


def hil_gps_fields(reading: GpsReading, time_usec: int) -> HilGpsFields:
    """HIL_GPS: lat/lon degE7, alt mm, eph/epv cm, speeds cm/s, course over ground cdeg."""
    vn, ve, vd = reading.vel_ned_m_s
    ground_speed = math.hypot(vn, ve)
    if math.isnan(ground_speed):
        course_cdeg = UINT16_MAX
    else:
        course_cdeg = round(math.degrees(math.atan2(ve, vn)) * 100.0) % 36000
    return _record(HilGpsFields, (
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
        0,  # gps_id
        0,  # yaw_cdeg: not reported
    ))


def hil_rc_inputs_raw_fields(reading: RcReading, time_usec: int) -> HilRcInputsRawFields:
    """HIL_RC_INPUTS_RAW: channels 1-12 in us and rssi."""
    return _record(HilRcInputsRawFields, (time_usec, *reading.channels_us[:12], reading.rssi))


def battery_status_fields(reading: BatteryReading) -> BatteryStatusFields:
    """BATTERY_STATUS for battery 0: pack voltage in the first cell slot, cA, mAh, hJ, %."""
    return _record(BatteryStatusFields, (
        round(reading.consumed_mah),
        round(reading.energy_consumed_j / 100.0),
        _INT16_MAX,  # temperature_cdeg_c: unknown
        _uint16(reading.voltage_v * 1000.0),
        *_UNUSED_CELLS,
        _int16(reading.current_a * 100.0),
        0,  # battery_id
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        _clamped(reading.remaining * 100.0, 0, 100),
        0,  # time_remaining_s: not estimated
        0,  # charge_state: undefined
        *_NO_EXTENDED_CELLS,
        0,  # mode
        0,  # fault_bitmask
    ))


def hil_state_quaternion_fields(truth: Truth, time_usec: int) -> HilStateQuaternionFields:
    """HIL_STATE_QUATERNION of the truth: attitude, rates, position, velocity, accelerations.

    true_airspeed (and ind_airspeed) carry the speed through the water; accelerations are
    the true specific force in body axes, mG.
    """
    vn, ve, vd = truth.vel_ned_m_s
    fx, fy, fz = truth.specific_force_m_s2
    water_speed_cm_s = _uint16(truth.speed_through_water_m_s * 100.0)
    return _record(HilStateQuaternionFields, (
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
    ))


def sim_state_fields(truth: Truth) -> SimStateFields:
    """SIM_STATE of the truth: quaternion, Euler angles, specific force, rates, position."""
    return _record(SimStateFields, (
        *truth.quaternion,
        truth.roll_rad,
        truth.pitch_rad,
        truth.yaw_rad,
        *truth.specific_force_m_s2,
        *truth.body_rates_rad_s,
        truth.lat_deg,
        truth.lon_deg,
        truth.alt_m,
        0.0,  # std_dev_horz_m
        0.0,  # std_dev_vert_m
        *truth.vel_ned_m_s,
        _deg_e7(truth.lat_deg),
        _deg_e7(truth.lon_deg),
    ))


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
