"""What the analysis reads from each kind of tlog message: one named row per message, SI units.

Every row starts with its time (seconds on the run's clock, as the reader of the log puts
it); the other fields are the message's numbers the analysis needs, converted (degrees
from degE7, m/s from cm/s, volts from mV...). A value the message marks as unknown is NaN.
Rows of one kind become columns (``columns``), one numpy array per field.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Union

import numpy as np

from mavboat.logs.truth import TRUTH_MESSAGE_TYPES, TruthSample, truth_from_message
from mavboat.mavlink import mavlink


class HeartbeatRow(NamedTuple):
    """HEARTBEAT: who sent it (MAV_TYPE, MAV_AUTOPILOT), its mode flags and its custom mode number."""

    time_s: float
    vehicle_type: int
    autopilot: int
    base_mode: int
    custom_mode: int


class AttitudeRow(NamedTuple):
    """ATTITUDE: the estimated Euler angles."""

    time_s: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float


class PositionRow(NamedTuple):
    """GLOBAL_POSITION_INT: the estimated position and velocity over ground."""

    time_s: float
    lat_deg: float
    lon_deg: float
    vel_north_m_s: float
    vel_east_m_s: float


class GroundSpeedRow(NamedTuple):
    """VFR_HUD: the estimated speed over ground."""

    time_s: float
    ground_speed_m_s: float


class NavigationRow(NamedTuple):
    """NAV_CONTROLLER_OUTPUT: the bearing guidance asks for and the cross-track error it sees."""

    time_s: float
    bearing_rad: float
    cross_track_m: float


class ServoRow(NamedTuple):
    """SERVO_OUTPUT_RAW: the rudder (servo 1) and throttle (servo 3) pulses, 0 when not driven."""

    time_s: float
    rudder_pwm_us: int
    throttle_pwm_us: int


class ActuatorRow(NamedTuple):
    """HIL_ACTUATOR_CONTROLS: rudder and throttle as the vehicle commands them (-1..1, 0..1)."""

    time_s: float
    rudder: float
    throttle: float


class BatteryRow(NamedTuple):
    """BATTERY_STATUS or SYS_STATUS: pack voltage and current."""

    time_s: float
    voltage_v: float
    current_a: float


class MissionItemRow(NamedTuple):
    """MISSION_ITEM_INT or MISSION_ITEM of the mission list: its number, command, position and radius."""

    time_s: float
    seq: int
    command: int
    lat_deg: float
    lon_deg: float
    acceptance_radius_m: float


class MissionCurrentRow(NamedTuple):
    """MISSION_CURRENT: the item being followed."""

    time_s: float
    seq: int


class HomeRow(NamedTuple):
    """HOME_POSITION."""

    time_s: float
    lat_deg: float
    lon_deg: float


class WaypointRadiusRow(NamedTuple):
    """PARAM_VALUE of WP_RADIUS: the acceptance radius of items that give none."""

    time_s: float
    radius_m: float


TlogRow = Union[HeartbeatRow, AttitudeRow, PositionRow, GroundSpeedRow, NavigationRow, ServoRow, ActuatorRow,
                BatteryRow, MissionItemRow, MissionCurrentRow, HomeRow, WaypointRadiusRow, TruthSample]
"""The row of one message; a simulator's truth messages give a ``TruthSample``."""

_UNKNOWN_UINT16 = 65535
_UNKNOWN_CURRENT = -1


def _current_a(current_ca: int) -> float:
    return current_ca * 0.01 if current_ca != _UNKNOWN_CURRENT else math.nan


def row_of(msg: mavlink.MAVLink_message, time_s: float) -> TlogRow | None:
    """The row of ``msg`` at ``time_s``; None for a message the analysis does not read.

    None too for the items of a fence or rally list and for parameters other than WP_RADIUS.
    """
    kind = msg.get_type()
    if kind == "HEARTBEAT":
        return HeartbeatRow(time_s, msg.type, msg.autopilot, msg.base_mode, msg.custom_mode)
    if kind == "ATTITUDE":
        return AttitudeRow(time_s, msg.roll, msg.pitch, msg.yaw)
    if kind == "GLOBAL_POSITION_INT":
        return PositionRow(time_s, msg.lat / 1e7, msg.lon / 1e7, msg.vx * 0.01, msg.vy * 0.01)
    if kind == "VFR_HUD":
        return GroundSpeedRow(time_s, msg.groundspeed)
    if kind == "NAV_CONTROLLER_OUTPUT":
        return NavigationRow(time_s, math.radians(msg.nav_bearing), msg.xtrack_error)
    if kind == "SERVO_OUTPUT_RAW":
        return ServoRow(time_s, msg.servo1_raw, msg.servo3_raw)
    if kind == "HIL_ACTUATOR_CONTROLS":
        return ActuatorRow(time_s, msg.controls[2], msg.controls[3])
    if kind == "BATTERY_STATUS":
        cells = [v for v in msg.voltages if v != _UNKNOWN_UINT16]
        return BatteryRow(time_s, sum(cells) * 1e-3 if cells else math.nan, _current_a(msg.current_battery))
    if kind == "SYS_STATUS":
        voltage_v = msg.voltage_battery * 1e-3 if msg.voltage_battery != _UNKNOWN_UINT16 else math.nan
        return BatteryRow(time_s, voltage_v, _current_a(msg.current_battery))
    if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
        if getattr(msg, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return None
        scale = 1e7 if kind == "MISSION_ITEM_INT" else 1.0
        return MissionItemRow(time_s, msg.seq, msg.command, msg.x / scale, msg.y / scale, msg.param2)
    if kind == "MISSION_CURRENT":
        return MissionCurrentRow(time_s, msg.seq)
    if kind == "HOME_POSITION":
        return HomeRow(time_s, msg.latitude / 1e7, msg.longitude / 1e7)
    if kind == "PARAM_VALUE":
        return WaypointRadiusRow(time_s, msg.param_value) if msg.param_id.rstrip("\0") == "WP_RADIUS" else None
    if kind in TRUTH_MESSAGE_TYPES:
        return truth_from_message(msg, time_s)
    return None


def columns(rows: Sequence[TlogRow]) -> dict[str, np.ndarray]:
    """Rows of one kind (at least one) as one float64 array per field, by field name."""
    names = rows[0]._fields
    table = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
    return {name: table[:, index] for index, name in enumerate(names)}
