"""Speed control against hand-worked answers: mavboat's speed controller and the seed's speed PID.

Default controller (NAV_TYPE 0), at the declared defaults CRUISE_SPEED = 1.67 m/s,
CRUISE_THROTTLE = 59 %, SPEED_THR_MIN = 6 %, SPEED_P = 0.2 /(m/s), SPEED_I = 0.3 /m,
SPEED_IMAX = 30 %, SPEED_I_ERR = 0.3 m/s, SPEED_ACCEL = 0.5 m/s^2, SPEED_FILT = 0.3 s:

    throttle = 0.06 + 0.53 * v_r / 1.67 + 0.2 e + sum(0.3 e dt),  e = v_r - v,  |I| <= 0.30,

with v_r the set point ramped at SPEED_ACCEL from the boat's speed, v the filtered speed
along the bow; a zero (or negative) demand stops the motor and forgets the integral.

Seed speed PID (NAV_TYPE 1), as the thesis' modified PID_v1: every 50 ms on the GPS speed
in km/h, output in ESC servo units 0..90 above neutral (throttle = units / 90), Kp = 5
units per km/h, Ki = Kd = 0 by default, integral clamped to +-SEED_SPD_IMAX = 20 units;
with SEED_SPD_ON = 0 a fixed SEED_THR_FIX (30 %) instead.
"""

import math

import pytest

from mission.wpl import parse_wpl
from mavboat.closed_loop import ClosedLoop
from mavboat.control.speed import SeedSpeedPid, SpeedConditions, SpeedController, voltage_scale, water_speed_for
from mavboat.modes import ModeNumber
from mavboat.parameters import declared_params
from mavboat.state import NavState
from sitl.scenario import parse_scenario
from tests.mavboat.test_guidance_closed_loop import eastward_leg_mission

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

def moving(speed_m_s: float, yaw_rad: float = 0.0, course_rad: float = 0.0) -> NavState:
    """The boat heading ``yaw_rad``, making ``speed_m_s`` over ground along ``course_rad``."""
    velocity = (speed_m_s * math.cos(course_rad), speed_m_s * math.sin(course_rad), 0.0)
    return NavState(0.0, 43.9, 11.4, 0.0, velocity, 0.0, 0.0, yaw_rad, (0.0, 0.0, 0.0), True, True)


def test_at_the_desired_speed_the_throttle_is_the_feed_forward_alone():
    """On the map through (6 %, 0) and (59 %, 1.67 m/s): 0.59 at cruise, 0.06 + 0.53 / 2 at half."""
    assert drive(SpeedController(declared_params()), cruise(), cruise(), 0.1).throttle == pytest.approx(0.59)
    half = drive(SpeedController(declared_params()), cruise() / 2, cruise() / 2, 0.1)
    assert half.throttle == pytest.approx(0.06 + 0.53 / 2)


def test_out_of_a_hold_the_set_point_ramps_at_speed_accel_from_the_speed_the_boat_has():
    """From rest towards 1.39 m/s at 0.5 m/s^2 in 0.1 s steps: 0.05, 0.10, ... 0.5 m/s after 1 s,
    and the full speed after 2.78 s; the feed-forward follows the ramp."""
    c = SpeedController(declared_params())
    outs = [drive(c, 1.39, 0.0, 0.1) for _ in range(10)]
    assert outs[0].terms.setpoint == pytest.approx(0.05)
    assert outs[-1].terms.setpoint == pytest.approx(0.5)
    assert outs[-1].terms.ff == pytest.approx(0.06 + 0.53 * 0.5 / 1.67)
    for _ in range(20):
        last = drive(c, 1.39, 0.0, 0.1)
    assert last.terms.setpoint == pytest.approx(1.39)


def test_the_integral_grows_only_once_the_ramp_is_done_and_near_the_set_point():
    """Boat held at 1.0, asked 1.39: no integral while the set point ramps (8 steps of 0.05),
    none after either (0.39 m/s off, beyond SPEED_I_ERR = 0.3). Held at 1.2: the ramp is done
    after 4 steps, then I grows by 0.3 * 0.19 * 0.1 a step."""
    far = SpeedController(declared_params())
    assert all(drive(far, 1.39, 1.0, 0.1).terms.i == 0.0 for _ in range(20))
    near = SpeedController(declared_params())
    outs = [drive(near, 1.39, 1.2, 0.1) for _ in range(6)]
    assert [o.terms.i for o in outs[:3]] == [0.0, 0.0, 0.0]
    assert outs[-1].terms.i - outs[-2].terms.i == pytest.approx(0.3 * 0.19 * 0.1)


def test_a_held_speed_deficit_integrates_up_to_speed_imax():
    """Asked cruise, making 0.2 m/s less (1 s steps, no ramp left): I += 0.3 * 0.2 a step, up to 30 %."""
    c = SpeedController(declared_params())
    first = drive(c, cruise(), cruise() - 0.2, 1.0)
    assert first.terms.i == pytest.approx(0.3 * 0.2)
    for _ in range(30):
        out = drive(c, cruise(), cruise() - 0.2, 1.0)
    assert out.terms.i == pytest.approx(0.30)


def test_the_throttle_never_goes_below_zero_when_the_boat_is_too_fast():
    assert drive(SpeedController(declared_params()), 0.5, 3.0, 0.1).throttle >= 0.0


def test_a_zero_or_negative_demand_stops_the_motor_and_keeps_the_integral_until_reset():
    """Station keeping asks for less than nothing when pushed past the spot and needs the same
    thrust a moment later: the integral (0.3 * 0.2 * 5 = 0.3) survives the stop; reset forgets it."""
    c = SpeedController(declared_params())
    for _ in range(5):
        drive(c, cruise(), cruise() - 0.2, 1.0)
    assert drive(c, 0.0, 1.0, 0.1).throttle == 0.0
    assert drive(c, -1.0, 1.0, 0.1).throttle == 0.0
    assert drive(c, cruise(), cruise(), 0.0).terms.i == pytest.approx(0.3)
    c.reset()
    assert drive(c, cruise(), cruise(), 0.0).terms.i == 0.0


def test_a_boat_pushed_backwards_counts_a_negative_speed():
    """Bow north, drifting south at 0.2 m/s (station keeping down-current), asked 0.2 m/s: the
    speed is -0.2, the ramp starts from 0 (0.05 after 0.1 s), so the error is 0.25 and P = 0.05."""
    c = SpeedController(declared_params())
    out = c.update(0.2, moving(0.2, yaw_rad=0.0, course_rad=math.pi), 0.1, 0.0)
    assert out.terms.measurement == pytest.approx(-0.2)
    assert out.terms.p == pytest.approx(0.2 * 0.25)


def test_the_speed_is_filtered_with_speed_filt():
    """A step from 1.0 to 1.2 m/s seen over one 0.1 s step moves the filtered speed by 1 - exp(-1/3)."""
    c = SpeedController(declared_params())
    drive(c, 1.0, 1.0, 0.1)
    out = drive(c, 1.0, 1.2, 0.1)
    assert out.terms.measurement == pytest.approx(1.0 + 0.2 * (1.0 - math.exp(-1.0 / 3.0)))


def test_a_new_cruise_pair_changes_the_feed_forward_at_once():
    params = declared_params()
    c = SpeedController(params)
    params.set("CRUISE_THROTTLE", 70.0)
    out = drive(c, params["CRUISE_SPEED"], params["CRUISE_SPEED"], 0.1)
    assert out.terms.ff == pytest.approx(0.70)


def test_the_speed_is_the_ground_speed_from_both_velocity_components():
    out = drive(SpeedController(declared_params()), 1.0, 1.0, 0.1)
    assert out.terms.measurement == pytest.approx(1.0)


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


# --- the feed-forward through the water, on the battery's voltage, in turns -----------------------

def test_the_water_speed_for_a_ground_speed_in_a_current():
    """Bow north making 1.39 m/s over ground: 0.3 m/s from ahead needs 1.69 through the water,
    0.3 from astern 1.09, 0.3 across sqrt(1.39^2 - 0.3^2) = 1.3572; 2 m/s across leaves 0."""
    assert water_speed_for(1.39, 0.0, (-0.3, 0.0)) == pytest.approx(1.69)
    assert water_speed_for(1.39, 0.0, (0.3, 0.0)) == pytest.approx(1.09)
    assert water_speed_for(1.39, 0.0, (0.0, 0.3)) == pytest.approx(1.3572, abs=1e-4)
    assert water_speed_for(1.39, math.pi / 2, (0.0, -0.3)) == pytest.approx(1.69)
    assert water_speed_for(1.0, 0.0, (0.0, 2.0)) == pytest.approx(0.0)


def test_the_feed_forward_is_the_map_at_the_speed_through_the_water():
    """At cruise over ground with 0.3 m/s from ahead the map is read at 1.97 m/s:
    0.06 + 0.53 * 1.97 / 1.67; with no current known, at 1.67 (0.59)."""
    c = SpeedController(declared_params())
    ahead = SpeedConditions(current_ne_m_s=(-0.3, 0.0))
    out = c.update(cruise(), moving(cruise()), 0.1, 0.0, ahead)
    assert out.terms.ff == pytest.approx(0.06 + 0.53 * 1.97 / 1.67)
    assert drive(SpeedController(declared_params()), cruise(), cruise(), 0.1).terms.ff == pytest.approx(0.59)


def test_the_throttle_is_scaled_by_the_reference_over_the_battery_voltage():
    """At cruise the map gives 0.59 for a 25.2 V pack: at 21.0 V, 0.59 * 25.2 / 21.0 = 0.708; below
    MOT_BAT_VOLT_MIN (19.8 V) no further (0.751); no voltage known, or MOT_BAT_VOLT_MAX = 0: 0.59."""
    def throttle(params, volts):
        return SpeedController(params).update(cruise(), moving(cruise()), 0.1, 0.0,
                                              SpeedConditions(battery_voltage_v=volts)).throttle
    assert throttle(declared_params(), 21.0) == pytest.approx(0.59 * 25.2 / 21.0)
    assert throttle(declared_params(), 15.0) == pytest.approx(0.59 * 25.2 / 19.8)
    assert throttle(declared_params(), None) == pytest.approx(0.59)
    assert throttle(params_with(MOT_BAT_VOLT_MAX=0.0), 21.0) == pytest.approx(0.59)
    assert voltage_scale(26.0, 25.2, 19.8) == 1.0


def test_the_battery_voltage_is_filtered():
    """25.2 V, then one 0.1 s step at 20.2 V: the filter (2 s) has moved 5 * (1 - exp(-0.05)) = 0.2439 V."""
    c = SpeedController(declared_params())
    c.update(cruise(), moving(cruise()), 0.1, 0.0, SpeedConditions(battery_voltage_v=25.2))
    out = c.update(cruise(), moving(cruise()), 0.1, 0.0, SpeedConditions(battery_voltage_v=20.2))
    assert out.throttle == pytest.approx(0.59 * 25.2 / (25.2 - 5.0 * (1.0 - math.exp(-0.05))))


def test_at_full_rudder_the_map_is_read_at_the_speed_times_one_plus_speed_turn_ff():
    """Half rudder: 1.67 * (1 + 0.6 * 0.25) = 1.9205 m/s; full rudder: 1.67 * 1.6."""
    def ff(rudder):
        return SpeedController(declared_params()).update(cruise(), moving(cruise()), 0.1, 0.0,
                                                         SpeedConditions(rudder=rudder)).terms.ff
    assert ff(0.5) == pytest.approx(0.06 + 0.53 * 1.15)
    assert ff(-1.0) == pytest.approx(0.06 + 0.53 * 1.6)


def test_the_integral_does_not_grow_in_a_turn():
    """Making 0.2 m/s less than cruise while turning at 0.2 rad/s (beyond 0.15): no integral."""
    c = SpeedController(declared_params())
    turning = moving(cruise() - 0.2)._replace(rates_rad_s=(0.0, 0.0, 0.2))
    assert all(c.update(cruise(), turning, 1.0, 0.0).terms.i == 0.0 for _ in range(5))
    assert c.update(cruise(), moving(cruise() - 0.2), 1.0, 0.0).terms.i == pytest.approx(0.3 * 0.2)


def sail_from_rest(params, volts: float, pack_share: float, seconds: float = 40.0) -> list[float]:
    """A boat whose steady speed is the map's at ``pack_share`` of the thrust voltage (a first-order
    lag of 3 s), sailed from rest towards 1.39 m/s at 20 Hz; its speeds."""
    c = SpeedController(params)
    speed, speeds = 0.0, []
    for _ in range(int(seconds * 20)):
        throttle = c.update(1.39, moving(speed), 0.05, 0.0, SpeedConditions(battery_voltage_v=volts)).throttle
        steady = max(0.0, (throttle * pack_share - 0.06) / 0.53 * 1.67)
        speed += (steady - speed) * 0.05 / 3.0
        speeds.append(speed)
    return speeds


def test_out_of_a_hold_no_overshoot_and_a_weak_pack_holds_the_speed_of_a_full_one():
    """Full pack (25.2 V): never above 1.39 m/s by more than 0.5 %, within 1 % after 15 s. A pack at
    20.2 V giving 20.2 / 25.2 of the thrust voltage: the same (the voltage scaling leaves the integral
    nothing to learn). Without the scaling the weak pack lags 5 % behind at 8 s."""
    full = sail_from_rest(declared_params(), 25.2, 1.0)
    weak = sail_from_rest(declared_params(), 20.2, 20.2 / 25.2)
    unscaled = sail_from_rest(params_with(MOT_BAT_VOLT_MAX=0.0), 20.2, 20.2 / 25.2)
    for speeds in (full, weak):
        assert max(speeds) <= 1.39 * 1.005
        assert all(abs(s - 1.39) <= 0.01 * 1.39 for s in speeds[15 * 20:])
    assert weak == pytest.approx(full, abs=1e-9)
    assert unscaled[8 * 20] < 0.95 * full[8 * 20]


def test_in_the_closed_loop_a_pack_at_20_percent_sails_as_a_full_one(tmp_path):
    """40 m east at 1.39 m/s from rest, calm water, RTK, the pack at 20 % (22.3 V under load): from 5 s
    on the true speed is within 2 % RMS of the set speed and the speed integral stays within 0.02, the
    voltage scaling giving the thrust a full pack's map would (without it the integral has to carry
    0.06 and the boat makes 1.30 m/s at 5 s: the figures of the same run with MOT_BAT_VOLT_MAX = 0).
    The current model is off (NAV_CRAB_TC = 0) so that only the voltage scaling is judged: on the turn
    from rest it learns 0.18 m/s of current that is not there, which the feed-forward follows."""
    scenario = parse_scenario({"gps": {"fix_type": 6}, "battery": {"initial_charge": 0.2}})
    loop = ClosedLoop(tmp_path, scenario=scenario, params={"WP_SPEED": 1.39, "NAV_CRAB_TC": 0.0})
    try:
        loop.wait_ready()
        loop.arm()
        loop.vehicle.mission_service.replace(parse_wpl(eastward_leg_mission(40.0)).mission)
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        start = loop.sim.time_s
        rows = []

        def observe(l: ClosedLoop) -> None:
            truth, terms = l.sim.truth(), l.vehicle.helm.speed_terms
            if l.sim.time_s - start >= 5.0 and terms is not None:
                rows.append((math.hypot(truth.vel_ned_m_s[0], truth.vel_ned_m_s[1]), terms.i))

        loop.observers.append(observe)
        loop.run(25.0, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
        assert loop.vehicle.state.battery.voltage_v < 22.5
        speeds, integrals = zip(*rows)
        assert len(speeds) > 1000
        assert math.sqrt(sum((s / 1.39 - 1.0) ** 2 for s in speeds) / len(speeds)) <= 0.02
        assert max(abs(i) for i in integrals) <= 0.02
    finally:
        loop.close()
