"""MAVSDK 4 (the native binding) against ``mavboat sitl``: discovery, health, telemetry, driving.

One boat and one MAVSDK instance for the module, listening on ``udpin://127.0.0.1:PORT``
where the boat sends. MAVSDK's own log goes to Python logging (pytest shows it on failure).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from mavsdk import (
    Autopilot, ComponentType, Configuration, ConnectionResult, LogLevel, Mavsdk, System, log_subscribe,
    log_unsubscribe,
)
from mavsdk.plugins.action import Action
from mavsdk.plugins.manual_control import ManualControl
from mavsdk.plugins.telemetry import FlightMode, Telemetry

from tests.e2e.boat import (
    Boat, TruthSample, TruthStream, north_east_m, off_heading_chords_rad, unwrapped_yaw_change_rad, wrap_pi,
)

pytestmark = pytest.mark.e2e

logger = logging.getLogger("mavsdk")

SPEEDUP = 3.0
DISCOVERY_TIMEOUT_S = 15.0
HEALTH_TIMEOUT_S = 15.0
STICK_PERIOD_S = 0.1
"""MANUAL_CONTROL at 10 Hz wall, as a joystick loop would send it."""
THROTTLE = 0.8
STEERING = 0.3
STRAIGHT_S = 3.0
STARBOARD_TURN_S = 4.0
PORT_TURN_S = 2.0
"""Shorter than the starboard turn, so the boat ends well away from its start heading of 0."""
MOVING_SPEED_M_S = 0.5
STOPPED_SPEED_M_S = 0.2
HOLD_STOP_WITHIN_S = 15.0
TURNED_RAD = math.radians(45.0)
POSITION_ERROR_M = 8.0
"""Under 4 sigma of the simulated GPS (2.1 m horizontal)."""
HEADING_ERROR_RAD = math.radians(5.0)
CELLS = 6
CELL_VOLTS_RANGE = (3.0, 4.25)
_LEVELS = {LogLevel.DEBUG: logging.DEBUG, LogLevel.INFO: logging.INFO, LogLevel.WARN: logging.WARNING,
           LogLevel.ERROR: logging.ERROR}


def _to_python_logging(level: LogLevel, message: str, _file: str | None, _line: int) -> bool:
    logger.log(_LEVELS.get(level, logging.INFO), "%s", message)
    return True  # keep MAVSDK from printing to the console itself


@dataclass
class Session:
    """The boat and MAVSDK connected to it, with the plugins the tests use."""

    boat: Boat
    telemetry: Telemetry
    action: Action
    manual: ManualControl
    system: System
    start: TruthSample


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Session]:
    workdir: Path = tmp_path_factory.mktemp("mavsdk")
    log_subscribe(_to_python_logging)
    boat = Boat(workdir, speedup=SPEEDUP)
    configuration = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    sdk = Mavsdk(configuration)
    try:
        start = boat.truth_now(20.0)
        assert sdk.add_any_connection(f"udpin://127.0.0.1:{boat.sdk_port}") == ConnectionResult.SUCCESS
        system = sdk.first_autopilot(DISCOVERY_TIMEOUT_S)
        assert system is not None, "MAVSDK found no autopilot"
        yield Session(boat, Telemetry(system), Action(system), ManualControl(system), system, start)
    finally:
        sdk.destroy()
        configuration.destroy()
        log_unsubscribe()
        boat.stop()


def wait_until(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    """Poll ``condition()`` every 0.1 s; AssertionError naming ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what} not within {timeout_s:.0f} s")
        time.sleep(0.1)


def drive(session: Session, steering: float, throttle: float, sim_s: float) -> list[TruthSample]:
    """Hold the sticks (MANUAL_CONTROL y = steering, z = throttle) for ``sim_s``; the truth meanwhile."""
    truth: TruthStream = session.boat.truth
    start_s = truth.latest().time_s
    deadline = time.monotonic() + session.boat.wall_s(sim_s)
    while truth.latest().time_s < start_s + sim_s:
        session.manual.set_manual_control_input(0.0, steering, throttle, 0.0)
        time.sleep(STICK_PERIOD_S)
        if time.monotonic() > deadline:
            raise AssertionError("simulation time stalled while driving")
    return truth.between(start_s, start_s + sim_s)


def test_finds_the_autopilot_as_component_1(session: Session) -> None:
    system = session.system
    assert system.get_system_id() == 1
    assert 1 in system.component_ids()
    assert system.has_autopilot()
    assert system.autopilot_type() == Autopilot.ARDUPILOT


def test_health_is_ok_after_gps_fix(session: Session) -> None:
    telemetry = session.telemetry
    wait_until(lambda: telemetry.health_all_ok(), HEALTH_TIMEOUT_S, "health_all_ok")
    health = telemetry.health()
    assert health.is_global_position_ok and health.is_local_position_ok
    assert health.is_home_position_ok and health.is_armable
    assert health.is_gyrometer_calibration_ok and health.is_accelerometer_calibration_ok
    assert health.is_magnetometer_calibration_ok


def test_starts_in_manual_and_home_is_where_it_started(session: Session) -> None:
    assert session.telemetry.flight_mode() == FlightMode.MANUAL
    home = session.telemetry.home()
    north, east = north_east_m(session.start.lat_deg, session.start.lon_deg, home.latitude_deg, home.longitude_deg)
    assert math.hypot(north, east) < POSITION_ERROR_M


def test_drive_with_manual_control_then_hold(session: Session) -> None:
    telemetry, truth = session.telemetry, session.boat.truth
    wait_until(lambda: telemetry.health().is_armable, HEALTH_TIMEOUT_S, "is_armable")
    session.action.arm()
    wait_until(lambda: telemetry.armed(), 3.0, "armed in telemetry")

    straight = drive(session, 0.0, THROTTLE, STRAIGHT_S)
    assert straight[-1].speed_m_s > MOVING_SPEED_M_S
    assert abs(unwrapped_yaw_change_rad(straight)) < math.radians(5.0)
    moving = [s for s in straight if s.speed_m_s > MOVING_SPEED_M_S]
    assert off_heading_chords_rad(moving, 0.5, math.radians(10.0)) == []

    starboard = drive(session, STEERING, THROTTLE, STARBOARD_TURN_S)
    assert unwrapped_yaw_change_rad(starboard) > TURNED_RAD  # clockwise, as steered
    port = drive(session, -STEERING, THROTTLE, PORT_TURN_S)
    assert unwrapped_yaw_change_rad(port) < -TURNED_RAD  # and back the other way
    assert off_heading_chords_rad(port[len(port) // 3:], 0.4, math.radians(20.0)) == []

    session.action.hold()
    wait_until(lambda: telemetry.flight_mode() == FlightMode.HOLD, 3.0, "flight mode HOLD")
    hold_start = truth.latest().time_s
    stopped = truth.wait_for(lambda s: s.speed_m_s < STOPPED_SPEED_M_S, session.boat.wall_s(HOLD_STOP_WITHIN_S),
                             f"speed below {STOPPED_SPEED_M_S} m/s")
    assert stopped.time_s - hold_start < HOLD_STOP_WITHIN_S

    session.action.disarm()
    wait_until(lambda: not telemetry.armed(), 3.0, "disarmed in telemetry")


def test_attitude_position_and_battery_match_the_boat(session: Session) -> None:
    telemetry = session.telemetry
    now = session.boat.truth.latest()
    assert abs(now.yaw_rad) > math.radians(30.0), "the drive should leave the boat off its start heading"
    attitude = telemetry.attitude_euler()
    assert abs(wrap_pi(math.radians(attitude.yaw_deg) - now.yaw_rad)) < HEADING_ERROR_RAD
    assert abs(attitude.roll_deg) < 10.0 and abs(attitude.pitch_deg) < 10.0
    position = telemetry.position()
    north, east = north_east_m(now.lat_deg, now.lon_deg, position.latitude_deg, position.longitude_deg)
    assert math.hypot(north, east) < POSITION_ERROR_M
    battery = telemetry.battery()
    assert CELLS * CELL_VOLTS_RANGE[0] < battery.voltage_v < CELLS * CELL_VOLTS_RANGE[1]
    assert 0.0 <= battery.remaining_percent <= 100.0
