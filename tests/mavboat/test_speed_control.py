"""Speed control against hand-worked answers: mavboat's speed controller and the seed's speed PID.

Default controller (NAV_TYPE 0), at the declared defaults CRUISE_SPEED = 1.67 m/s,
CRUISE_THROTTLE = 59 %, SPEED_P = 0.2 /(m/s), SPEED_I = 0.2 /m, SPEED_IMAX = 10 %:

    throttle = 0.59 * v_d / 1.67 + 0.2 e + sum(0.2 e dt),  e = v_d - v,  |I| <= 0.10,  0 <= throttle <= 1,

and a zero (or negative) demand stops the motor and forgets the integral.

Seed speed PID (NAV_TYPE 1), as the thesis' modified PID_v1: every 50 ms on the GPS speed
in km/h, output in ESC servo units 0..90 above neutral (throttle = units / 90), Kp = 5
units per km/h, Ki = Kd = 0 by default, integral clamped to +-SEED_SPD_IMAX = 20 units;
with SEED_SPD_ON = 0 a fixed SEED_THR_FIX (30 %) instead.
"""

import pytest

from mavboat.control.speed import SeedSpeedPid, SpeedController
from mavboat.parameters import declared_params
from mavboat.state import NavState

KMH = 1 / 3.6  # m/s per km/h


def nav(speed_m_s: float) -> NavState:
    """The boat making ``speed_m_s`` over ground (to the north-east, so both components count)."""
    component = speed_m_s / 2**0.5
    return NavState(0.0, 43.9, 11.4, 0.0, (component, component, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), True, True)


def params_with(**values):
    params = declared_params()
    for name, value in values.items():
        params.set(name, value)
    return params


def drive(c: SpeedController, desired_m_s: float, speed_m_s: float, dt_s: float):
    """One step of the default controller (its vehicle time does not matter to it)."""
    return c.update(desired_m_s, nav(speed_m_s), dt_s, 0.0)


def seed_drive(pid: SeedSpeedPid, desired_m_s: float, speed_m_s: float, now_s: float):
    """One call of the seed PID at vehicle time ``now_s`` (its loop step does not matter to it)."""
    return pid.update(desired_m_s, nav(speed_m_s), 0.01, now_s)


def cruise() -> float:
    return declared_params()["CRUISE_SPEED"]


# --- the default speed controller -----------------------------------------------------------------

def test_at_the_desired_speed_the_throttle_is_the_feed_forward_alone():
    """e = 0: throttle = 0.59 * v_d / 1.67: 0.59 at cruise, 0.59 / 1.67 = 0.3533 at 1 m/s."""
    assert drive(SpeedController(declared_params()), cruise(), cruise(), 0.02).throttle == pytest.approx(0.59, rel=1e-6)
    assert drive(SpeedController(declared_params()), 1.0, 1.0, 0.02).throttle == pytest.approx(0.59 / 1.67, rel=1e-6)


def test_a_speed_deficit_adds_proportional_and_integral_throttle():
    """v_d = 1.67, v = 1.17 (e = 0.5), dt = 0.1: 0.59 + 0.2 * 0.5 + 0.2 * 0.5 * 0.1 = 0.70."""
    out = drive(SpeedController(declared_params()), cruise(), cruise() - 0.5, 0.1)
    assert out.terms.p == pytest.approx(0.1, rel=1e-6)
    assert out.terms.i == pytest.approx(0.01, rel=1e-6)
    assert out.throttle == pytest.approx(0.70, rel=1e-6)


def test_a_held_speed_deficit_integrates_up_to_speed_imax():
    """e = 0.5 held, dt = 0.25 s: I grows by 0.025 a step and stops at SPEED_IMAX = 10 %:
    throttle 0.59 + 0.1 + 0.1 = 0.79."""
    c = SpeedController(declared_params())
    for _ in range(3):
        out = drive(c, cruise(), cruise() - 0.5, 0.25)
    assert out.terms.i == pytest.approx(0.075, rel=1e-6)
    for _ in range(20):
        out = drive(c, cruise(), cruise() - 0.5, 0.25)
    assert out.terms.i == pytest.approx(0.10, rel=1e-6)
    assert out.throttle == pytest.approx(0.79, rel=1e-6)


def test_the_throttle_is_limited_to_full_and_does_not_wind_up_there():
    """v_d = 5 m/s from rest: 0.59 * 5 / 1.67 = 1.77 of feed-forward alone, limited to 1; the
    integral stays at 0 while the output is held at the limit."""
    c = SpeedController(declared_params())
    for _ in range(50):
        out = drive(c, 5.0, 0.0, 0.1)
    assert out.throttle == 1.0 and out.terms.saturated and out.terms.i == 0.0


def test_the_throttle_never_goes_below_zero_when_the_boat_is_too_fast():
    """v_d = 0.5, v = 3 m/s: 0.59 * 0.5 / 1.67 + 0.2 * -2.5 = 0.1766 - 0.5 < 0 -> 0 (forward-only ESC)."""
    assert drive(SpeedController(declared_params()), 0.5, 3.0, 0.1).throttle == 0.0


def test_a_zero_or_negative_demand_stops_the_motor_and_forgets_the_integral():
    """After winding up I = 0.1, a zero demand gives 0 throttle; the next demand at cruise with
    the boat at cruise is the feed-forward alone (0.59), the integral gone."""
    c = SpeedController(declared_params())
    for _ in range(20):
        drive(c, cruise(), 0.5, 0.5)
    assert drive(c, 0.0, 1.0, 0.1).throttle == 0.0
    assert drive(c, -1.0, 1.0, 0.1).throttle == 0.0
    assert drive(c, cruise(), cruise(), 0.1).throttle == pytest.approx(0.59, rel=1e-6)


def test_reset_forgets_the_speed_integral():
    c = SpeedController(declared_params())
    for _ in range(20):
        drive(c, cruise(), 0.5, 0.5)
    c.reset()
    assert drive(c, cruise(), cruise(), 0.0).throttle == pytest.approx(0.59, rel=1e-6)


def test_a_new_cruise_pair_changes_the_feed_forward_at_once():
    """CRUISE_THROTTLE 50 % for CRUISE_SPEED 2 m/s: 1 m/s needs 0.5 * 1 / 2 = 0.25."""
    params = declared_params()
    c = SpeedController(params)
    params.set("CRUISE_THROTTLE", 50.0)
    params.set("CRUISE_SPEED", 2.0)
    assert drive(c, 1.0, 1.0, 0.1).throttle == pytest.approx(0.25, rel=1e-6)


def test_the_speed_is_the_ground_speed_from_both_velocity_components():
    """The controller reads |v_ne|: 1 m/s to the north-east is 1 m/s, not 0.707."""
    out = drive(SpeedController(declared_params()), 1.0, 1.0, 0.1)
    assert out.terms.error == pytest.approx(0.0, abs=1e-12)


# --- the seed's speed PID -----------------------------------------------------------------------

def test_the_thesis_default_speed_gain_from_rest_gives_thirty_servo_units():
    """Set point 6 km/h, boat at rest: 5 * 6 = 30 units above the ESC's neutral 90 (servo 120),
    a third of the 90-unit range: throttle 0.3333. At 5 km/h: 5 units, 0.0556."""
    assert seed_drive(SeedSpeedPid(declared_params()), 6 * KMH, 0.0, 0.0).throttle == pytest.approx(30 / 90, rel=1e-6)
    assert seed_drive(SeedSpeedPid(declared_params()), 6 * KMH, 5 * KMH, 0.0).throttle == pytest.approx(5 / 90,
                                                                                                          rel=1e-6)


def test_the_thesis_proportional_only_speed_loop_settles_well_below_its_set_point():
    """What the thesis' defaults give: P alone cannot hold a speed without an error. On a plant whose
    steady speed is proportional to throttle (1.67 m/s = 6.012 km/h at 59 %, i.e. 10.19 km/h per unit
    throttle), the fixed point of t = 5 (6 - 10.19 t) / 90 is t = 0.3333 / 1.5661 = 0.2128,
    a speed of 2.17 km/h for a set point of 6."""
    pid = SeedSpeedPid(declared_params())
    kmh_per_throttle = 1.67 * 3.6 / 0.59
    speed_kmh = 0.0
    for k in range(400):  # 20 s of samples; the plant is taken to settle within each one
        throttle = seed_drive(pid, 6 * KMH, speed_kmh * KMH, 0.05 * k).throttle
        speed_kmh = 0.5 * speed_kmh + 0.5 * kmh_per_throttle * throttle
    assert throttle == pytest.approx((30 / 90) / (1 + 5 * kmh_per_throttle / 90), rel=1e-3)
    assert speed_kmh == pytest.approx(2.17, abs=0.01)


def test_the_seed_speed_pid_recomputes_every_50_ms_and_holds_between():
    pid = SeedSpeedPid(declared_params())
    first = seed_drive(pid, 6 * KMH, 0.0, 0.0)
    assert seed_drive(pid, 6 * KMH, 6 * KMH, 0.03) == first
    assert seed_drive(pid, 6 * KMH, 6 * KMH, 0.05).throttle == 0.0


def test_the_seed_speed_integral_steps_by_50_ms_and_is_clamped_to_twenty_units():
    """Kp = 0, Ki = 2 units per km/h per s, e = 6 km/h: I += 2 * 6 * 0.05 = 0.6 units a sample
    (throttle 0.6 / 90); after 34 samples it stops at SEED_SPD_IMAX = 20 units (0.2222)."""
    pid = SeedSpeedPid(params_with(SEED_SPD_P=0.0, SEED_SPD_I=2.0))
    assert seed_drive(pid, 6 * KMH, 0.0, 0.0).throttle == pytest.approx(0.6 / 90, rel=1e-5)
    for k in range(1, 60):
        out = seed_drive(pid, 6 * KMH, 0.0, 0.05 * k)
    assert out.throttle == pytest.approx(20 / 90, rel=1e-6)


def test_the_seed_speed_derivative_is_on_the_measurement_with_the_inner_loop():
    """Kp = 0, Kd = 1 unit per km/h/s, 50 ms samples. A set-point step of 1 km/h gives
    D = 1 * 1 / 0.05 = +20 units on the error and 0 on the measurement (SEED_INNER = 1); then the
    speed rising 1 km/h in one sample gives D = -1 * 1 / 0.05 = -20 units on the measurement."""
    on_error = SeedSpeedPid(params_with(SEED_SPD_P=0.0, SEED_SPD_D=1.0, SEED_SPD_IMAX=0.0))
    inner = SeedSpeedPid(params_with(SEED_SPD_P=0.0, SEED_SPD_D=1.0, SEED_SPD_IMAX=0.0, SEED_INNER=1))
    for pid in (on_error, inner):
        seed_drive(pid, 3 * KMH, 2 * KMH, 0.0)
    assert on_error.update(4 * KMH, nav(2 * KMH), 0.01, 0.05).terms.d * 90 == pytest.approx(20.0, rel=1e-5)
    assert inner.update(4 * KMH, nav(2 * KMH), 0.01, 0.05).terms.d == 0.0
    assert inner.update(4 * KMH, nav(3 * KMH), 0.01, 0.10).terms.d * 90 == pytest.approx(-20.0, rel=1e-5)


def test_with_the_seed_speed_pid_off_the_throttle_is_fixed():
    """SEED_SPD_ON = 0: SEED_THR_FIX = 30 % whatever the speed; a zero demand still stops the motor."""
    pid = SeedSpeedPid(params_with(SEED_SPD_ON=0))
    assert seed_drive(pid, 6 * KMH, 0.0, 0.0).throttle == pytest.approx(0.30, rel=1e-6)
    assert seed_drive(pid, 6 * KMH, 9 * KMH, 0.05).throttle == pytest.approx(0.30, rel=1e-6)
    assert seed_drive(pid, 0.0, 0.0, 0.10).throttle == 0.0


def test_switching_the_seed_speed_pid_off_gives_the_fixed_throttle_even_after_it_integrated():
    """The thesis' 'speed PID off' (command 14/15) writes a fixed value to the ESC, independent of the
    PID: after 2 s of integrating (I = 20 units), switching off must give SEED_THR_FIX = 30 %, not 52 %."""
    params = params_with(SEED_SPD_I=2.0)
    pid = SeedSpeedPid(params)
    for k in range(40):
        seed_drive(pid, 6 * KMH, 0.0, 0.05 * k)
    params.set("SEED_SPD_ON", 0)
    assert seed_drive(pid, 6 * KMH, 0.0, 2.0).throttle == pytest.approx(0.30, rel=1e-6)


def test_a_zero_demand_stops_the_seed_motor():
    assert seed_drive(SeedSpeedPid(declared_params()), 0.0, 1.0, 0.0).throttle == 0.0


def test_the_seed_reset_forgets_the_speed_integral_and_the_held_sample():
    pid = SeedSpeedPid(params_with(SEED_SPD_P=0.0, SEED_SPD_I=2.0))
    for k in range(10):
        seed_drive(pid, 6 * KMH, 0.0, 0.05 * k)
    pid.reset()
    out = seed_drive(pid, 6 * KMH, 6 * KMH, 0.46)
    assert out.terms.i == 0.0 and out.throttle == 0.0
