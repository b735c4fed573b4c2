"""GPS error statistics, correlation time, latency, cadence and outages."""

import dataclasses
import math

import numpy as np
import pytest

from sitl.geodesy import LocalFrame
from sitl.gps import FIX_TYPE_3D, FIX_TYPE_NO_FIX, FIX_TYPE_RTK_FIXED, GpsParams, GpsReceiver
from sitl.noise import NoiseSource
from sitl.scenario import Scenario, ScenarioError, parse_scenario
from sitl.simulation import Simulation
from sitl.waves import WaveParams

FRAME = LocalFrame(43.936445, 11.4654, 190.0)
DT = 0.01
FIX_PERIOD = 0.1


def _errors(params: GpsParams, fixes: int, seed: int = 2) -> np.ndarray:
    """North/east/down position errors (m) of fixes of a receiver that never moves."""
    noise = NoiseSource(np.random.default_rng(seed))
    receiver = GpsReceiver(params, FRAME, DT, FIX_PERIOD, noise.normals(3))
    receiver.record(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
    errors = []
    for index in range(fixes):
        fix = receiver.fix(index * FIX_PERIOD, noise.normals(GpsReceiver.NOISE_DRAWS))
        errors.append(FRAME.to_local(fix.lat_deg, fix.lon_deg, fix.alt_m))
    return np.array(errors)


def test_position_error_has_the_configured_spread() -> None:
    params = GpsParams(horizontal_sigma_m=2.1, vertical_sigma_m=3.0, white_sigma_m=0.3, correlation_time_s=3.0)
    errors = _errors(params, 60000)
    horizontal = math.hypot(2.1, 0.3)
    assert errors[:, 0].std() == pytest.approx(horizontal, rel=0.05)
    assert errors[:, 1].std() == pytest.approx(horizontal, rel=0.05)
    assert errors[:, 2].std() == pytest.approx(math.hypot(3.0, 0.3), rel=0.05)
    assert np.abs(errors.mean(axis=0)).max() < 0.15


@pytest.mark.parametrize("correlation_time_s", [2.0, 10.0])
def test_wander_decorrelates_with_the_configured_time_constant(correlation_time_s: float) -> None:
    params = GpsParams(white_sigma_m=0.0, correlation_time_s=correlation_time_s)
    north = _errors(params, 80000)[:, 0]
    lag = round(correlation_time_s / FIX_PERIOD)
    centred = north - north.mean()
    autocorrelation = float(centred[:-lag] @ centred[lag:] / (centred @ centred))
    estimated_tau = -lag * FIX_PERIOD / math.log(autocorrelation)
    assert estimated_tau == pytest.approx(correlation_time_s, rel=0.15)


def test_velocity_noise_has_the_configured_spread() -> None:
    params = GpsParams(velocity_sigma_m_s=0.07)
    noise = NoiseSource(np.random.default_rng(5))
    receiver = GpsReceiver(params, FRAME, DT, FIX_PERIOD, noise.normals(3))
    receiver.record(0.0, 0.0, 0.0, (1.0, -0.5, 0.0))
    velocities = np.array([receiver.fix(i * FIX_PERIOD, noise.normals(10)).vel_ned_m_s for i in range(20000)])
    assert np.allclose(velocities.mean(axis=0), (1.0, -0.5, 0.0), atol=0.003)
    assert np.allclose(velocities.std(axis=0), 0.07, rtol=0.05)


def _noise_free_scenario(**gps_changes: object) -> Scenario:
    gps = GpsParams(
        horizontal_sigma_m=0.0, vertical_sigma_m=0.0, white_sigma_m=0.0, velocity_sigma_m_s=0.0, latency_jitter_s=0.0
    )
    return dataclasses.replace(Scenario.default(), waves=WaveParams(), gps=dataclasses.replace(gps, **gps_changes))


def test_fixes_report_the_truth_of_latency_seconds_ago() -> None:
    sim = Simulation(_noise_free_scenario(latency_s=0.2))
    history = {}
    checked = 0
    for _ in range(1500):
        sim.step(0.3, 0.8)
        truth = sim.truth()
        history[sim.step_index] = (truth.north_m, truth.east_m, truth.vel_ned_m_s)
        fix = sim.gps()
        if fix is not None and sim.step_index > 100:
            north, east, _ = sim.frame.to_local(fix.lat_deg, fix.lon_deg, fix.alt_m)
            old_north, old_east, old_velocity = history[sim.step_index - 20]
            assert (north, east) == pytest.approx((old_north, old_east), abs=1e-6)
            assert fix.vel_ned_m_s == pytest.approx(old_velocity, abs=1e-12)
            current_north, current_east, _ = history[sim.step_index]
            assert math.hypot(current_north - north, current_east - east) > 0.3  # it really is old
            checked += 1
    assert checked > 100


def test_fixes_come_every_tenth_step_at_10_hz() -> None:
    sim = Simulation(Scenario.default())
    due = [sim.gps() is not None]
    for _ in range(99):
        sim.step(0.0, 0.0)
        due.append(sim.gps() is not None)
    assert [index for index, is_due in enumerate(due) if is_due] == list(range(0, 100, 10))


def test_outage_reports_no_fix_between_the_scenario_times() -> None:
    sim = Simulation(_noise_free_scenario(lost_from_s=1.0, lost_until_s=2.0))
    kinds = {}
    for _ in range(300):
        sim.step(0.0, 0.0)
        fix = sim.gps()
        if fix is not None:
            kinds[round(sim.time_s, 2)] = fix
    assert all(fix.fix_type == FIX_TYPE_3D for time_s, fix in kinds.items() if time_s < 1.0 or time_s >= 2.0)
    lost = [fix for time_s, fix in kinds.items() if 1.0 <= time_s < 2.0]
    assert len(lost) == 10
    assert all(fix.fix_type == FIX_TYPE_NO_FIX and fix.satellites == 0 and math.isnan(fix.lat_deg) for fix in lost)


@pytest.mark.parametrize(
    "lost_from_s, lost_until_s, expected",
    [(None, None, [False, False]), (None, 5.0, [True, False]), (5.0, None, [False, True]), (1.0, 5.0, [True, False])],
)
def test_outage_window_edges(lost_from_s: float | None, lost_until_s: float | None, expected: list[bool]) -> None:
    params = GpsParams(lost_from_s=lost_from_s, lost_until_s=lost_until_s)
    assert [params.is_lost(3.0), params.is_lost(7.0)] == expected


def test_rtk_fixed_scenario_reports_fix_type_6_with_centimetre_errors() -> None:
    params = parse_scenario({"gps": {"fix_type": 6}}).gps
    assert params.fix_type == FIX_TYPE_RTK_FIXED
    noise = NoiseSource(np.random.default_rng(3))
    receiver = GpsReceiver(params, FRAME, DT, FIX_PERIOD, noise.normals(3))
    receiver.record(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
    fixes = [receiver.fix(i * FIX_PERIOD, noise.normals(GpsReceiver.NOISE_DRAWS)) for i in range(2000)]
    assert {fix.fix_type for fix in fixes} == {FIX_TYPE_RTK_FIXED}
    horizontal = np.array([FRAME.to_local(f.lat_deg, f.lon_deg, f.alt_m)[:2] for f in fixes])
    assert np.abs(horizontal).max() < 0.06


def test_rtk_fixed_scenario_keeps_the_keys_it_gives() -> None:
    params = parse_scenario({"gps": {"fix_type": 6, "horizontal_sigma_m": 0.03}}).gps
    assert params.horizontal_sigma_m == 0.03
    assert params.white_sigma_m == 0.005
    assert parse_scenario({}).gps.fix_type == FIX_TYPE_3D


def test_a_glitch_shifts_the_reported_positions_by_its_offset_with_a_healthy_fix():
    """[gps] glitch_from_s = 10, glitch_until_s = 20, glitch_offset_m = [20, -5]: fixes inside
    the window are 20 m north and 5 m west of the same receiver's without it (same noise draws);
    the fix stays 3D; outside the window nothing changes."""
    glitching = parse_scenario({"gps": {"glitch_from_s": 10.0, "glitch_until_s": 20.0,
                                        "glitch_offset_m": [20.0, -5.0]}}).gps
    assert (glitching.glitch_from_s, glitching.glitch_until_s, glitching.glitch_offset_ne_m) == (10.0, 20.0, (20.0, -5.0))
    clean = GpsReceiver(GpsParams(), FRAME, DT, FIX_PERIOD, [0.0, 0.0, 0.0])
    shifted = GpsReceiver(glitching, FRAME, DT, FIX_PERIOD, [0.0, 0.0, 0.0])
    for receiver in (clean, shifted):
        receiver.record(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))
    noise = [0.1] * 10
    for time_s, offset in ((9.9, (0.0, 0.0)), (10.0, (20.0, -5.0)), (19.9, (20.0, -5.0)), (20.0, (0.0, 0.0))):
        a, b = clean.fix(time_s, noise), shifted.fix(time_s, noise)
        assert b.fix_type == FIX_TYPE_3D
        north_a, east_a, _ = FRAME.to_local(a.lat_deg, a.lon_deg, a.alt_m)
        north_b, east_b, _ = FRAME.to_local(b.lat_deg, b.lon_deg, b.alt_m)
        assert (north_b - north_a, east_b - east_a) == pytest.approx(offset, abs=1e-6), time_s


def test_a_glitch_that_ends_before_it_starts_is_refused():
    with pytest.raises(ScenarioError, match="glitch_until_s"):
        parse_scenario({"gps": {"glitch_from_s": 10.0, "glitch_until_s": 5.0}})
    with pytest.raises(ScenarioError, match="glitch_offset_m"):
        parse_scenario({"gps": {"glitch_offset_m": [1.0]}})
