"""Rudder servo timing and rudder force signs, stall and slipstream."""

import math

import numpy as np
import pytest

from sitl.rudder import RudderParams, Servo, rudder_forces

RUDDER = RudderParams()
DT = 0.01
PROP_D = 0.034


def test_servo_slews_at_60_degrees_per_0_16_s_and_stops_at_travel() -> None:
    servo = Servo(RUDDER)
    angles = [math.degrees(servo.update(1.0, DT)) for _ in range(20)]
    per_step = 60.0 / 0.16 * DT
    assert angles[0] == pytest.approx(per_step)
    assert angles[5] == pytest.approx(6 * per_step)
    assert angles[-1] == pytest.approx(45.0)
    assert max(angles) == pytest.approx(45.0)


def test_command_beyond_one_is_clamped_to_full_travel() -> None:
    servo = Servo(RUDDER)
    for _ in range(50):
        servo.update(-7.0, DT)
    assert math.degrees(servo.angle_rad) == pytest.approx(-45.0)


def test_commands_are_held_for_a_20_ms_pwm_frame() -> None:
    servo = Servo(RUDDER)
    servo.update(0.2, DT)  # latched at once: first frame
    servo.update(-0.2, DT)  # mid-frame: ignored
    assert servo.angle_rad > 0.0
    for _ in range(10):
        servo.update(-0.2, DT)
    assert math.degrees(servo.angle_rad) == pytest.approx(-9.0)


def test_changes_inside_the_deadband_are_ignored() -> None:
    servo = Servo(RUDDER)
    for _ in range(10):
        servo.update(10.0 / 45.0, DT)
    for _ in range(10):
        servo.update(10.2 / 45.0, DT)
    assert math.degrees(servo.angle_rad) == pytest.approx(10.0)


def test_positive_rudder_pushes_the_stern_to_port_and_turns_to_starboard() -> None:
    force_x, force_y, moment = rudder_forces(RUDDER, math.radians(10.0), 1.5, 0.0, 0.0, 0.0, PROP_D)
    assert force_x < 0.0 and force_y < 0.0 and moment > 0.0
    mirrored = rudder_forces(RUDDER, math.radians(-10.0), 1.5, 0.0, 0.0, 0.0, PROP_D)
    assert mirrored == pytest.approx((force_x, -force_y, -moment))


def test_small_angle_normal_force_is_the_lift_slope_formula() -> None:
    delta, speed = math.radians(4.0), 2.0
    force_x, force_y, _ = rudder_forces(RUDDER, delta, speed, 0.0, 0.0, 0.0, PROP_D)
    expected = 0.5 * 998.2 * RUDDER.area_m2 * RUDDER.lift_slope_per_rad * speed**2 * math.sin(delta)
    assert math.hypot(force_x, force_y) == pytest.approx(expected, rel=1e-9)


def test_normal_force_saturates_beyond_stall() -> None:
    def normal_force(angle_deg: float) -> float:
        force_x, force_y, _ = rudder_forces(RUDDER, math.radians(angle_deg), 1.5, 0.0, 0.0, 0.0, PROP_D)
        return math.hypot(force_x, force_y)

    assert normal_force(35.0) == pytest.approx(normal_force(45.0))
    assert normal_force(20.0) < normal_force(27.0)


def test_slipstream_keeps_the_rudder_working_at_zero_speed() -> None:
    assert rudder_forces(RUDDER, math.radians(20.0), 0.0, 0.0, 0.0, 0.0, PROP_D) == (0.0, 0.0, 0.0)
    _, _, moment = rudder_forces(RUDDER, math.radians(20.0), 0.0, 0.0, 0.0, 20.0, PROP_D)
    assert moment > 0.1


def test_without_slipstream_the_rudder_only_takes_energy_out() -> None:
    rng = np.random.default_rng(21)
    for delta, u, v, r in zip(
        rng.uniform(-0.8, 0.8, 500), rng.uniform(-1.0, 3.0, 500), rng.uniform(-1.0, 1.0, 500), rng.uniform(-2.0, 2.0, 500)
    ):
        force_x, force_y, moment = rudder_forces(RUDDER, delta, u, v, r, 0.0, PROP_D)
        power = force_x * u + force_y * v + moment * r  # force times the rudder point's velocity
        assert power <= 1e-12
