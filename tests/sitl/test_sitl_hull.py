"""The 3-DOF hull kinetics: energy bookkeeping and the surge decay against its closed form."""

import dataclasses
import math

import numpy as np

from sitl.boat import Boat, BoatParams, BoatState, Environment
from sitl.hull import CatamaranParams, relative_acceleration
from sitl.noise import NoiseSource

HULL = CatamaranParams()


def _kinetic_energy_j(surge: float, sway: float, yaw_rate: float) -> float:
    """1/2 nu^T M nu with M = diag(m - X_udot, m - Y_vdot, I_z - N_rdot), from the parameters."""
    return 0.5 * (
        (HULL.mass_kg + HULL.surge_added_mass_kg) * surge**2
        + (HULL.mass_kg + HULL.sway_added_mass_kg) * sway**2
        + (HULL.yaw_inertia_kg_m2 + HULL.yaw_added_inertia_kg_m2) * yaw_rate**2
    )


def test_coriolis_and_munk_terms_do_no_work() -> None:
    undamped = dataclasses.replace(
        HULL,
        surge_linear_damping_n_s_m=0.0,
        surge_quadratic_damping_n_s2_m2=0.0,
        sway_linear_damping_n_s_m=0.0,
        sway_quadratic_damping_n_s2_m2=0.0,
        yaw_linear_damping_n_m_s=0.0,
        yaw_quadratic_damping_n_m_s2=0.0,
        sway_lift_damping_kg_m=0.0,
        yaw_lift_damping_kg_m=0.0,
    )
    rng = np.random.default_rng(11)
    inertia = (undamped.surge_inertia_kg, undamped.sway_inertia_kg, undamped.total_yaw_inertia_kg_m2)
    for u, v, r in rng.uniform(-3.0, 3.0, size=(100, 3)):
        acceleration = relative_acceleration(undamped, u, v, r, 0.0, 0.0, 0.0)
        power = sum(m * x * a for m, x, a in zip(inertia, (u, v, r), acceleration))
        assert abs(power) < 1e-12
        assert any(abs(a) > 1e-3 for a in acceleration)  # the terms are there, they just do no work


def test_damping_always_removes_energy() -> None:
    rng = np.random.default_rng(12)
    inertia = (HULL.surge_inertia_kg, HULL.sway_inertia_kg, HULL.total_yaw_inertia_kg_m2)
    for u, v, r in rng.uniform(-3.0, 3.0, size=(100, 3)):
        acceleration = relative_acceleration(HULL, u, v, r, 0.0, 0.0, 0.0)
        assert sum(m * x * a for m, x, a in zip(inertia, (u, v, r), acceleration)) < 0.0


def test_no_energy_from_nowhere_with_zero_throttle_and_any_rudder() -> None:
    rng = np.random.default_rng(13)
    for trial in range(12):
        initial = BoatState(
            surge_m_s=rng.uniform(0.0, 3.0), sway_m_s=rng.uniform(-0.5, 0.5), yaw_rate_rad_s=rng.uniform(-2.0, 2.0)
        )
        boat = Boat(BoatParams(), Environment(), NoiseSource(np.random.default_rng(trial)), 0.01, initial)
        energy = _kinetic_energy_j(initial.surge_m_s, initial.sway_m_s, initial.yaw_rate_rad_s)
        rudder = 0.0
        for step in range(1500):
            if step % 50 == 0:
                rudder = rng.uniform(-1.0, 1.0)
            boat.step(rudder, 0.0)
            later = _kinetic_energy_j(*boat.velocity_through_water_m_s, boat.yaw_rate_rad_s)
            assert later <= energy * (1.0 + 1e-12) + 1e-15, f"trial {trial} step {step}"
            energy = later
        assert energy < 0.05 * _kinetic_energy_j(initial.surge_m_s, initial.sway_m_s, initial.yaw_rate_rad_s)


def test_straight_coast_follows_the_closed_form_decay() -> None:
    # M11 u' = -(a u + b u^2)  =>  u(t) = a u0 e^(-a t / M11) / (a + b u0 (1 - e^(-a t / M11)))
    mass = HULL.surge_inertia_kg
    linear, quadratic = HULL.surge_linear_damping_n_s_m, HULL.surge_quadratic_damping_n_s2_m2
    initial_speed = 2.5
    boat = Boat(BoatParams(), Environment(), NoiseSource(np.random.default_rng(0)), 0.01, BoatState(surge_m_s=initial_speed))
    for step in range(1, 1001):
        boat.step(0.0, 0.0)
        decay = math.exp(-linear * step * 0.01 / mass)
        expected = linear * initial_speed * decay / (linear + quadratic * initial_speed * (1.0 - decay))
        assert math.isclose(boat.velocity_through_water_m_s[0], expected, rel_tol=0.01)
    assert boat.velocity_through_water_m_s[1] == 0.0 and boat.yaw_rate_rad_s == 0.0
