"""The wave's first-order horizontal forces: the long-wave formulas, the hull's response, the
encounter frequency, and a ripple that pushes nothing."""

import math

import numpy as np
import pytest

from sitl.boat import Boat, BoatParams, BoatState, Environment
from sitl.constants import GRAVITY_M_S2
from sitl.hull import CatamaranParams
from sitl.noise import NoiseSource
from sitl.waves import WaveForces, WaveParams

HULL = CatamaranParams()
SEA = WaveParams(height_m=0.08, period_s=1.3, from_rad=0.0)
"""The benchmarks' wave, from the north (travelling south)."""
OMEGA = 2.0 * math.pi / SEA.period_s
K = OMEGA**2 / GRAVITY_M_S2
WATER_ACCEL = OMEGA**2 * 0.5 * SEA.height_m * math.exp(-K * 0.5 * HULL.draft_m)


def _sinc(x: float) -> float:
    return math.sin(x) / x


def _peaks(forces: WaveForces, yaw_rad: float) -> np.ndarray:
    """The largest |X|, |Y|, |N| over two wave periods, boat at the origin."""
    samples = [forces.body_forces(0.0, 0.0, yaw_rad, t) for t in np.arange(0.0, 2 * SEA.period_s, 0.001)]
    return np.max(np.abs(np.array(samples)), axis=0)


def test_head_on_the_wave_surges_the_hull_with_its_displaced_and_added_mass():
    """Bow into the wave: X = (m - X_udot) a_w sinc(k L / 2), no sway, no yaw moment."""
    x, y, n = _peaks(WaveForces(SEA, HULL, 0.3), 0.0)
    expected = (HULL.mass_kg + HULL.surge_added_mass_kg) * WATER_ACCEL * _sinc(0.5 * K * HULL.length_m)
    assert x == pytest.approx(expected, rel=1e-4)
    assert y == pytest.approx(0.0, abs=1e-9) and n == pytest.approx(0.0, abs=1e-9)


def test_abeam_the_wave_sways_the_hull_and_turns_it_not():
    """Beam on: Y = (m - Y_vdot) a_w sinc(k B / 2), no surge, no yaw moment (every section in phase)."""
    x, y, n = _peaks(WaveForces(SEA, HULL, 0.3), math.pi / 2)
    expected = (HULL.mass_kg + HULL.sway_added_mass_kg) * WATER_ACCEL * _sinc(0.5 * K * HULL.beam_m)
    assert y == pytest.approx(expected, rel=1e-4)
    assert x == pytest.approx(0.0, abs=1e-9) and n == pytest.approx(0.0, abs=1e-9)


def test_quartering_the_yaw_moment_is_the_sway_force_along_the_length():
    """At 45 deg the moment is int x f_y(x) dx over the hull, integrated here numerically."""
    yaw = math.radians(45.0)
    relative = SEA.from_rad + math.pi - yaw
    kappa = K * math.cos(relative)
    stations = np.linspace(-0.5 * HULL.length_m, 0.5 * HULL.length_m, 2001)
    per_metre = (HULL.mass_kg + HULL.sway_added_mass_kg) / HULL.length_m * WATER_ACCEL * math.sin(relative)
    per_metre *= _sinc(0.5 * K * HULL.beam_m * math.sin(relative))
    # the moment peaks when the phase at the origin is 0: each section's is then kappa x
    moment = np.trapezoid(stations * per_metre * np.sin(kappa * stations), stations)
    assert _peaks(WaveForces(SEA, HULL, 0.0), yaw)[2] == pytest.approx(abs(moment), rel=1e-3)


def test_the_forces_come_at_the_encounter_frequency():
    """Running into the wave at 1.4 m/s, the surge force oscillates at omega + k U."""
    speed = 1.4
    forces = WaveForces(SEA, HULL, 0.0)
    times = np.arange(0.0, 20.0, 0.001)
    surge = np.array([forces.body_forces(speed * t, 0.0, 0.0, t)[0] for t in times])
    rising = np.flatnonzero((surge[:-1] < 0.0) & (surge[1:] >= 0.0))
    measured_period = float(np.mean(np.diff(times[rising])))
    assert measured_period == pytest.approx(2 * math.pi / (OMEGA + K * speed), rel=1e-3)


def test_adrift_abeam_the_hull_follows_the_waters_orbit():
    """Motor off, beam on to the wave: the hull sways at the wave's period by about the water
    particles' orbit radius at its mean depth (3.8 cm), less what its damping takes (about the
    slow drift the wave's phase moving with the hull gives, a straight line taken out)."""
    boat = Boat(BoatParams(), Environment(waves=SEA), NoiseSource(np.random.default_rng(0)), 0.01,
                BoatState(yaw_rad=math.pi / 2))
    north = []
    for _ in range(2000):
        boat.step(0.0, 0.0)
        north.append(boat.position_ned_m[0])
    times = np.arange(1000, 2000) * 0.01
    settled = np.array(north[1000:]) - np.polyval(np.polyfit(times, north[1000:], 1), times)
    orbit_m = 0.5 * SEA.height_m * math.exp(-K * 0.5 * HULL.draft_m)
    assert 0.7 * orbit_m < 0.5 * np.ptp(settled) < 1.05 * orbit_m
    rising = np.flatnonzero((settled[:-1] < 0.0) & (settled[1:] >= 0.0))
    assert np.mean(np.diff(rising)) * 0.01 == pytest.approx(SEA.period_s, rel=0.03)


def test_a_ripple_pushes_nothing():
    """The calm scenario's 1 cm ripple heels the hull but leaves it where it floats."""
    ripple = WaveParams(height_m=0.01, period_s=1.0, from_rad=1.0)
    assert not WaveForces(ripple, HULL, 0.0).active
    boat = Boat(BoatParams(), Environment(waves=ripple), NoiseSource(np.random.default_rng(0)), 0.01, BoatState())
    for _ in range(500):
        boat.step(0.0, 0.0)
    assert boat.position_ned_m == (0.0, 0.0) and boat.roll_pitch[0] != 0.0
