"""The compass at every place: the simulator's field against the World Magnetic Model, the gate
that must take the real field anywhere on Earth, true heading at rest, and a turn at 71 N.

The estimator is fed the simulator's own IMU samples (``sitl.Simulation``), so the field, the
iron, the waves and the boat's turns are the physics', and judged against its truth.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from estimators.declination import declination_rad, geomagnetic_field
from estimators.seed_attitude import SeedAttitudeConfig, SeedAttitudeEstimator
from sitl.simulation import DT_S, Simulation
from tests.places.places import PLACES, SYDNEY, TITICACA, UTQIAGVIK, VICTORIA, Place

DECIMAL_YEAR = 2026.0
"""The default scenario's magnetic epoch."""
IDS = [place.name for place in PLACES]


def _simulation(place: Place, heading_deg: float = 0.0) -> Simulation:
    scenario = place.scenario()
    start = dataclasses.replace(scenario.start, heading_rad=math.radians(heading_deg))
    return Simulation(dataclasses.replace(scenario, start=start), seed=3)


def _wrapped_deg(angle_rad: float) -> float:
    return math.degrees(math.remainder(angle_rad, 2.0 * math.pi))


@pytest.mark.parametrize("place", PLACES, ids=IDS)
def test_the_simulator_s_field_is_the_world_magnetic_model_s(place):
    expected = geomagnetic_field(place.lat_deg, place.lon_deg, place.alt_m, DECIMAL_YEAR)
    field = np.array(_simulation(place).earth_field_ned_t)
    assert field == pytest.approx(expected.field_ned_t, abs=1e-12)
    assert math.atan2(field[1], field[0]) == pytest.approx(expected.declination_rad, abs=1e-9)


@pytest.mark.parametrize("place", PLACES, ids=IDS)
def test_the_compass_takes_the_field_at_every_place_and_gates_around_it(place):
    sim = _simulation(place)
    samples = []
    for _ in range(200):
        samples.append(sim.imu())
        sim.step(0.0, 0.0)
    total_t = geomagnetic_field(place.lat_deg, place.lon_deg, place.alt_m, DECIMAL_YEAR).total_t
    estimator = SeedAttitudeEstimator()
    before = [estimator.update(s.accel_m_s2, s.gyro_rad_s, s.mag_t, DT_S, 0.0) for s in samples[:100]]
    estimator.expect_field(total_t)
    after = [estimator.update(s.accel_m_s2, s.gyro_rad_s, s.mag_t, DT_S, 0.0) for s in samples[100:]]
    assert all(e.mag_accepted for e in before + after) and after[-1].healthy
    last = samples[-1]
    for factor in (0.75, 1.25):  # a field a quarter off the expected one is a disturbance here
        disturbed = tuple(component * factor for component in last.mag_t)
        assert not estimator.update(last.accel_m_s2, last.gyro_rad_s, disturbed, DT_S, 0.0).mag_accepted


@pytest.mark.parametrize("place", (SYDNEY, TITICACA, VICTORIA, UTQIAGVIK), ids=lambda place: place.name)
def test_the_seed_s_fixed_gate_refuses_the_real_field_far_from_italy(place):
    """Why the gate follows the place: the seed's bounds (38.5-53.7 uT, 55 uT an axis) were Italy's."""
    sample = _simulation(place).imu()
    seed = SeedAttitudeEstimator(SeedAttitudeConfig(mag_gate_field_t=None))
    assert not seed.update(sample.accel_m_s2, sample.gyro_rad_s, sample.mag_t, DT_S, 0.0).mag_accepted


@pytest.mark.parametrize("place", PLACES, ids=IDS)
def test_true_heading_at_rest_is_the_boat_s_at_every_place(place):
    sim = _simulation(place, heading_deg=30.0)
    declination = declination_rad(place.lat_deg, place.lon_deg, place.alt_m, DECIMAL_YEAR)
    estimator = SeedAttitudeEstimator()
    errors = []
    for step in range(1000):
        sample = sim.imu()
        estimate = estimator.update(sample.accel_m_s2, sample.gyro_rad_s, sample.mag_t, DT_S, declination)
        if step >= 500:
            errors.append(_wrapped_deg(estimate.yaw_rad - sim.truth().yaw_rad))
        sim.step(0.0, 0.0)
    assert abs(np.mean(errors)) < 1.0  # the declination's sign and size are right here
    assert np.max(np.abs(errors)) < 3.0


def turn_heading_errors_deg(place: Place, velocity_known: bool,
                            config: SeedAttitudeConfig | None = None) -> np.ndarray:
    """Heading error (estimate - truth) through 40 s of a steady turn near cruise speed, after 10 s;
    ``velocity_known``: each GPS fix's velocity (10 Hz) passed to the filter."""
    sim = _simulation(place)
    declination = declination_rad(place.lat_deg, place.lon_deg, place.alt_m, DECIMAL_YEAR)
    estimator = SeedAttitudeEstimator(config)
    errors = []
    for step in range(5000):
        sample = sim.imu()
        fix = sim.gps()
        if velocity_known and fix is not None:
            estimator.set_ground_velocity(fix.vel_ned_m_s[:2])
        estimate = estimator.update(sample.accel_m_s2, sample.gyro_rad_s, sample.mag_t, DT_S, declination)
        if step >= 1000:
            errors.append(_wrapped_deg(estimate.yaw_rad - sim.truth().yaw_rad))
        sim.step(0.5 if step >= 300 else 0.0, 0.6)
    return np.array(errors)


def test_at_71_north_a_turn_keeps_the_compass_when_the_filter_knows_the_velocity():
    """The turn tilts the accelerometer's vertical; where the field dips 81 deg that tilt becomes a
    heading error six times its size, unless the centripetal acceleration is taken out first."""
    blind = turn_heading_errors_deg(UTQIAGVIK, velocity_known=False)
    told = turn_heading_errors_deg(UTQIAGVIK, velocity_known=True)
    assert np.sqrt(np.mean(blind**2)) > 20.0  # 33 deg RMS: in the closed loop the boat spins
    assert np.sqrt(np.mean(told**2)) < 8.0  # 5.4 deg RMS: mostly the GPS velocity's 0.15 s latency in the turn
    like_the_seed = SeedAttitudeConfig(centripetal_correction=False)
    assert np.array_equal(turn_heading_errors_deg(UTQIAGVIK, velocity_known=True, config=like_the_seed), blind)


def test_the_expected_field_and_the_field_a_gate_was_set_for_must_be_fields():
    with pytest.raises(ValueError, match="expected field"):
        SeedAttitudeEstimator().expect_field(math.nan)
    with pytest.raises(ValueError, match="mag_gate_field_t"):
        SeedAttitudeConfig(mag_gate_field_t=0.0)
