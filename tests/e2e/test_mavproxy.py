"""MAVProxy, started and typed at as a user would, against ``mavboat sitl``.

One boat and one MAVProxy for the module (a session at the console); each test is one thing
a user does. What the boat really does is read from the simulator's truth stream.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.e2e.boat import Boat, MavProxy, north_east_m, off_heading_chords_rad, unwrapped_yaw_change_rad, wrap_pi

pytestmark = pytest.mark.e2e

SPEEDUP = 3.0
PARAM_FETCH_LIMIT_S = 5.0
"""Detection to "Received N parameters": about 2 s when the FTP open is NAKed, 10 s or more when ignored."""
THROTTLE_PWM = 1800
STARBOARD_PWM = 1650
MOVING_SPEED_M_S = 0.5
STOPPED_SPEED_M_S = 0.2
HOLD_STOP_WITHIN_S = 15.0
STRAIGHT_RUN_S = 4.0
TURN_S = 4.0
POSITION_ERROR_M = 8.0
"""Reported against true position: under 4 sigma of the simulated GPS (2.1 m horizontal)."""
DISPLACEMENT_MIN_M = 8.0
"""The drive (a straight run, then a turn) moves the boat about 10 m."""
DISPLACEMENT_ERROR_M = 4.0
"""Reported against true displacement over the drive (about 25 s): the simulated GPS error, 2.1 m with a
120 s correlation time, wanders about 1.4 m per axis in that time; a stuck position would be off by 8 m+."""
CELL_VOLTS_RANGE = (3.0, 4.25)
"""A lithium cell from flat to full; the simulated pack is 6S."""
CELLS = 6
_NUMBER = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"


@dataclass
class Session:
    """The running pair and what MAVProxy printed while connecting."""

    boat: Boat
    proxy: MavProxy
    detected_s: float
    parameters_s: float
    parameter_count: int


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Session]:
    workdir: Path = tmp_path_factory.mktemp("mavproxy")
    boat = Boat(workdir, speedup=SPEEDUP)
    proxy = None
    try:
        proxy = MavProxy(boat.gcs_port, workdir)
        proxy.expect(r"Detected vehicle 1:1", timeout_s=20.0)
        detected_s = time.monotonic()
        count = int(proxy.expect(r"Received (\d+) parameters", timeout_s=20.0).group(1))
        yield Session(boat, proxy, detected_s, time.monotonic(), count)
    finally:
        if proxy is not None:
            proxy.close()
        boat.stop()


def status_fields(proxy: MavProxy, message: str) -> dict[str, float]:
    """``status MESSAGE`` on the console, its numeric fields parsed."""
    proxy.send(f"status {message}")
    body = proxy.expect(rf"\b{message} \{{(.*)\}}", timeout_s=5.0).group(1)
    return {key: float(value) for key, value in re.findall(rf"(\w+) : ({_NUMBER})(?=,|$)", body)}


def reported_and_true_position(session: Session) -> tuple[tuple[float, float], tuple[float, float]]:
    """(lat, lon) in degrees as MAVProxy last heard it in GLOBAL_POSITION_INT, and the truth then."""
    position = status_fields(session.proxy, "GLOBAL_POSITION_INT")
    now = session.boat.truth.latest()
    return (position["lat"] * 1e-7, position["lon"] * 1e-7), (now.lat_deg, now.lon_deg)


def test_detects_the_boat_and_names_rover_modes(session: Session) -> None:
    transcript = "\n".join(session.proxy.transcript)
    assert "Mode MANUAL" in transcript
    assert "MANUAL>" in transcript
    heartbeat = status_fields(session.proxy, "HEARTBEAT")
    assert heartbeat["type"] == 11 and heartbeat["autopilot"] == 3  # SURFACE_BOAT, ARDUPILOTMEGA


def test_parameter_download_is_quick_and_complete(session: Session) -> None:
    assert session.parameters_s - session.detected_s < PARAM_FETCH_LIMIT_S
    proxy = session.proxy
    proxy.send("param fetch")
    proxy.expect(r"Requested parameter list")
    assert int(proxy.expect(r"Received (\d+) parameters", timeout_s=PARAM_FETCH_LIMIT_S * 2).group(1)) == (
        session.parameter_count)


def test_param_set_reaches_the_boat(session: Session) -> None:
    proxy = session.proxy
    proxy.send("param show RC_OVERRIDE_TIME")
    before = float(proxy.expect(rf"\bRC_OVERRIDE_TIME\s+({_NUMBER})").group(1))
    assert before == pytest.approx(3.0)  # ArduPilot's default, which the boat declares
    proxy.send("param set RC_OVERRIDE_TIME 5")
    # MAVProxy queues the set and updates its table only from the boat's PARAM_VALUE echo.
    deadline = time.monotonic() + 5.0
    shown = before
    while shown != pytest.approx(5.0) and time.monotonic() < deadline:
        time.sleep(0.2)
        proxy.send("param show RC_OVERRIDE_TIME")
        shown = float(proxy.expect(rf"\bRC_OVERRIDE_TIME\s+({_NUMBER})").group(1))
    assert shown == pytest.approx(5.0)
    # And read back from the boat itself.
    proxy.send("param fetch RC_OVERRIDE_TIME")
    assert float(proxy.expect(rf"RC_OVERRIDE_TIME = ({_NUMBER})").group(1)) == pytest.approx(5.0)


def test_drive_in_manual_with_rc_overrides_then_hold(session: Session) -> None:
    proxy, truth = session.proxy, session.boat.truth
    wall = session.boat.wall_s

    proxy.send("mode hold")
    proxy.expect(r"Mode HOLD")
    start_reported, start_true = reported_and_true_position(session)
    proxy.send("arm throttle")
    proxy.expect(r"\bARMED\b")
    proxy.send("mode manual")
    proxy.expect(r"Mode MANUAL")

    proxy.send(f"rc 3 {THROTTLE_PWM}")
    moving = truth.wait_for(lambda s: s.speed_m_s > MOVING_SPEED_M_S, wall(10.0), "the boat under way")
    straight_end = truth.wait_sim_s(STRAIGHT_RUN_S, wall(STRAIGHT_RUN_S)).time_s
    straight = truth.between(moving.time_s, straight_end)
    assert abs(unwrapped_yaw_change_rad(straight)) < math.radians(5.0)
    assert off_heading_chords_rad(straight, 0.5, math.radians(10.0)) == []
    north, east = north_east_m(straight[0].lat_deg, straight[0].lon_deg, straight[-1].lat_deg, straight[-1].lon_deg)
    assert math.hypot(north, east) > MOVING_SPEED_M_S * STRAIGHT_RUN_S

    proxy.send(f"rc 1 {STARBOARD_PWM}")
    turn_start = truth.latest().time_s
    turn_end = truth.wait_sim_s(TURN_S, wall(TURN_S)).time_s
    turn = truth.between(turn_start + 0.5, turn_end)  # after the rudder has moved
    assert unwrapped_yaw_change_rad(turn) > math.radians(45.0)  # clockwise: to starboard
    assert all(s.speed_m_s > MOVING_SPEED_M_S for s in turn)
    assert off_heading_chords_rad(turn, 0.4, math.radians(20.0)) == []

    proxy.send("mode hold")
    proxy.expect(r"Mode HOLD")
    hold_start = truth.latest().time_s
    stopped = truth.wait_for(lambda s: s.speed_m_s < STOPPED_SPEED_M_S, wall(HOLD_STOP_WITHIN_S),
                             f"speed below {STOPPED_SPEED_M_S} m/s")
    assert stopped.time_s - hold_start < HOLD_STOP_WITHIN_S

    end_reported, end_true = reported_and_true_position(session)
    true_north, true_east = north_east_m(*start_true, *end_true)
    reported_north, reported_east = north_east_m(*start_reported, *end_reported)
    assert math.hypot(true_north, true_east) > DISPLACEMENT_MIN_M
    # Displacement, not position: the part of the GPS error that stays over the drive cancels.
    assert math.hypot(reported_north - true_north, reported_east - true_east) < DISPLACEMENT_ERROR_M

    proxy.send("rc all 0")
    proxy.send("disarm")
    proxy.expect(r"\bDISARMED\b")
    assert "HOLD>" in "\n".join(proxy.transcript)  # the prompt names the mode


def test_attitude_position_and_battery_reach_mavproxy(session: Session) -> None:
    proxy, truth = session.proxy, session.boat.truth
    attitude = status_fields(proxy, "ATTITUDE")
    position = status_fields(proxy, "GLOBAL_POSITION_INT")
    now = truth.latest()
    assert abs(now.yaw_rad) > math.radians(30.0), "the drive should leave the boat off its start heading"
    assert abs(wrap_pi(attitude["yaw"] - now.yaw_rad)) < math.radians(5.0)
    assert abs(wrap_pi(math.radians(position["hdg"] / 100.0) - now.yaw_rad)) < math.radians(5.0)
    north, east = north_east_m(now.lat_deg, now.lon_deg, position["lat"] * 1e-7, position["lon"] * 1e-7)
    assert math.hypot(north, east) < POSITION_ERROR_M

    battery = status_fields(proxy, "BATTERY_STATUS")
    system = status_fields(proxy, "SYS_STATUS")
    pack_v = system["voltage_battery"] / 1000.0
    assert CELLS * CELL_VOLTS_RANGE[0] < pack_v < CELLS * CELL_VOLTS_RANGE[1]
    assert 0 <= battery["battery_remaining"] <= 100
    assert battery["battery_remaining"] == system["battery_remaining"]
    assert battery["current_consumed"] >= 0
