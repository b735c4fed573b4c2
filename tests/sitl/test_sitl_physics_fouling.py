"""A fouled propeller (weed) leaves the boat still although the motor runs."""

from sitl.scenario import parse_scenario
from sitl.simulation import Simulation


def _speed_after(scenario, seconds: float) -> float:
    sim = Simulation(scenario)
    for _ in range(int(seconds / sim.dt_s)):
        sim.step(0.0, 0.6)
    north, east, _ = sim.truth().vel_ned_m_s
    return (north**2 + east**2) ** 0.5


def test_fouled_propeller_stops_the_boat_under_throttle():
    clean = parse_scenario({})
    fouled = parse_scenario({"propeller": {"fouled_from_s": 10.0, "fouled_thrust": 0.0}})
    assert _speed_after(clean, 30.0) > 1.0
    assert _speed_after(fouled, 9.0) > 1.0
    assert _speed_after(fouled, 40.0) < 0.05
