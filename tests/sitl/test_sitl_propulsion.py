"""ESC, motor and propeller relations against hand-computed values."""

import dataclasses
import math

import numpy as np
import pytest

from sitl.boat import Boat, BoatParams, Environment
from sitl.constants import WATER_DENSITY_KG_M3
from sitl.noise import NoiseSource
from sitl.propulsion import (
    PropulsionParams,
    battery_current_a,
    esc_duty,
    motor_current_a,
    propeller_thrust_n,
    propeller_torque_n_m,
    steady_prop_speed_rev_s,
)

PROP = PropulsionParams()


@pytest.mark.parametrize("throttle, duty", [(-1.0, 0.0), (0.0, 0.0), (0.02, 0.0), (1.0, 1.0), (3.0, 1.0), (math.nan, 0.0)])
def test_esc_is_forward_only_with_a_deadband(throttle: float, duty: float) -> None:
    assert esc_duty(PROP, throttle) == duty


def test_esc_duty_rises_linearly_from_the_deadband() -> None:
    duties = [esc_duty(PROP, t) for t in np.linspace(PROP.esc_deadband, 1.0, 11)]
    assert duties[0] == 0.0 and duties[-1] == 1.0
    assert np.allclose(np.diff(duties), 0.1)


def test_bollard_thrust_and_torque_are_the_coefficient_formulas() -> None:
    n = 250.0
    diameter = PROP.prop_diameter_m
    assert math.isclose(propeller_thrust_n(PROP, n, 0.0), WATER_DENSITY_KG_M3 * diameter**4 * 0.24 * n * n)
    assert math.isclose(propeller_torque_n_m(PROP, n, 0.0), WATER_DENSITY_KG_M3 * diameter**5 * 0.035 * n * n)
    assert propeller_thrust_n(PROP, 0.0, 2.0) == 0.0


def test_thrust_vanishes_at_the_zero_thrust_advance_ratio() -> None:
    n = 200.0
    advance = PROP.zero_thrust_advance_ratio * n * PROP.prop_diameter_m
    assert abs(propeller_thrust_n(PROP, n, advance)) < 1e-9
    assert propeller_thrust_n(PROP, n, 0.5 * advance) == pytest.approx(0.5 * propeller_thrust_n(PROP, n, 0.0))


def test_unloaded_frictionless_motor_turns_at_kv_times_voltage() -> None:
    ideal = dataclasses.replace(PROP, torque_coefficient_j0=1e-12, motor_no_load_current_a=0.0)
    assert steady_prop_speed_rev_s(ideal, 20.0, 0.0) == pytest.approx(700.0 * 20.0 / 60.0, rel=1e-6)


def test_loaded_steady_speed_balances_motor_and_propeller_torque() -> None:
    k = PROP.torque_constant_n_m_per_a
    for voltage, advance in [(5.0, 0.3), (12.0, 1.0), (25.2, 2.8)]:
        n = steady_prop_speed_rev_s(PROP, voltage, advance)
        motor_torque = k * (voltage - k * 2 * math.pi * n) / PROP.motor_resistance_ohm - k * PROP.motor_no_load_current_a
        assert motor_torque == pytest.approx(propeller_torque_n_m(PROP, n, advance), rel=1e-9)
        assert 0.8 * 700.0 * voltage / 60.0 < n < 700.0 * voltage / 60.0
    assert steady_prop_speed_rev_s(PROP, 0.0, 0.0) == 0.0


def test_battery_current_equals_duty_times_motor_current_at_steady_state() -> None:
    voltage, duty, advance = 24.0, 0.6, 1.5
    n = steady_prop_speed_rev_s(PROP, duty * voltage, advance)
    winding = motor_current_a(PROP, n, propeller_torque_n_m(PROP, n, advance))
    no_avionics = dataclasses.replace(PROP, avionics_power_w=0.0)
    assert battery_current_a(no_avionics, n, winding, voltage) == pytest.approx(duty * winding, rel=1e-9)
    assert motor_current_a(PROP, 0.0, 0.0) == 0.0


def test_propeller_speed_lags_with_the_motor_time_constant() -> None:
    boat = Boat(BoatParams(), Environment(), NoiseSource(np.random.default_rng(0)), 0.01)
    steps = round(PROP.motor_time_constant_s / 0.01)
    for _ in range(steps):
        boat.step(0.0, 0.5)
    after_one_time_constant = boat.prop_speed_rev_s
    advance = (1.0 - PROP.wake_fraction) * boat.velocity_through_water_m_s[0]
    target = steady_prop_speed_rev_s(PROP, esc_duty(PROP, 0.5) * boat.battery().voltage_v, advance)
    assert after_one_time_constant / target == pytest.approx(1.0 - math.exp(-1.0), abs=0.02)
