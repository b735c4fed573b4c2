"""A mission across the 180th meridian, recorded as ``mavboat sitl`` records one, then plotted.

The map must be the metres-scale square the boat sailed, continuous across the meridian (a
track from 179.9998 to -179.9998 is 43 m long, not 360 degrees wide), east to the right and
north up; the figures of merit must be those of a 160 m square, judged by the truth.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from mission.geodesy import distance_m
from mavboat.closed_loop import ClosedLoop
from mavboat.logs.recorder import RunRecorder
from mavboat.logs.run_data import load_run
from mavboat.logs.run_folder import SIMULATOR_LOG_NAME
from mavboat.mavlink import mavlink
from mavboat.metrics import compute_metrics
from mavboat.modes import ModeNumber
from mavboat.plot import plot_log, track_map
from sitl.hil import SITL_COMPONENT_ID, TRUTH_PERIOD_STEPS, truth_messages
from sitl.tlog import LINK_TRUTH, SimulatorLog
from tests.places.places import ACCEPTANCE_RADIUS_M, LEG_M, TAVEUNI

SQUARE_M = 4 * LEG_M


def record_square(place, folder) -> None:
    """Sail ``place``'s square in the closed loop, the vehicle's logs and the simulator's truth in ``folder``."""
    loop = ClosedLoop(folder / "state", scenario=place.scenario())
    run = folder / "run"
    run.mkdir()
    anchor_unix_s = time.time()
    recorder = RunRecorder(run, lambda: anchor_unix_s + loop.vehicle.clock.now_s(), {"test": "places"})
    recorder.attach(loop.vehicle)
    truth_log = SimulatorLog(run / SIMULATOR_LOG_NAME, anchor_unix_s, 1 << 26)
    simulator = mavlink.MAVLink(None, srcSystem=1, srcComponent=SITL_COMPONENT_ID)

    def publish_truth(each: ClosedLoop) -> None:
        if each.sim.step_index % TRUTH_PERIOD_STEPS == 0:
            truth_log.record(each.sim.time_s, LINK_TRUTH, [bytes(m.pack(simulator)) for m in truth_messages(each.sim)])

    loop.observers.append(publish_truth)
    try:
        loop.vehicle.mission_service.replace(place.mission())
        loop.wait_ready()
        loop.arm()
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        loop.run(240.0, until=lambda each: each.vehicle.state.mode.number != ModeNumber.AUTO)
        loop.run(3.0)
    finally:
        recorder.close()
        truth_log.close()
        loop.close()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Taveuni's square: the first leg goes east over the meridian, the third comes back west."""
    folder = tmp_path_factory.mktemp("antimeridian")
    record_square(TAVEUNI, folder)
    return folder / "run"


def test_the_track_crosses_the_meridian_both_ways(recorded):
    track = load_run(recorded).track_true
    assert np.any(track.lon_deg > 179.9995) and np.any(track.lon_deg < -179.9995)


def test_the_map_is_the_sailed_square_in_metres_continuous_across_the_meridian(recorded):
    run = load_run(recorded)
    figure = track_map(run)
    ax = figure.axes[0]
    (x_low, x_high), (y_low, y_high) = ax.get_xlim(), ax.get_ylim()
    assert -30.0 < x_low < 0.0 and LEG_M < x_high < LEG_M + 30.0  # not +-20 000 km
    assert y_low < 0.0 and LEG_M < y_high
    (track,) = [line for line in ax.get_lines() if line.get_label() == "off the legs"]
    east, north = track.get_data()
    assert np.max(np.hypot(np.diff(east), np.diff(north))) < 1.0  # no jump from one side of the world to the other
    # east to the right, north up: the track passes each corner where the mission put it
    for north_m, east_m in ((0.0, LEG_M), (LEG_M, LEG_M), (LEG_M, 0.0)):
        assert np.min(np.hypot(east - east_m, north - north_m)) < ACCEPTANCE_RADIUS_M + 4.0


def test_the_figures_of_merit_are_a_small_square_s(recorded):
    metrics = compute_metrics(load_run(recorded))
    assert metrics.position_source == "truth"
    assert SQUARE_M - 10.0 < metrics.distance_m < SQUARE_M + 40.0
    assert [visit.seq for visit in metrics.waypoint_visits] == [1, 2, 3, 4]
    assert all(visit.closest_m < ACCEPTANCE_RADIUS_M + 4.0 for visit in metrics.waypoint_visits)  # + GPS error
    assert metrics.cross_track_rms_m < 2.5
    assert metrics.position_estimate_error_rms_m < 4.0  # the GPS's own error, not a trip round the world


def test_mavboat_plot_draws_every_figure_of_the_run(recorded, tmp_path):
    result = plot_log(recorded, tmp_path)
    assert {"track", "heading", "speed", "estimator"} <= set(result.figures)
    assert all(path.stat().st_size > 10_000 for path in result.figures.values())
    home = result.metrics.waypoint_visits[-1].target  # the way home ends where the boat was armed
    assert distance_m(home, TAVEUNI.home) < 5.0
