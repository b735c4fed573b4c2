"""IMU and magnetometer statistics against their settings and the World Magnetic Model."""

import dataclasses
import math

import numpy as np
import pytest
from pygeomag import GeoMag

from sitl.constants import GRAVITY_M_S2
from sitl.imu import ImuParams, InertialSensors, isa_pressure_pa
from sitl.magnetometer import MagnetometerParams
from sitl.scenario import Scenario
from sitl.simulation import Simulation
from sitl.waves import WaveParams

BIAS_RAD_S = (math.radians(0.4), math.radians(-0.3), math.radians(0.25))


def _flat_scenario(**changes: object) -> Scenario:
    return dataclasses.replace(Scenario.default(), waves=WaveParams(), **changes)


def _samples(sim: Simulation, steps: int, rudder: float = 0.0, throttle: float = 0.0) -> dict[str, np.ndarray]:
    accel, gyro, mag = [], [], []
    for _ in range(steps):
        sim.step(rudder, throttle)
        reading = sim.imu()
        accel.append(reading.accel_m_s2)
        gyro.append(reading.gyro_rad_s)
        mag.append(reading.mag_t)
    return {"accel": np.array(accel), "gyro": np.array(gyro), "mag": np.array(mag)}


@pytest.fixture(scope="module")
def at_rest() -> dict[str, np.ndarray]:
    imu = ImuParams(gyro_bias_rad_s=BIAS_RAD_S, gyro_bias_walk_rad_s_per_rt_s=0.0)
    mag = MagnetometerParams(motor_t_per_a=(0.0, 0.0, 0.0))
    return _samples(Simulation(_flat_scenario(imu=imu, mag=mag)), 20000)


def test_gyro_at_rest_reads_its_bias_with_the_configured_noise(at_rest: dict[str, np.ndarray]) -> None:
    sigma = ImuParams().gyro_noise_rad_s
    gyro = at_rest["gyro"]
    assert np.allclose(gyro.mean(axis=0), BIAS_RAD_S, atol=4.0 * sigma / math.sqrt(len(gyro)))
    assert np.allclose(gyro.std(axis=0), sigma, rtol=0.03)


def test_accelerometer_at_rest_and_level_reads_minus_g_on_z(at_rest: dict[str, np.ndarray]) -> None:
    sigma = ImuParams().accel_noise_m_s2
    accel = at_rest["accel"]
    assert np.allclose(accel.mean(axis=0), (0.0, 0.0, -GRAVITY_M_S2), atol=4.0 * sigma / math.sqrt(len(accel)))
    assert np.allclose(accel.std(axis=0), sigma, rtol=0.03)


def test_gyro_bias_walks_with_the_configured_random_walk() -> None:
    params = ImuParams()
    sensors = InertialSensors(params, 0.01)
    rng = np.random.default_rng(8)
    biases = []
    for _ in range(20000):
        sensors.sample((0.0, 0.0, -GRAVITY_M_S2), (0.0, 0.0, 0.0), isa_pressure_pa(0.0), rng.standard_normal(10).tolist())
        biases.append(sensors.gyro_bias_rad_s)
    increments = np.diff(np.array(biases), axis=0)
    expected = params.gyro_bias_walk_rad_s_per_rt_s * math.sqrt(0.01)
    assert np.allclose(increments.std(axis=0), expected, rtol=0.03)


def test_accelerometer_sees_the_centripetal_acceleration_of_a_turn() -> None:
    sim = Simulation(_flat_scenario())
    for _ in range(4000):
        sim.step(1.0, 0.5)
    rows = []
    for _ in range(200):
        sim.step(1.0, 0.5)
        truth = sim.truth()
        drift = math.atan2(-truth.sway_m_s, truth.surge_m_s)
        centripetal = truth.speed_through_water_m_s * truth.body_rates_rad_s[2]
        rows.append((*sim.imu().accel_m_s2[:2], *truth.specific_force_m_s2[:2], centripetal, drift))
    measured_x, measured_y, true_x, true_y, centripetal, drift = np.array(rows).mean(axis=0)
    # In a steady turn the only horizontal acceleration is U r toward the centre, which lies
    # 90 deg from the velocity: in body axes (U r sin(drift), U r cos(drift)).
    assert centripetal > 0.3 and drift > 0.0
    assert (true_x, true_y) == pytest.approx((centripetal * math.sin(drift), centripetal * math.cos(drift)), rel=0.01)
    assert (measured_x, measured_y) == pytest.approx((true_x, true_y), rel=0.05)


def test_waves_heel_the_boat_and_the_accelerometer_sees_it() -> None:
    waves = WaveParams(height_m=0.06, period_s=1.3, from_rad=math.pi / 2)
    sim = Simulation(dataclasses.replace(Scenario.default(), waves=waves))
    rolls, lateral, sway_accel = [], [], []
    previous = sim.truth()
    for _ in range(2000):
        sim.step(0.0, 0.0)
        truth = sim.truth()
        rolls.append(truth.roll_rad)
        lateral.append(sim.imu().accel_m_s2[1])
        accel_n, accel_e = ((now - then) / 0.01 for now, then in zip(truth.vel_ned_m_s[:2], previous.vel_ned_m_s[:2]))
        sway_accel.append(-math.sin(truth.yaw_rad) * accel_n + math.cos(truth.yaw_rad) * accel_e)
        previous = truth
    assert math.degrees(max(np.abs(rolls[1000:]))) > 2.0
    # Heeled to starboard, the y axis dips below the horizon: specific force -g sin(roll) on y;
    # the wave also sways the hull, whose lateral acceleration the accelerometer adds.
    heel = -GRAVITY_M_S2 * np.sin(rolls[1000:])
    design = np.column_stack([heel, sway_accel[1000:]])
    (heel_gain, sway_gain), *_ = np.linalg.lstsq(design, np.array(lateral[1000:]), rcond=None)
    assert np.std(sway_accel[1000:]) > 0.2
    assert heel_gain == pytest.approx(1.0, abs=0.05) and sway_gain == pytest.approx(1.0, abs=0.05)


def _wmm(lat_deg: float, lon_deg: float, alt_m: float, year: float):  # type: ignore[no-untyped-def]
    return GeoMag().calculate(glat=lat_deg, glon=lon_deg, alt=alt_m / 1000.0, time=year)


def test_magnetometer_magnitude_inclination_and_heading_match_the_wmm(at_rest: dict[str, np.ndarray]) -> None:
    start = Scenario.default().start
    model = _wmm(start.lat_deg, start.lon_deg, start.alt_m, 2026.0)
    mag = at_rest["mag"].mean(axis=0)
    horizontal = math.hypot(mag[0], mag[1])
    reference = Simulation(_flat_scenario()).earth_field_ned_t
    assert np.array(reference) * 1e9 == pytest.approx((model.x, model.y, model.z), rel=1e-9)
    assert np.linalg.norm(mag) * 1e9 == pytest.approx(model.f, rel=1e-3)
    assert math.degrees(math.atan2(mag[2], horizontal)) == pytest.approx(model.i, abs=0.1)
    # Level and pointing north, the field's horizontal part points declination east of the bow.
    assert math.degrees(math.atan2(mag[1], mag[0])) == pytest.approx(model.d, abs=0.1)


def test_magnetometer_heading_follows_the_boat_heading() -> None:
    start = Scenario.default().start
    declination = math.radians(_wmm(start.lat_deg, start.lon_deg, start.alt_m, 2026.0).d)
    heading = math.radians(-120.0)
    scenario = _flat_scenario(start=dataclasses.replace(start, heading_rad=heading))
    mag = _samples(Simulation(scenario), 500)["mag"].mean(axis=0)
    magnetic_heading = math.atan2(-mag[1], mag[0])
    assert math.degrees(math.remainder(magnetic_heading + declination - heading, 2 * math.pi)) == pytest.approx(0.0, abs=0.3)


def test_hard_iron_soft_iron_and_motor_field_are_applied() -> None:
    hard_iron = (12e-6, -8e-6, 25e-6)
    soft_iron = ((1.05, 0.02, 0.0), (0.02, 0.95, 0.01), (0.0, 0.01, 1.0))
    motor = (3e-7, -1e-7, 4e-7)
    clean = _samples(Simulation(_flat_scenario(mag=MagnetometerParams(motor_t_per_a=(0.0, 0.0, 0.0)))), 500)["mag"]
    dirty_params = MagnetometerParams(hard_iron_t=hard_iron, soft_iron=soft_iron, motor_t_per_a=motor)
    sim = Simulation(_flat_scenario(mag=dirty_params))
    dirty = _samples(sim, 500)["mag"]
    current = sim.battery().current_a
    expected = np.array(soft_iron) @ clean.mean(axis=0) + hard_iron + current * np.array(motor)
    assert np.allclose(dirty.mean(axis=0), expected, atol=3e-8)


def test_motor_field_grows_with_battery_current() -> None:
    motor = (3e-7, -1e-7, 4e-7)
    scenario = _flat_scenario(start=dataclasses.replace(Scenario.default().start, heading_rad=0.0))
    idle_sim = Simulation(dataclasses.replace(scenario, mag=MagnetometerParams(motor_t_per_a=motor)))
    idle = _samples(idle_sim, 300)["mag"].mean(axis=0)
    idle_current = idle_sim.battery().current_a
    busy_sim = Simulation(dataclasses.replace(scenario, mag=MagnetometerParams(motor_t_per_a=motor)))
    busy = _samples(busy_sim, 300, throttle=1.0)["mag"][-100:].mean(axis=0)
    busy_current = busy_sim.battery().current_a
    assert busy_current > 5.0
    assert np.allclose(busy - idle, (busy_current - idle_current) * np.array(motor), atol=1e-7)


def test_barometer_reads_the_standard_atmosphere_at_the_lake() -> None:
    sim = Simulation(_flat_scenario())
    pressures = []
    for _ in range(2000):
        sim.step(0.0, 0.0)
        pressures.append(sim.imu().pressure_pa)
    assert np.mean(pressures) == pytest.approx(101325.0 * (1 - 0.0065 * 190.0 / 288.15) ** 5.25588, abs=1.0)
    assert np.std(pressures) == pytest.approx(ImuParams().pressure_noise_pa, rel=0.1)
    assert isa_pressure_pa(0.0) == 101325.0
