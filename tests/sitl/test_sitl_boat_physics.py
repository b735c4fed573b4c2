"""Physics sanity of the whole plant: speed, turns, Nomoto, current, wind and waves."""

import dataclasses
import math

import numpy as np
import pytest

from sitl.boat import Boat, BoatParams, BoatState, Environment
from sitl.constants import AIR_DENSITY_KG_M3, GRAVITY_M_S2, WATER_DENSITY_KG_M3
from sitl.environment import Current, Wind
from sitl.identify import fit_circle, fit_first_order_step, nomoto_fit, steady_run, throttle_for_speed, turning_circle
from sitl.noise import NoiseSource
from sitl.propulsion import esc_duty
from sitl.scenario import Scenario
from sitl.simulation import Simulation
from sitl.waves import WaveParams

PARAMS = BoatParams()
LENGTH_M = PARAMS.hull.length_m


def _bisect(function, low: float, high: float) -> float:  # type: ignore[no-untyped-def]
    for _ in range(100):
        middle = 0.5 * (low + high)
        if (function(low) > 0.0) == (function(middle) > 0.0):
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def _force_balance_speed(throttle: float, battery_voltage: float) -> float:
    """Steady speed from the parameters alone: motor torque = propeller torque, thrust = drag."""
    prop, hull = PARAMS.propulsion, PARAMS.hull
    k = 60.0 / (2.0 * math.pi * prop.motor_kv_rpm_per_v)
    motor_voltage = esc_duty(prop, throttle) * battery_voltage
    diameter, j0 = prop.prop_diameter_m, prop.zero_thrust_advance_ratio

    def shaft_speed(advance: float) -> float:
        def torque_excess(n: float) -> float:
            back_emf = k * 2.0 * math.pi * n
            motor = k * (motor_voltage - back_emf) / prop.motor_resistance_ohm - k * prop.motor_no_load_current_a
            slip = n * n - n * advance / (diameter * j0)
            propeller = WATER_DENSITY_KG_M3 * diameter**5 * prop.torque_coefficient_j0 * slip
            return motor - propeller

        return _bisect(torque_excess, 0.0, prop.motor_kv_rpm_per_v * motor_voltage / 60.0)

    def surge_excess(speed: float) -> float:
        advance = (1.0 - prop.wake_fraction) * speed
        n = shaft_speed(advance)
        slip = n * n - n * advance / (diameter * j0)
        thrust = WATER_DENSITY_KG_M3 * diameter**4 * prop.thrust_coefficient_j0 * slip
        drag = hull.surge_linear_damping_n_s_m * speed + hull.surge_quadratic_damping_n_s2_m2 * speed**2
        return (1.0 - prop.thrust_deduction) * thrust - drag

    return _bisect(surge_excess, 0.0, 6.0)


def test_steady_speed_rises_with_throttle_and_matches_the_force_balance() -> None:
    runs = [steady_run(throttle) for throttle in (0.2, 0.4, 0.6, 0.8, 1.0)]
    speeds = [run.speed_m_s for run in runs]
    assert all(later > earlier for earlier, later in zip(speeds, speeds[1:]))
    for run in runs:
        assert run.speed_m_s == pytest.approx(_force_balance_speed(run.throttle, run.battery_voltage_v), rel=2e-3)
    assert 2.5 <= speeds[-1] <= 3.5  # the brief's plausible top speed


def test_a_flat_battery_makes_the_same_throttle_slower() -> None:
    assert steady_run(0.6, battery_charge=0.2).speed_m_s < 0.95 * steady_run(0.6).speed_m_s


@pytest.fixture(scope="module")
def approach_throttles() -> dict[float, float]:
    return {speed: throttle_for_speed(speed) for speed in (0.8, 1.39)}


@pytest.mark.parametrize("approach_speed", [0.8, 1.39])
def test_full_rudder_turning_circle_is_two_to_four_hull_lengths(
    approach_throttles: dict[float, float], approach_speed: float
) -> None:
    turn = turning_circle(approach_throttles[approach_speed], 45.0)
    assert 2.0 * LENGTH_M <= turn.diameter_m <= 4.0 * LENGTH_M
    # A steady turn's track radius is U / r exactly; only the fit and the 0.01 s step differ.
    assert turn.diameter_m == pytest.approx(turn.kinematic_diameter_m, rel=0.01)
    assert turn.yaw_rate_rad_s > 0.0 and 0.0 < turn.drift_deg < 25.0


def test_more_rudder_turns_tighter(approach_throttles: dict[float, float]) -> None:
    diameters = [turning_circle(approach_throttles[1.39], angle).diameter_m for angle in (10.0, 20.0, 30.0, 45.0)]
    assert all(later < earlier for earlier, later in zip(diameters, diameters[1:]))


@pytest.mark.parametrize("approach_speed", [0.8, 1.39])
def test_nomoto_model_predicts_a_moderate_turn(approach_throttles: dict[float, float], approach_speed: float) -> None:
    throttle = approach_throttles[approach_speed]
    fit = nomoto_fit(throttle, step_deg=5.0)
    assert fit.gain_per_s > 0.0 and 0.05 < fit.time_constant_s < 2.0
    turn = turning_circle(throttle, 10.0)
    predicted = 2.0 * turn.speed_m_s / (fit.gain_per_s * math.radians(10.0))
    # Linear Nomoto ignores the quadratic yaw damping and the speed lost in the turn,
    # which grow with rudder angle: at 10 deg they change the circle by several percent.
    assert turn.diameter_m == pytest.approx(predicted, rel=0.15)


def test_nomoto_gain_grows_with_speed(approach_throttles: dict[float, float]) -> None:
    slow, fast = (nomoto_fit(approach_throttles[speed]) for speed in (0.8, 1.39))
    assert fast.gain_per_s > 1.5 * slow.gain_per_s


def test_boat_is_directionally_stable_after_a_rudder_pulse() -> None:
    boat = Boat(PARAMS, Environment(), NoiseSource(np.random.default_rng(0)), 0.01, BoatState(surge_m_s=1.4))
    for step in range(3000):
        boat.step(0.5 if step < 100 else 0.0, 0.5)
    assert abs(boat.yaw_rate_rad_s) < 1e-4


def test_fit_helpers_recover_known_answers() -> None:
    angles = np.linspace(0.0, 2.0 * math.pi, 50, endpoint=False)
    centre_n, centre_e, radius = fit_circle(np.column_stack([3.0 + 1.5 * np.cos(angles), -2.0 + 1.5 * np.sin(angles)]))
    assert (centre_n, centre_e, radius) == pytest.approx((3.0, -2.0, 1.5))
    time_s = np.linspace(0.01, 5.0, 500)
    gain, time_constant, residual = fit_first_order_step(time_s, 2.0 * 0.1 * (1.0 - np.exp(-time_s / 0.4)), 0.1)
    assert (gain, time_constant) == pytest.approx((2.0, 0.4), rel=1e-4) and residual < 1e-6


def test_current_carries_a_stopped_boat_at_its_speed_and_direction() -> None:
    current = Current(speed_m_s=0.3, toward_rad=math.radians(60.0))
    scenario = dataclasses.replace(Scenario.default(), current=current, waves=WaveParams())
    sim = Simulation(scenario)
    assert sim.truth().vel_ned_m_s == (0.0, 0.0, 0.0)  # held still over ground at time 0
    for _ in range(6000):
        sim.step(0.0, 0.0)
    north, east, _ = sim.truth().vel_ned_m_s
    assert math.hypot(north, east) == pytest.approx(0.3, rel=0.005)
    assert math.degrees(math.atan2(east, north)) == pytest.approx(60.0, abs=0.5)


def test_head_wind_pushes_the_boat_astern_at_the_force_balance_speed() -> None:
    wind = Wind(speed_m_s=6.0, from_rad=0.0)
    boat = Boat(PARAMS, Environment(wind=wind), NoiseSource(np.random.default_rng(0)), 0.01)
    for _ in range(6000):
        boat.step(0.0, 0.0)
    north, east = boat.velocity_ned_m_s
    hull, windage = PARAMS.hull, PARAMS.windage
    # 1/2 rho_air A_F C_X (V - s)^2 = X_u s + X_uu s^2, solved for the drift speed s.
    drift = _bisect(
        lambda s: 0.5 * AIR_DENSITY_KG_M3 * windage.frontal_area_m2 * windage.surge_coefficient * (6.0 - s) ** 2
        - (hull.surge_linear_damping_n_s_m * s + hull.surge_quadratic_damping_n_s2_m2 * s * s),
        0.0,
        6.0,
    )
    assert -north == pytest.approx(drift, rel=0.01) and abs(east) < 1e-9


def test_beam_wind_pushes_the_boat_downwind() -> None:
    wind = Wind(speed_m_s=6.0, from_rad=0.0)
    boat = Boat(PARAMS, Environment(wind=wind), NoiseSource(np.random.default_rng(0)), 0.01, BoatState(yaw_rad=math.pi / 2))
    for _ in range(6000):
        boat.step(0.0, 0.0)
    north, east = boat.position_ned_m
    assert -north > 0.95 * math.hypot(north, east) and -north > 3.0
    hull, windage = PARAMS.hull, PARAMS.windage
    hull_only = _bisect(
        lambda s: 0.5 * AIR_DENSITY_KG_M3 * windage.lateral_area_m2 * windage.sway_coefficient * (6.0 - s) ** 2
        - (hull.sway_linear_damping_n_s_m * s + hull.sway_quadratic_damping_n_s2_m2 * s * s),
        0.0,
        6.0,
    )
    # The rudder blade adds lateral drag, so the boat drifts a little slower than the hull alone.
    assert 0.7 * hull_only < -boat.velocity_ned_m_s[0] <= hull_only


def test_gusts_vary_the_drift_but_not_its_mean_direction() -> None:
    boat = Boat(PARAMS, Environment(wind=Wind(5.0, 0.0, 1.5)), NoiseSource(np.random.default_rng(4)), 0.01)
    speeds = []
    for _ in range(6000):
        boat.step(0.0, 0.0)
        speeds.append(-boat.velocity_ned_m_s[0])
    assert np.std(speeds[2000:]) > 0.005 and np.mean(speeds[2000:]) > 0.0


def _steady_amplitude(sea: WaveParams, heading_rad: float, index: int) -> float:
    boat = Boat(PARAMS, Environment(waves=sea), NoiseSource(np.random.default_rng(0)), 0.01, BoatState(yaw_rad=heading_rad))
    angles = []
    for _ in range(3000):
        boat.step(0.0, 0.0)
        angles.append(boat.roll_pitch[index])
    return max(abs(angle) for angle in angles[2000:])


def _oscillator_amplitude(sea: WaveParams, size_m: float, period_s: float, damping: float) -> float:
    omega = 2.0 * math.pi / sea.period_s
    k = omega**2 / GRAVITY_M_S2
    forcing = 0.5 * sea.height_m * k * math.sin(0.5 * k * size_m) / (0.5 * k * size_m)
    ratio = omega / (2.0 * math.pi / period_s)
    return forcing / math.sqrt((1.0 - ratio**2) ** 2 + (2.0 * damping * ratio) ** 2)


def test_beam_waves_roll_the_boat_as_a_driven_oscillator() -> None:
    sea = WaveParams(height_m=0.02, period_s=1.2, from_rad=math.pi / 2)
    response = PARAMS.roll_pitch
    expected = _oscillator_amplitude(sea, PARAMS.hull.beam_m, response.roll_period_s, response.roll_damping_ratio)
    assert _steady_amplitude(sea, 0.0, 0) == pytest.approx(expected, rel=0.03)
    assert _steady_amplitude(sea, 0.0, 1) < 1e-9


def test_head_waves_pitch_the_boat_with_length_averaging() -> None:
    sea = WaveParams(height_m=0.02, period_s=0.9, from_rad=0.0)
    response = PARAMS.roll_pitch
    expected = _oscillator_amplitude(sea, LENGTH_M, response.pitch_period_s, response.pitch_damping_ratio)
    assert _steady_amplitude(sea, 0.0, 1) == pytest.approx(expected, rel=0.03)
    assert _steady_amplitude(sea, 0.0, 0) < 1e-9


def test_flat_water_keeps_the_boat_level() -> None:
    assert _steady_amplitude(WaveParams(), 0.3, 0) == 0.0
