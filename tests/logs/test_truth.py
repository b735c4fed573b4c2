"""A simulator's truth messages read as true states: mavboat's, PX4's and ArduPilot's."""

import math

import pytest

from mavboat.logs.truth import truth_from_hil_state, truth_from_message
from mavboat.mavlink import mavlink


def test_hil_state_quaternion_gives_degrees_metres_per_second_and_the_water_speed():
    msg = mavlink.MAVLink_hil_state_quaternion_message(
        2_500_000, [math.cos(0.25), 0.0, 0.0, math.sin(0.25)], 0.0, 0.0, 0.1, 439364450, 114654000, 0,
        150, -50, 0, 120, 130, 0, 0, -1000)
    sample = truth_from_message(msg, 7.0)
    assert sample.time_s == 7.0 and truth_from_hil_state(msg).time_s == pytest.approx(2.5)
    assert (sample.lat_deg, sample.lon_deg) == pytest.approx((43.9364450, 11.4654000))
    assert sample.yaw_rad == pytest.approx(0.5) and sample.roll_rad == pytest.approx(0.0)
    assert (sample.vel_north_m_s, sample.vel_east_m_s) == pytest.approx((1.5, -0.5))
    assert sample.yaw_rate_rad_s == pytest.approx(0.1) and sample.water_speed_m_s == pytest.approx(1.3)


@pytest.mark.parametrize("lat_int, lon_int, expected",
                         [(0, 0, (43.5, 11.25)), (439364450, 114654000, (43.936445, 11.4654))])
def test_sim_state_prefers_its_integer_position_when_it_has_one(lat_int, lon_int, expected):
    msg = mavlink.MAVLink_sim_state_message(1.0, 0.0, 0.0, 0.0, 0.01, -0.02, 1.2, 0.0, 0.0, -9.8, 0.0, 0.0, 0.3,
                                            43.5, 11.25, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, lat_int, lon_int)
    sample = truth_from_message(msg, 1.0)
    assert (sample.lat_deg, sample.lon_deg) == pytest.approx(expected)
    assert (sample.roll_rad, sample.pitch_rad, sample.yaw_rad) == pytest.approx((0.01, -0.02, 1.2))
    assert (sample.vel_north_m_s, sample.vel_east_m_s, sample.yaw_rate_rad_s) == pytest.approx((1.0, 2.0, 0.3))
    assert math.isnan(sample.water_speed_m_s)


def test_ardupilots_simstate_has_no_velocity_and_other_messages_no_truth():
    msg = mavlink.MAVLink_simstate_message(0.01, -0.02, 1.2, 0.0, 0.0, -9.8, 0.0, 0.0, 0.3, 439364450, 114654000)
    sample = truth_from_message(msg, 1.0)
    assert (sample.lat_deg, sample.lon_deg, sample.yaw_rad) == pytest.approx((43.936445, 11.4654, 1.2))
    assert math.isnan(sample.vel_north_m_s) and math.isnan(sample.vel_east_m_s)
    assert truth_from_message(mavlink.MAVLink_attitude_message(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 1.0) is None
