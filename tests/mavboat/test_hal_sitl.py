"""The SITL backend of the HAL: simulator messages to the vehicle's records."""

import math

from mavboat.hal.sitl import battery_from_status
from mavboat.mavlink import mavlink


def test_an_unknown_battery_voltage_is_not_zero_volts():
    msg = mavlink.MAVLink_battery_status_message(0, 0, 0, 32767, [65535] * 10, 120, 50, -1, 80)
    state = battery_from_status(msg, 1.0)
    assert math.isnan(state.voltage_v) and state.remaining == 0.8
