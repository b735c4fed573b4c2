"""The seed's Lake Vicchio mission sailed in the closed loop: A-B-C-D x 5 with holds, then home."""

import math
import os

import pytest

from mission.files import load_mission_file
from mission.geodesy import GeoPoint, distance_m
from mission.items import MissionType
from mavboat.modes import ModeNumber
from mavboat.closed_loop import ClosedLoop

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "mission", "examples", "lake_vicchio.waypoints")


class Recorder:
    """Keeps status texts and MISSION_ITEM_REACHED events with sim time and the true position."""

    def __init__(self, loop: ClosedLoop) -> None:
        self.loop = loop
        self.texts: list[tuple[float, str]] = []
        self.reached: list[tuple[float, int, GeoPoint]] = []
        loop.vehicle.router.taps.append(self._on_message)

    def _on_message(self, direction, ep, msg, frame) -> None:
        if direction != "out":
            return
        if msg.get_type() == "STATUSTEXT":
            self.texts.append((self.loop.sim.time_s, msg.text))
        elif msg.get_type() == "MISSION_ITEM_REACHED":
            truth = self.loop.sim.truth()
            self.reached.append((self.loop.sim.time_s, msg.seq, GeoPoint(truth.lat_deg, truth.lon_deg)))


def sail(tmp_path, params=None, limit_s=900.0):
    loop = ClosedLoop(tmp_path, params=params)
    mission = load_mission_file(EXAMPLE).mission
    loop.vehicle.mission_service.replace(mission)
    loop.wait_ready()
    loop.run(2.0)
    loop.arm()
    recorder = Recorder(loop)
    assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
    closest: dict[int, float] = {}

    def track(l):
        out = l.vehicle.missions.last
        if out is None or out.leg is None:
            return
        truth = l.sim.truth()
        d = distance_m(GeoPoint(truth.lat_deg, truth.lon_deg), out.leg.target)
        closest[out.current_seq] = min(closest.get(out.current_seq, math.inf), d)

    loop.observers.append(track)
    loop.run(limit_s, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
    return loop, mission, recorder, closest


def test_default_navigator_sails_every_cycle_in_order_holds_and_returns_home(tmp_path):
    loop, mission, recorder, closest = sail(tmp_path)
    try:
        assert loop.vehicle.state.mode.number == ModeNumber.LOITER  # MIS_DONE_BEHAVE 1: keep station at home
        reached = [seq for _, seq, _ in recorder.reached]
        assert reached == [1, 2, 3, 4] * 5 + [6]
        texts = [t for _, t in recorder.texts]
        assert texts.count("Mission complete") == 1
        # the hold: each waypoint's "hold" announcement comes 5 s before its reached event
        holds = [t for t, text in recorder.texts if text.endswith("Hold for 5 seconds")]
        reached_times = [t for t, seq, _ in recorder.reached if seq in (1, 2, 3, 4)]
        assert len(holds) == 20
        assert all(abs((r - h) - 5.0) < 0.05 for h, r in zip(holds, reached_times))
        # every reach is real: the true boat was within the radius plus GPS error of the point
        for _, seq, where in recorder.reached:
            if seq in (1, 2, 3, 4):
                assert distance_m(where, mission.items[seq].position) < mission.items[seq].param2 + 5.0
        home = loop.vehicle.state.home
        truth = loop.sim.truth()
        assert distance_m(GeoPoint(truth.lat_deg, truth.lon_deg), GeoPoint(home.lat_deg, home.lon_deg)) < 6.0
    finally:
        loop.close()


def test_mission_restart_resets_the_cycle_counters(tmp_path):
    loop = ClosedLoop(tmp_path, params={"MIS_RESTART": 1})
    try:
        loop.vehicle.mission_service.replace(load_mission_file(EXAMPLE).mission)
        loop.wait_ready()
        loop.arm()
        recorder = Recorder(loop)
        loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test")
        loop.run(150)
        loop.vehicle.modes.set_mode(ModeNumber.HOLD, "test")
        loop.run(2)
        first = len(recorder.reached)
        loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test")
        loop.run(30)
        assert first >= 5
        assert recorder.reached[first][1] == 1  # restarted at A
    finally:
        loop.close()
