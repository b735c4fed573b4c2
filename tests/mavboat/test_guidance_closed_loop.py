"""Guidance and control in the closed loop, judged by the simulator's truth with an RTK-grade GPS
(so that the figures are the controller's own, not the receiver's wander)."""

import math

import numpy as np

from mission.geodesy import LocalFrame
from mission.wpl import parse_wpl
from mavboat.closed_loop import ClosedLoop
from mavboat.metrics import cross_track_m
from mavboat.modes import ModeNumber
from sitl.scenario import parse_scenario

HOME = (43.936445, 11.465400)
RTK_BEAM_CURRENT = {"current": {"speed_m_s": 0.3, "toward_deg": 0.0}, "gps": {"fix_type": 6}}


def eastward_leg_mission(length_m: float) -> str:
    end = LocalFrame(*HOME).to_latlon(0.0, length_m)
    return ("QGC WPL 110\n"
            f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t0\t1\n"
            f"1\t0\t3\t16\t0\t2\t0\t0\t{end.lat_deg:.8f}\t{end.lon_deg:.8f}\t0\t1\n")


def test_a_beam_current_leaves_no_steady_cross_track_error(tmp_path):
    """60 m east at 5 km/h with 0.3 m/s of current from the south (12 deg of crab needed): once the
    boat has turned from north onto the leg and settled (15 s), the true track stays within
    0.25 m of the leg, 0.12 m RMS (it sails it with about 0.12 m at most and 0.07 m RMS)."""
    loop = ClosedLoop(tmp_path, scenario=parse_scenario(RTK_BEAM_CURRENT), params={"WP_SPEED": 1.39})
    try:
        loop.wait_ready()
        loop.arm()
        mission = parse_wpl(eastward_leg_mission(60.0)).mission
        loop.vehicle.mission_service.replace(mission)
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        start = loop.sim.time_s
        track = []
        loop.observers.append(
            lambda l: track.append((l.sim.time_s - start, l.sim.truth().lat_deg, l.sim.truth().lon_deg)))
        loop.run(60.0, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
        data = np.array([row for row in track if row[0] >= 15.0])
        east_m = LocalFrame(*HOME).to_ne(data[-1, 1], data[-1, 2])[1]
        leg = mission.items[0].position, mission.items[1].position
        error = cross_track_m(data[:, 1], data[:, 2], *leg)
        assert east_m > 55.0  # it sailed the leg
        assert np.abs(error).max() < 0.25 and math.sqrt(np.mean(error**2)) < 0.12
    finally:
        loop.close()


def test_loiter_holds_the_spot_in_a_current_without_circling(tmp_path):
    """LOITER for 3 minutes in 0.3 m/s of current: within 1.5 m of the true spot 95 % of the time,
    and the bow turns less than one full turn (it holds into the current, it does not circle)."""
    loop = ClosedLoop(tmp_path, scenario=parse_scenario(RTK_BEAM_CURRENT))
    try:
        loop.wait_ready()
        loop.arm()
        spot = loop.sim.truth()
        assert loop.vehicle.modes.set_mode(ModeNumber.LOITER, "test") is None
        frame = LocalFrame(spot.lat_deg, spot.lon_deg)
        distances, yaw = [], []

        def observe(l: ClosedLoop) -> None:
            truth = l.sim.truth()
            distances.append(math.hypot(*frame.to_ne(truth.lat_deg, truth.lon_deg)))
            yaw.append(truth.yaw_rad)

        loop.observers.append(observe)
        loop.run(180.0)
        inside = np.mean(np.array(distances[3000:]) <= 1.5)  # after the first 30 s (turning into the current)
        turned = np.abs(np.sum(np.diff(np.unwrap(yaw[3000:]))))
        assert inside >= 0.95
        assert turned < 2 * math.pi
    finally:
        loop.close()


def test_a_hold_at_a_corner_ends_on_the_next_legs_line_with_the_bow_along_it(tmp_path):
    """10 m north, a 5 s hold, then east (a 90 deg corner), RTK in calm water: the hold is kept on
    the next leg's line, so when the leg east begins the boat is within 0.5 m of it (true) with
    the bow within 25 deg of east; holding with the motor stopped it began that leg about 70 deg off."""
    loop = ClosedLoop(tmp_path, scenario=parse_scenario({"gps": {"fix_type": 6}}), params={"WP_SPEED": 1.39})
    try:
        loop.wait_ready()
        loop.arm()
        frame = LocalFrame(*HOME)
        corner, end = frame.to_latlon(10.0, 0.0), frame.to_latlon(10.0, 15.0)
        mission = parse_wpl("QGC WPL 110\n"
                            f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]:.8f}\t{HOME[1]:.8f}\t0\t1\n"
                            f"1\t0\t3\t16\t5\t2\t0\t0\t{corner.lat_deg:.8f}\t{corner.lon_deg:.8f}\t0\t1\n"
                            f"2\t0\t3\t16\t0\t2\t0\t0\t{end.lat_deg:.8f}\t{end.lon_deg:.8f}\t0\t1\n").mission
        loop.vehicle.mission_service.replace(mission)
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        loop.run(40.0, until=lambda l: l.vehicle.missions.last is not None and l.vehicle.missions.last.current_seq == 2)
        truth = loop.sim.truth()
        assert loop.vehicle.missions.last.current_seq == 2
        error = cross_track_m(np.array([truth.lat_deg]), np.array([truth.lon_deg]), corner, end)[0]
        assert abs(error) < 0.5
        assert abs(math.degrees(math.remainder(truth.yaw_rad - math.pi / 2, math.tau))) < 25.0
    finally:
        loop.close()
