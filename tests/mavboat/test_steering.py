"""Heading control against hand-worked answers: mavboat's heading controller and the seed's rudder PID.

Rudder commands are normalised: +1 is 45 deg of rudder to starboard (RUDDER_MAX_RAD).

Default controller (NAV_TYPE 0), at the declared defaults STR_ANG_P = 0.62, STR_ANG_I = 0.15 /s,
STR_RATE_D = 0.07 s, STR_ANG_IMAX = 10 deg, STR_I_ERR = 15 deg, STR_NOMOTO_K = 2.3 /s,
STR_SLEW = 300 deg/s, CRUISE_SPEED = 1.67 m/s, gains scaled by s = min(4, (CRUISE_SPEED /
max(speed, 0.5))^2) and the damping by s_d = min(2, CRUISE_SPEED / max(speed, 0.5)):

    delta = s (Kp e + sum(Ki e dt)) - s_d Kd (r - r_d) + r_d / K(U),  e = wrap(psi_d - psi),  |delta| <= 45 deg.

Seed rudder PID (NAV_TYPE 1), as the thesis' modified PID_v1: every 50 ms,
output = Kp e + I + D with I += Ki e 0.05 clamped to +-SEED_STR_IMAX (10 deg), D on the
error (or on the measurement with SEED_INNER), output within +-45 deg, plus SEED_TRIM;
the thesis' defaults are Kp 2, Ki 0, Kd 0.
"""

import math

import pytest

from mavboat.control.steering import RUDDER_MAX_RAD, HeadingController, SeedRudderPid
from mavboat.parameters import declared_params
from mavboat.state import NavState


def nav(heading_rad: float = 0.0, yaw_rate_rad_s: float = 0.0, speed_m_s: float = 0.0) -> NavState:
    """The boat heading ``heading_rad``, turning at ``yaw_rate_rad_s``, making ``speed_m_s`` north."""
    return NavState(0.0, 43.9, 11.4, 0.0, (speed_m_s, 0.0, 0.0), 0.0, 0.0, heading_rad,
                    (0.0, 0.0, yaw_rate_rad_s), True, True)


def steer(c: HeadingController, desired_rad: float, heading_rad: float, yaw_rate_rad_s: float, speed_m_s: float,
          dt_s: float):
    """One step of the default controller (its vehicle time does not matter to it)."""
    return c.update(desired_rad, nav(heading_rad, yaw_rate_rad_s, speed_m_s), dt_s, 0.0)


def seed_steer(pid: SeedRudderPid, desired_rad: float, heading_rad: float, now_s: float):
    """One call of the seed PID at vehicle time ``now_s`` (its loop step does not matter to it)."""
    return pid.update(desired_rad, nav(heading_rad), 0.01, now_s)


def controller(**values) -> HeadingController:
    params = declared_params()
    for name, value in values.items():
        params.set(name, value)
    return HeadingController(params)


def seed_pid(**values) -> SeedRudderPid:
    params = declared_params()
    for name, value in values.items():
        params.set(name, value)
    return SeedRudderPid(params)


def cruise_speed() -> float:
    return declared_params()["CRUISE_SPEED"]


# --- the default heading controller ---------------------------------------------------------------

KP, KI, KD = 0.62, 0.15, 0.07


def test_a_heading_error_to_starboard_gives_proportional_starboard_rudder_at_cruise_speed():
    """e = +10 deg, s = 1, dt = 0 (no integral yet): 0.62 * 10 = 6.2 deg, 6.2 / 45."""
    out = steer(controller(), math.radians(10.0), 0.0, 0.0, cruise_speed(), 0.0)
    assert out.rudder == pytest.approx(6.2 / 45.0, rel=1e-6)
    assert out.terms.p == pytest.approx(KP * math.radians(10.0), rel=1e-6)


def test_the_error_is_wrapped_so_the_boat_turns_the_short_way_across_north_and_south():
    """psi_d = 170 deg, psi = -170 deg: the short turn is -20 deg (to port): 0.62 * -20 / 45.
    psi_d = -175 deg, psi = 175 deg: +10 deg (to starboard)."""
    c = controller()
    across_south = steer(c, math.radians(170.0), math.radians(-170.0), 0.0, cruise_speed(), 0.0)
    assert across_south.rudder == pytest.approx(-12.4 / 45.0, rel=1e-6)
    assert across_south.terms.error == pytest.approx(math.radians(-20.0))
    c.reset()
    assert steer(c, math.radians(-175.0), math.radians(175.0), 0.0, cruise_speed(), 0.0).rudder == pytest.approx(
        6.2 / 45.0, rel=1e-6)


def test_the_yaw_rate_is_damped_with_counter_rudder():
    """On course, turning to starboard at 0.1 rad/s: delta = -0.07 * 0.1 = -0.007 rad."""
    out = steer(controller(), 0.0, 0.0, 0.1, cruise_speed(), 0.02)
    assert out.terms.d == pytest.approx(-KD * 0.1, rel=1e-6)
    assert out.rudder == pytest.approx(-KD * 0.1 / RUDDER_MAX_RAD, rel=1e-6)


def test_the_derivative_acts_on_the_measured_rate_so_a_new_heading_gives_no_kick():
    """A set-point step of 30 deg with the boat not turning, dt = 0: no D, no turn rate fed
    forward, only P acts (0.62 * 30 / 45)."""
    c = controller()
    steer(c, 0.0, 0.0, 0.0, cruise_speed(), 0.02)
    step = steer(c, math.radians(30.0), 0.0, 0.0, cruise_speed(), 0.0)
    assert step.terms.d == 0.0 and step.terms.ff == 0.0
    assert step.terms.output == pytest.approx(KP * 30.0 / 45.0 * RUDDER_MAX_RAD, rel=1e-6)


def test_a_turning_set_point_feeds_its_turn_rate_forward_through_nomoto_k():
    """psi_d moving at 10 deg/s (0.1 deg per 10 ms step) for 3 s: the filtered rate reaches
    10 deg/s (1 - exp(-3 / 0.3)); at cruise speed K = 2.3 /s, so ff = 0.1745 / 2.3 rad, and
    the damping acts on r - r_d (zero when the boat turns at the desired rate)."""
    c = controller()
    rate = math.radians(10.0)
    for step in range(301):
        desired = rate * step * 0.01
        out = steer(c, desired, desired, rate, cruise_speed(), 0.01)
    assert out.terms.ff == pytest.approx(rate / 2.3, rel=1e-3)
    assert out.terms.d == pytest.approx(0.0, abs=1e-4)


def test_gains_fall_with_the_square_of_the_speed_up_to_four_times():
    """Rudder authority ~ U^2: at half the cruise speed s = 4 (4 * 6.2 deg for e = 10 deg);
    at a quarter and below 0.5 m/s it is capped at 4; at twice cruise s = 1/4."""
    error = math.radians(10.0)
    cruise = cruise_speed()
    four = 4 * 6.2 / 45.0
    assert steer(controller(), error, 0.0, 0.0, cruise / 2, 0.0).rudder == pytest.approx(four, rel=1e-6)
    assert steer(controller(), error, 0.0, 0.0, cruise / 4, 0.0).rudder == pytest.approx(four, rel=1e-6)
    assert steer(controller(), error, 0.0, 0.0, 0.0, 0.0).rudder == pytest.approx(four, rel=1e-6)
    assert steer(controller(), error, 0.0, 0.0, 2 * cruise, 0.0).rudder == pytest.approx(6.2 / 45.0 / 4, rel=1e-6)


def test_the_rate_damping_is_scheduled_with_the_speed_ratio_up_to_twice():
    """At half the cruise speed the yaw-rate damping is 2 * 0.07 per rad/s (not 4 times)."""
    out = steer(controller(), 0.0, 0.0, 0.1, cruise_speed() / 2, 0.02)
    assert out.terms.d == pytest.approx(-2 * KD * 0.1, rel=1e-6)


def test_speed_scaling_off_keeps_the_cruise_gains_at_any_speed():
    out = steer(controller(STR_SPD_SCALE=0), math.radians(10.0), 0.0, 0.0, 0.3, 0.0)
    assert out.rudder == pytest.approx(6.2 / 45.0, rel=1e-6)


def test_a_large_error_saturates_the_rudder_at_forty_five_degrees():
    """e = 90 deg: 0.62 * 90 = 56 deg, limited to 45 deg (+1), and flagged saturated; -1 the other way."""
    out = steer(controller(), math.radians(90.0), 0.0, 0.0, cruise_speed(), 0.02)
    assert out.rudder == 1.0 and out.terms.saturated
    assert steer(controller(), math.radians(-90.0), 0.0, 0.0, cruise_speed(), 0.02).rudder == -1.0


def test_a_steady_error_is_integrated_up_to_str_ang_imax():
    """e = 10 deg held (inside STR_I_ERR = 15 deg), dt = 1 s: I grows by 0.15 * 10 = 1.5 deg a
    step and stops at 10 deg; P = 6.2 deg, so the rudder settles at (6.2 + 10) / 45."""
    c = controller()
    e = math.radians(10.0)
    first = steer(c, e, 0.0, 0.0, cruise_speed(), 1.0)
    assert math.degrees(first.terms.i) == pytest.approx(1.5, rel=1e-6)
    for _ in range(10):
        out = steer(c, e, 0.0, 0.0, cruise_speed(), 1.0)
    assert math.degrees(out.terms.i) == pytest.approx(10.0, rel=1e-6)
    assert out.rudder == pytest.approx(16.2 / 45.0, rel=1e-6)


def test_the_integral_does_not_grow_below_half_a_metre_per_second():
    """At 0.4 m/s (station keeping, a slow turn) a held 10 deg error leaves the integral at 0."""
    c = controller()
    for _ in range(20):
        out = steer(c, math.radians(10.0), 0.0, 0.0, 0.4, 1.0)
    assert out.terms.i == 0.0


def test_the_integral_does_not_grow_far_from_the_set_point():
    """e = 30 deg (beyond STR_I_ERR = 15 deg, a turn, not a disturbance): the integral stays 0."""
    c = controller()
    for _ in range(20):
        out = steer(c, math.radians(30.0), 0.0, 0.0, cruise_speed(), 1.0)
    assert out.terms.i == 0.0


def test_the_integral_does_not_wind_up_while_the_rudder_is_hard_over():
    """e = 12 deg at 0.6 m/s (s = 4: P = 0.52 rad) with the boat swinging to port at 2 rad/s
    (s_d = 2: D = +0.28 rad): 0.80 rad > 45 deg, the rudder is hard over and the integral stays 0."""
    c = controller()
    for _ in range(100):
        out = c.update(math.radians(12.0), nav(0.0, -2.0, 0.6), 0.1, 0.0)
    assert out.rudder == 1.0 and out.terms.i == 0.0


def test_the_rudder_command_moves_at_most_str_slew():
    """From centred to a full-rudder demand in one 50 ms step: 300 deg/s * 0.05 s = 15 deg."""
    c = controller()
    steer(c, 0.0, 0.0, 0.0, cruise_speed(), 0.05)
    out = steer(c, math.radians(90.0), 0.0, 0.0, cruise_speed(), 0.05)
    assert out.rudder == pytest.approx(15.0 / 45.0, rel=1e-6)


def test_reset_forgets_the_heading_integral():
    c = controller()
    for _ in range(5):
        steer(c, math.radians(10.0), 0.0, 0.0, cruise_speed(), 1.0)
    c.reset()
    assert steer(c, 0.0, 0.0, 0.0, cruise_speed(), 0.0).rudder == 0.0


def test_gain_changes_take_effect_at_the_next_step():
    params = declared_params()
    c = HeadingController(params)
    params.set("STR_ANG_P", 0.45)
    assert steer(c, math.radians(10.0), 0.0, 0.0, params["CRUISE_SPEED"], 0.0).rudder == pytest.approx(0.1, rel=1e-6)


# --- the seed's rudder PID ----------------------------------------------------------------------

def test_the_thesis_default_rudder_gain_is_two_degrees_of_rudder_per_degree_of_error():
    """Kp = 2: e = 10 deg gives 20 deg of rudder (20 / 45 = 0.4444); e = 30 deg gives 60, limited to 45."""
    assert seed_steer(seed_pid(), math.radians(10.0), 0.0, 0.0).rudder == pytest.approx(20.0 / 45.0, rel=1e-6)
    assert seed_steer(seed_pid(), math.radians(30.0), 0.0, 0.0).rudder == 1.0
    assert seed_steer(seed_pid(), math.radians(-30.0), 0.0, 0.0).rudder == -1.0


def test_the_thesis_proportional_only_rudder_leaves_no_integral():
    """Its defaults (Ki = Kd = 0): a held error gives the same rudder at every sample (its
    experiment A's steady offset: nothing integrates the error away)."""
    pid = seed_pid()
    outputs = {seed_steer(pid, math.radians(5.0), 0.0, 0.05 * k).rudder for k in range(40)}
    assert len(outputs) == 1 and outputs.pop() == pytest.approx(10.0 / 45.0, rel=1e-6)
    assert seed_steer(pid, math.radians(5.0), 0.0, 2.0).terms.i == 0.0


def test_the_seed_pid_recomputes_every_50_ms_and_holds_its_output_between():
    """As PID_v1 with SetSampleTime(50) on a 7-8 ms loop: a sample at t = 0, the same output at
    t = 0.02 and 0.04 s whatever the error, a new one at t = 0.05 s."""
    pid = seed_pid()
    first = seed_steer(pid, math.radians(10.0), 0.0, 0.0)
    assert seed_steer(pid, math.radians(-10.0), 0.0, 0.02) == first
    assert seed_steer(pid, math.radians(-10.0), 0.0, 0.04) == first
    assert seed_steer(pid, math.radians(-10.0), 0.0, 0.05).rudder == pytest.approx(-20.0 / 45.0, rel=1e-6)


def test_the_seed_integral_uses_the_fixed_50_ms_step_and_is_clamped_to_ten_degrees():
    """Kp = 0, Ki = 1 /s, e = 10 deg: I += 1 * 10 * 0.05 = 0.5 deg per sample, even when the
    samples come 80 ms apart (PID_v1's fixed ki = Ki * SampleTime); after 20 samples it stops at
    SEED_STR_IMAX = 10 deg (10 / 45 = 0.2222)."""
    pid = seed_pid(SEED_STR_P=0.0, SEED_STR_I=1.0)
    assert math.degrees(seed_steer(pid, math.radians(10.0), 0.0, 0.0).terms.i) == pytest.approx(0.5, rel=1e-6)
    assert math.degrees(seed_steer(pid, math.radians(10.0), 0.0, 0.08).terms.i) == pytest.approx(1.0, rel=1e-6)
    for k in range(2, 40):
        out = seed_steer(pid, math.radians(10.0), 0.0, 0.08 * k)
    assert math.degrees(out.terms.i) == pytest.approx(10.0, rel=1e-6)
    assert out.rudder == pytest.approx(10.0 / 45.0, rel=1e-6)


def test_the_seed_derivative_is_on_the_error_unless_the_inner_loop_is_on():
    """Kp = 0, Kd = 0.1 s. A set-point step of 10 deg between samples: on the error,
    D = 0.1 * 10 / 0.05 = 20 deg; with SEED_INNER = 1, D = 0 for the step and, when the
    heading then moves by 1 deg, D = -0.1 * 1 / 0.05 = -2 deg."""
    on_error = seed_pid(SEED_STR_P=0.0, SEED_STR_D=0.1)
    seed_steer(on_error, 0.0, 0.0, 0.0)
    assert math.degrees(seed_steer(on_error, math.radians(10.0), 0.0, 0.05).terms.d) == pytest.approx(20.0, rel=1e-6)
    inner = seed_pid(SEED_STR_P=0.0, SEED_STR_D=0.1, SEED_INNER=1)
    seed_steer(inner, 0.0, 0.0, 0.0)
    assert seed_steer(inner, math.radians(10.0), 0.0, 0.05).terms.d == 0.0
    assert math.degrees(seed_steer(inner, math.radians(10.0), math.radians(1.0), 0.10).terms.d) == pytest.approx(
        -2.0, rel=1e-6)


def test_the_seed_error_is_the_shortest_turn_as_the_thesis_unwraps_it_by_360():
    """TetaD = 170, TetaB = -170: the thesis feeds 360 + TetaB = 190, so e = -20 deg: -40 deg of rudder."""
    assert seed_steer(seed_pid(), math.radians(170.0), math.radians(-170.0), 0.0).rudder == pytest.approx(
        -40.0 / 45.0, rel=1e-6)


def test_the_seed_trim_is_added_to_the_pid_output():
    """SEED_TRIM = 5 deg on course: 5 / 45 = 0.1111 of rudder; with e = 25 deg (50 deg of PID) the sum
    stays at the 45 deg stop."""
    assert seed_steer(seed_pid(SEED_TRIM=5.0), 0.0, 0.0, 0.0).rudder == pytest.approx(5.0 / 45.0, rel=1e-6)
    assert seed_steer(seed_pid(SEED_TRIM=5.0), math.radians(25.0), 0.0, 0.0).rudder == 1.0


def test_the_seed_reset_forgets_the_integral_and_the_held_sample():
    pid = seed_pid(SEED_STR_I=1.0)
    for k in range(10):
        seed_steer(pid, math.radians(10.0), 0.0, 0.05 * k)
    pid.reset()
    out = seed_steer(pid, 0.0, 0.0, 0.47)  # within 50 ms of the last sample, but a reset recomputes
    assert out.terms.i == 0.0 and out.rudder == 0.0
