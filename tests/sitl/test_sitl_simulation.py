"""The in-process Simulation: clock, determinism, command checks."""

import math

import pytest

from sitl.scenario import SCENARIO_DIR, Scenario, load_scenario
from sitl.simulation import Simulation


def _run(sim: Simulation, steps: int) -> list[tuple[object, ...]]:
    record = []
    for step in range(steps):
        sim.step(math.sin(0.01 * step), 0.6)
        record.append((sim.truth(), sim.imu(), sim.gps(), sim.battery(), sim.rc()))
    return record


def test_time_starts_at_zero_and_advances_one_step_at_a_time() -> None:
    sim = Simulation(Scenario.default())
    assert sim.time_s == 0.0 and sim.imu().time_s == 0.0
    for _ in range(250):
        sim.step(0.0, 0.0)
    assert sim.step_index == 250 and sim.time_s == pytest.approx(2.5) and sim.truth().time_s == sim.time_s


def test_same_seed_gives_the_same_run_bit_for_bit() -> None:
    scenario = load_scenario(SCENARIO_DIR / "current_and_wind.toml")
    assert _run(Simulation(scenario), 600) == _run(Simulation(scenario), 600)


def test_a_different_seed_changes_the_noise() -> None:
    scenario = Scenario.default()
    first = Simulation(scenario)
    second = Simulation(scenario, seed=scenario.seed + 1)
    assert first.imu().gyro_rad_s != second.imu().gyro_rad_s
    assert first.gps().lat_deg != second.gps().lat_deg


def test_the_seed_override_replaces_the_scenario_seed() -> None:
    scenario = Scenario.default()
    assert _run(Simulation(scenario, seed=99), 50) == _run(Simulation(scenario, seed=99), 50)
    assert _run(Simulation(scenario, seed=99), 50) != _run(Simulation(scenario), 50)


def test_getters_do_not_consume_randomness() -> None:
    scenario = Scenario.default()
    quiet, chatty = Simulation(scenario), Simulation(scenario)
    for _ in range(100):
        quiet.step(0.2, 0.5)
        chatty.imu(), chatty.gps(), chatty.truth(), chatty.imu(), chatty.rc()
        chatty.step(0.2, 0.5)
    assert quiet.imu() == chatty.imu() and quiet.truth() == chatty.truth()


@pytest.mark.parametrize("rudder, throttle", [(math.nan, 0.5), (0.0, math.inf)])
def test_non_finite_commands_are_refused(rudder: float, throttle: float) -> None:
    with pytest.raises(ValueError, match="finite"):
        Simulation(Scenario.default()).step(rudder, throttle)


def test_positive_rudder_turns_the_boat_to_starboard() -> None:
    sim = Simulation(Scenario.default())
    for _ in range(300):
        sim.step(0.5, 0.5)
    truth = sim.truth()
    assert truth.yaw_rad > 0.3 and truth.body_rates_rad_s[2] > 0.0 and truth.rudder_rad > 0.0
