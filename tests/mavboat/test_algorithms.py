"""EST_TYPE and NAV_TYPE choose the algorithms: at once while disarmed, refused while armed."""

import math

import pytest

from mavboat.algorithms import build_estimator, build_guidance_control
from mavboat.control.speed import SeedSpeedPid, SpeedController
from mavboat.control.steering import HeadingController, SeedRudderPid
from mavboat.closed_loop import ClosedLoop
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mavboat.navigation.line_of_sight import LineOfSightNavigator
from mavboat.navigation.seed import SeedNavigator
from mavboat.parameters import declared_params
from mavboat.state import GpsFix
from mission.files import load_mission_file
from tests.e2e.boat import ROOT
from tests.mavboat.harness import Bench

SYDNEY = (-33.7952, 150.9983)
"""Declination about +12.6 deg (WMM 2025): far from the thesis' fixed +2."""


def fix_at(lat_deg: float, lon_deg: float) -> GpsFix:
    return GpsFix(1.0, lat_deg, lon_deg, 10.0, (0.0, 0.0, 0.0), 3, 10, 1.0, 1.5)


@pytest.fixture
def bench(tmp_path):
    b = Bench(tmp_path)
    yield b
    b.close()


def param_set(bench: Bench, name: str, value: float) -> float:
    """PARAM_SET from the ground station; the value the vehicle echoes."""
    bench.send(mavlink.MAVLink_param_set_message(1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_INT8))
    echo = bench.receive("PARAM_VALUE", condition=lambda m: m.param_id == name)
    assert echo is not None
    return echo.param_value


def test_est_type_1_takes_the_theses_fixed_declination_wherever_the_boat_is():
    params = declared_params()
    ours = build_estimator(params)
    params.set("EST_TYPE", 1, persist=False)
    theirs = build_estimator(params)
    for estimator in (ours, theirs):
        estimator.on_gps(fix_at(*SYDNEY))
    assert math.degrees(ours.declination_rad) == pytest.approx(12.6, abs=0.5)
    assert math.degrees(theirs.declination_rad) == pytest.approx(2.0)


def test_nav_type_picks_the_navigator_and_both_controllers_together():
    params = declared_params()
    ours = build_guidance_control(params)
    params.set("NAV_TYPE", 1, persist=False)
    theirs = build_guidance_control(params)
    assert (type(ours.navigator), type(ours.heading), type(ours.speed)) == (
        LineOfSightNavigator, HeadingController, SpeedController)
    assert (type(theirs.navigator), type(theirs.heading), type(theirs.speed)) == (
        SeedNavigator, SeedRudderPid, SeedSpeedPid)
    assert ours.keeps_station_at_holds and not theirs.keeps_station_at_holds


def test_a_disarmed_switch_takes_effect_at_once(bench):
    bench.run(1.0)
    assert param_set(bench, "EST_TYPE", 1) == 1
    assert param_set(bench, "NAV_TYPE", 1) == 1
    bench.run(0.5)
    assert math.degrees(bench.vehicle.algorithms.estimator.declination_rad) == pytest.approx(2.0)
    assert isinstance(bench.vehicle.helm.navigator, SeedNavigator)


def test_an_armed_switch_is_refused_with_the_reason_and_the_value_stands(bench):
    bench.run(3.0)
    assert bench.vehicle.arming.arm() is None
    estimator = bench.vehicle.algorithms.estimator
    for name in ("EST_TYPE", "NAV_TYPE"):
        assert param_set(bench, name, 1) == 0
        text = bench.receive("STATUSTEXT", condition=lambda m, n=name: n in m.text)
        assert text is not None and "disarm" in text.text
    assert bench.vehicle.params["EST_TYPE"] == 0 and bench.vehicle.params["NAV_TYPE"] == 0
    assert bench.vehicle.algorithms.estimator is estimator
    assert isinstance(bench.vehicle.helm.navigator, LineOfSightNavigator)


def test_the_theses_estimation_and_navigation_sail_the_first_legs_end_to_end(tmp_path):
    loop = ClosedLoop(tmp_path, params={"EST_TYPE": 1, "NAV_TYPE": 1})
    try:
        loop.vehicle.mission_service.replace(
            load_mission_file(ROOT / "mission" / "examples" / "lake_vicchio.waypoints").mission)
        loop.wait_ready()
        loop.arm()
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        loop.run(150.0, until=lambda l: "Reached waypoint #2" in " ".join(l.texts()))
        texts = loop.texts()
        assert "Reached waypoint #1" in " ".join(texts) and "Reached waypoint #2" in " ".join(texts)
        assert math.degrees(loop.vehicle.algorithms.estimator.declination_rad) == pytest.approx(2.0)
    finally:
        loop.close()
