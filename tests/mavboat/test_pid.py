"""The PID: its terms against hand computation, anti-windup, derivative on measurement."""

import pytest

from mavboat.control.pid import Pid, PidGains


def test_proportional_integral_and_derivative_terms_by_hand():
    pid = Pid(PidGains(kp=2.0, ki=0.5, kd=0.1))
    first = pid.update(error=1.0, measurement=0.0, dt_s=0.05)
    assert first.p == 2.0 and first.i == pytest.approx(0.025) and first.d == 0.0
    second = pid.update(error=0.5, measurement=0.5, dt_s=0.05)
    assert second.i == pytest.approx(0.025 + 0.0125)
    assert second.d == pytest.approx(0.1 * (0.5 - 1.0) / 0.05)
    assert second.output == pytest.approx(second.p + second.i + second.d)


def test_integral_is_clamped_to_its_limit():
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_limit=0.3))
    for _ in range(100):
        terms = pid.update(1.0, 0.0, 0.05)
    assert terms.i == pytest.approx(0.3)


def test_integral_freezes_while_output_saturates_and_recovers_at_once():
    pid = Pid(PidGains(kp=1.0, ki=1.0, output_min=-1.0, output_max=1.0))
    for _ in range(200):
        terms = pid.update(5.0, 0.0, 0.05)
    assert terms.saturated and terms.output == 1.0
    assert terms.i < 0.5  # it did not wind up while saturated
    recovered = pid.update(-0.5, 0.0, 0.05)
    assert recovered.output < 0.5


def test_derivative_on_measurement_gives_no_setpoint_kick():
    on_error = Pid(PidGains(kp=0.0, kd=1.0))
    on_measurement = Pid(PidGains(kp=0.0, kd=1.0, derivative_on_measurement=True))
    for pid in (on_error, on_measurement):
        pid.update(0.0, 0.0, 0.05)
    # the set point jumps by 1 while the measurement stays
    assert on_error.update(1.0, 0.0, 0.05).d == pytest.approx(20.0)
    assert on_measurement.update(1.0, 0.0, 0.05).d == 0.0
    # the measurement moves by 0.1: derivative opposes it
    assert on_measurement.update(0.9, 0.1, 0.05).d == pytest.approx(-2.0)


def test_reset_forgets_the_integrator():
    pid = Pid(PidGains(kp=0.0, ki=1.0))
    pid.update(1.0, 0.0, 1.0)
    pid.reset()
    assert pid.update(0.0, 0.0, 1.0).i == 0.0
