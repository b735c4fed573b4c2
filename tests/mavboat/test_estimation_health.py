"""mavboat's estimator in the closed loop, against the simulator's truth: heading on the legs beside
the thesis', a GPS glitch refused and announced, a GPS loss reported, the variance of an outage."""

import dataclasses
import math
from datetime import datetime, timezone

import pytest

from mavboat.closed_loop import ClosedLoop
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mavboat.services.reports import ekf_status_report
from estimators.declination import decimal_year
from mission.builders import cycle_mission
from mission.geodesy import GeoPoint, LocalFrame
from sitl.environment import Wind
from sitl.scenario import Scenario, StartPose
from sitl.waves import WaveParams

CALM = Scenario.default()
VICCHIO = (43.936445, 11.465400)
SYDNEY = (-33.7952, 150.9983)
UTQIAGVIK = (71.29, -156.78)
# the motor's field per ampere in the default world, as a throttle ramp measures it (benchmarks/estimation.py)
COMPASS_MOT = {"COMPASS_MOT_X": -1.5, "COMPASS_MOT_Y": 0.5, "COMPASS_MOT_Z": -2.0, "COMPASS_MOTCT": 2}


def sail(tmp_path, scenario, seconds, est_type=0, home=VICCHIO, observe=None):
    """Sail a 40 m square at 5 km/h around ``home`` for ``seconds``; ``observe(loop, frame)`` after each step."""
    frame = LocalFrame(*home)
    corners = [frame.to_latlon(n, e) for n, e in ((0.0, 40.0), (40.0, 40.0), (40.0, 0.0), (0.0, 0.0))]
    start = StartPose(home[0], home[1], 0.0, 0.0)
    loop = ClosedLoop(tmp_path / f"boat{est_type}", scenario=dataclasses.replace(scenario, start=start),
                      params={"EST_TYPE": est_type, "WP_SPEED": 5.0 / 3.6, "FS_GPS_ENABLE": 0, **COMPASS_MOT})
    loop.vehicle.mission_service.replace(cycle_mission(GeoPoint(*home), corners, 5, 0.0, 2.0))
    loop.wait_ready(60.0)
    loop.arm()
    loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test")
    if observe is not None:
        loop.observers.append(lambda l: observe(l, frame))
    loop.run(seconds)
    loop.close()
    return loop


def heading_rms_on_legs_deg(tmp_path, est_type, home, scenario=CALM):
    errors = []

    def observe(loop, frame):
        nav, truth = loop.vehicle.state.nav, loop.sim.truth()
        last = loop.vehicle.missions.last
        if nav is not None and last is not None and last.leg is not None:
            errors.append(math.degrees(math.remainder(nav.yaw_rad - truth.yaw_rad, 2 * math.pi)))

    sail(tmp_path, scenario, 100.0, est_type, home, observe)
    return math.sqrt(sum(e * e for e in errors) / len(errors))


@pytest.mark.parametrize("home", [VICCHIO, SYDNEY], ids=["vicchio", "sydney"])
def test_in_calm_water_the_heading_is_within_a_degree_on_the_legs_where_the_thesis_is_not(tmp_path, home):
    """Motor running, 5 km/h, turns at each corner: mavboat's estimate within 1 deg RMS of the truth
    (compared at each physics step, so a 20 ms old estimate in a turn counts against it); the
    thesis' filters, in the same world, several degrees off."""
    assert heading_rms_on_legs_deg(tmp_path, 0, home) <= 1.0
    assert heading_rms_on_legs_deg(tmp_path, 1, home) > 3.0


def test_a_20_m_glitch_for_10_s_moves_the_estimate_less_than_3_m_and_is_announced(tmp_path):
    glitch = dataclasses.replace(CALM, gps=dataclasses.replace(
        CALM.gps, glitch_from_s=40.0, glitch_until_s=50.0, glitch_offset_ne_m=(20.0, 0.0)))
    offsets, flags = {}, []

    def observe(loop, frame):
        nav, truth = loop.vehicle.state.nav, loop.sim.truth()
        if nav is None:
            return
        north, east = frame.to_ne(nav.lat_deg, nav.lon_deg)
        true_north, true_east = frame.to_ne(truth.lat_deg, truth.lon_deg)
        offsets[round(truth.time_s, 2)] = (north - true_north, east - true_east)
        if 41.0 < truth.time_s < 49.0:
            flags.append(ekf_status_report(loop.vehicle.algorithms.estimator.status(truth.time_s)).flags)

    loop = sail(tmp_path, glitch, 55.0, observe=observe)
    before = offsets[39.9]
    moved = max(math.dist(offset, before) for time_s, offset in offsets.items() if 40.0 <= time_s <= 52.0)
    assert moved < 3.0
    assert all(f & mavlink.EKF_GPS_GLITCHING for f in flags)
    assert [text for time_s, text in loop.announced if "glitch" in text] == ["GPS glitch: position refused",
                                                                            "GPS glitch cleared"]


def test_a_lost_gps_is_reported_within_a_second_and_the_variance_grows_with_the_error(tmp_path):
    """Lost at 40 s: the position is no longer trusted, the SYS_STATUS GPS bit and EKF_STATUS_REPORT's
    absolute position flag drop within 1 s; 10 s on, the reported standard deviation has grown
    to within a factor of 2.5 of the true error (per axis)."""
    outage = dataclasses.replace(CALM, gps=dataclasses.replace(CALM.gps, lost_from_s=40.0, lost_until_s=60.0))
    seen = {}

    def observe(loop, frame):
        time_s = loop.sim.time_s
        status = loop.vehicle.algorithms.estimator.status(time_s)
        flags = ekf_status_report(status).flags
        if time_s >= 40.0 and "lost" not in seen and not loop.vehicle.state.health.gps \
                and not flags & mavlink.EKF_POS_HORIZ_ABS:
            seen["lost"] = time_s
        if abs(time_s - 39.0) < 0.005 or abs(time_s - 50.0) < 0.005:
            nav, truth = loop.vehicle.state.nav, loop.sim.truth()
            north, east = frame.to_ne(nav.lat_deg, nav.lon_deg)
            true_north, true_east = frame.to_ne(truth.lat_deg, truth.lon_deg)
            seen[round(time_s)] = (math.hypot(north - true_north, east - true_east) / math.sqrt(2.0),
                                   math.sqrt(status.position_variance_m2))

    sail(tmp_path, outage, 52.0, observe=observe)
    assert seen["lost"] - 40.0 <= 1.0
    (_, sd_before), (error, sd) = seen[39], seen[50]
    assert sd > 2.0 * sd_before
    assert 1 / 2.5 < error / sd < 2.5


@pytest.mark.slow
@pytest.mark.parametrize("waves", [False, True], ids=["calm", "waves"])
def test_at_71_n_the_heading_is_within_a_degree_calm_and_a_degree_and_a_half_in_waves(tmp_path, waves):
    """Utqiagvik, dip 81 deg: a tilt error misleads the compass 6 times over. In today's field (at
    71 N the declination moves 0.5 deg a year), calm, then an 8 cm, 1.3 s sea with 4 m/s of wind
    (which swings the boat before it is armed): within 1.0 and 1.5 deg RMS on the legs."""
    scenario = dataclasses.replace(CALM, mag=dataclasses.replace(
        CALM.mag, decimal_year=decimal_year(datetime.now(timezone.utc))))
    if waves:
        scenario = dataclasses.replace(scenario, waves=WaveParams(0.08, 1.3, math.radians(315.0)),
                                       wind=Wind(4.0, math.radians(315.0), 1.0))
    assert heading_rms_on_legs_deg(tmp_path, 0, UTQIAGVIK, scenario) <= (1.5 if waves else 1.0)
