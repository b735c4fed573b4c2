"""Unit conversions of the HIL messages and the actuator-controls decoding."""

import math

import pytest

from sitl.battery import BatteryReading
from sitl.gps import FIX_TYPE_NO_FIX, GpsReading
from sitl.hil import commands_from_controls, time_usec
from sitl.hil_messages import (
    BatteryStatusFields,
    HilGpsFields,
    HilRcInputsRawFields,
    HilSensorFields,
    HilStateQuaternionFields,
    SimStateFields,
    battery_status,
    hil_gps,
    hil_rc_inputs_raw,
    hil_sensor,
    hil_state_quaternion,
    mavlink,
    sim_state,
)
from sitl.imu import ImuReading
from sitl.rc import RcReading
from sitl.scenario import Scenario
from sitl.simulation import Simulation


def _round_trip(message: mavlink.MAVLink_message) -> mavlink.MAVLink_message:
    packer = mavlink.MAVLink(None, srcSystem=3, srcComponent=25)
    decoded = mavlink.MAVLink(None).parse_char(message.pack(packer))
    assert decoded is not None and decoded.get_srcSystem() == 3 and decoded.get_srcComponent() == 25
    return decoded


@pytest.mark.parametrize(
    "record, message_class",
    [
        (HilSensorFields, mavlink.MAVLink_hil_sensor_message),
        (HilGpsFields, mavlink.MAVLink_hil_gps_message),
        (HilRcInputsRawFields, mavlink.MAVLink_hil_rc_inputs_raw_message),
        (BatteryStatusFields, mavlink.MAVLink_battery_status_message),
        (HilStateQuaternionFields, mavlink.MAVLink_hil_state_quaternion_message),
        (SimStateFields, mavlink.MAVLink_sim_state_message),
    ],
)
def test_each_payload_record_has_one_field_per_wire_value(record: type, message_class: type) -> None:
    flat_count = sum(max(length, 1) for length in message_class.array_lengths)
    assert len(record._fields) == flat_count


@pytest.mark.parametrize(
    "controls, expected",
    [
        ([0.0, 0.0, 0.5, 0.7] + [0.0] * 12, (0.5, 0.7)),
        ([0.0, 0.0, math.nan, math.nan] + [0.0] * 12, (0.0, 0.0)),
        ([0.0, 0.0, 3.0, -2.0] + [0.0] * 12, (1.0, 0.0)),
        ([0.0, 0.0, -math.inf, 1.5] + [0.0] * 12, (0.0, 1.0)),
        ([0.0, 0.0, -4.0], (-1.0, 0.0)),
        ([], (0.0, 0.0)),
    ],
)
def test_controls_are_clamped_and_non_finite_values_become_zero(
    controls: list[float], expected: tuple[float, float]
) -> None:
    assert commands_from_controls(controls) == expected


def test_time_usec_is_whole_microseconds_of_sim_time() -> None:
    assert [time_usec(step * 0.01) for step in (0, 1, 7, 123456)] == [0, 10000, 70000, 1234560000]


def test_hil_sensor_carries_gauss_and_hectopascal() -> None:
    reading = ImuReading(1.0, (0.1, -0.2, -9.8), (0.01, 0.02, -0.03), (2.3e-5, 1.6e-6, 4.1e-5), 99060.0, 25.0)
    decoded = _round_trip(hil_sensor(reading, 1_000_000))
    assert decoded.time_usec == 1_000_000
    assert (decoded.xacc, decoded.yacc, decoded.zacc) == pytest.approx((0.1, -0.2, -9.8), rel=1e-6)
    assert (decoded.xgyro, decoded.ygyro, decoded.zgyro) == pytest.approx((0.01, 0.02, -0.03), rel=1e-6)
    assert (decoded.xmag, decoded.ymag, decoded.zmag) == pytest.approx((0.23, 0.016, 0.41), rel=1e-6)
    assert decoded.abs_pressure == pytest.approx(990.6)
    assert decoded.pressure_alt == pytest.approx(190.0, abs=2.0)
    assert decoded.fields_updated == 0x1FFF and decoded.temperature == 25.0


def test_hil_gps_units_course_and_float64_position() -> None:
    reading = GpsReading(2.0, 3, 43.93644512345678, -11.46540087654321, 190.25, (-0.5, -0.5, 0.1), 10, 3.0, 3.5)
    decoded = _round_trip(hil_gps(reading, 2_000_000))
    assert decoded.lat == round(43.93644512345678e7) and decoded.lon == round(-11.46540087654321e7)
    assert decoded.alt == 190250 and decoded.eph == 300 and decoded.epv == 350
    assert decoded.vel == round(math.hypot(0.5, 0.5) * 100) and (decoded.vn, decoded.ve, decoded.vd) == (-50, -50, 10)
    assert decoded.cog == 22500  # heading south-west
    assert decoded.fix_type == 3 and decoded.satellites_visible == 10


def test_hil_gps_course_stays_below_36000() -> None:
    nearly_north = GpsReading(0.0, 3, 0.0, 0.0, 0.0, (1.0, -1e-6, 0.0), 9, 3.0, 3.0)
    assert 0 <= hil_gps(nearly_north, 0).cog <= 35999


def test_hil_gps_without_fix_reports_unknowns() -> None:
    nan = math.nan
    decoded = _round_trip(hil_gps(GpsReading(0.5, FIX_TYPE_NO_FIX, nan, nan, nan, (nan, nan, nan), 0, nan, nan), 500_000))
    assert decoded.fix_type == FIX_TYPE_NO_FIX and decoded.satellites_visible == 0
    assert (decoded.lat, decoded.lon, decoded.eph, decoded.epv, decoded.cog) == (0, 0, 65535, 65535, 65535)


def test_rc_inputs_carry_twelve_channels_and_rssi() -> None:
    channels = tuple(1000 + 50 * index for index in range(12))
    decoded = _round_trip(hil_rc_inputs_raw(RcReading(channels, 254), 20000))
    assert tuple(getattr(decoded, f"chan{index}_raw") for index in range(1, 13)) == channels and decoded.rssi == 254


def test_battery_status_units() -> None:
    reading = BatteryReading(voltage_v=23.456, current_a=7.891, consumed_mah=1234.4, energy_consumed_j=12345.0, remaining=0.456)
    decoded = _round_trip(battery_status(reading))
    assert decoded.voltages[0] == 23456 and set(decoded.voltages[1:]) == {65535}
    assert decoded.current_battery == 789 and decoded.current_consumed == 1234 and decoded.energy_consumed == 123
    assert decoded.battery_remaining == 46
    assert decoded.type == mavlink.MAV_BATTERY_TYPE_LIPO and decoded.battery_function == mavlink.MAV_BATTERY_FUNCTION_ALL


def test_truth_messages_carry_the_true_state() -> None:
    sim = Simulation(Scenario.default())
    for _ in range(300):
        sim.step(0.4, 0.6)
    truth = sim.truth()
    state = _round_trip(hil_state_quaternion(truth, time_usec(truth.time_s)))
    assert state.time_usec == 3_000_000
    assert state.attitude_quaternion == pytest.approx(list(truth.quaternion), abs=1e-6)
    assert state.yawspeed == pytest.approx(truth.body_rates_rad_s[2], rel=1e-6)
    assert state.true_airspeed == round(truth.speed_through_water_m_s * 100)
    assert state.zacc == round(truth.specific_force_m_s2[2] * 1000 / 9.80665)
    assert state.lat == round(truth.lat_deg * 1e7) and state.vx == round(truth.vel_ned_m_s[0] * 100)
    simulated = _round_trip(sim_state(truth))
    assert simulated.yaw == pytest.approx(truth.yaw_rad, rel=1e-6)
    assert simulated.lat_int == state.lat and simulated.lat == pytest.approx(truth.lat_deg, abs=1e-5)
