"""Ground truth from a simulator: its MAVLink truth messages read as true states.

mavboat's simulator writes its truth (HIL_STATE_QUATERNION and SIM_STATE at 25 Hz) into
its own log in the run folder (``sitl.tlog``) and to the user's ``--truth`` URL; the
vehicle never reads it, as a boat on the water could not. The analysis reads it back here,
and a tlog of PX4's or ArduPilot's SITL carries the same kinds of messages.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from mavboat.mavlink import mavlink

TRUTH_MESSAGE_TYPES = ("HIL_STATE_QUATERNION", "SIM_STATE", "SIMSTATE")
"""Messages that carry a simulator's ground truth (mavboat's sitl, PX4's, ArduPilot's SITL), best first."""


class TruthSample(NamedTuple):
    """The true state of the boat at one instant (SI units, NED world, FRD body).

    Attributes
    ----------
    time_s : float
        When, s: simulation time, or whatever clock the reader puts it on.
    lat_deg, lon_deg : float
        Position, degrees (WGS-84).
    roll_rad, pitch_rad, yaw_rad : float
        ZYX Euler angles of the hull; yaw 0 = north, clockwise positive, (-pi, pi].
    vel_north_m_s, vel_east_m_s : float
        Velocity over ground, m/s.
    yaw_rate_rad_s : float
        Body z rate, rad/s (starboard turn positive).
    water_speed_m_s : float
        Speed through the water, m/s (NaN when the source does not give it).
    """

    time_s: float
    lat_deg: float
    lon_deg: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    vel_north_m_s: float
    vel_east_m_s: float
    yaw_rate_rad_s: float
    water_speed_m_s: float = math.nan


def euler_from_quaternion(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad of a NED-to-body quaternion [w, x, y, z], ZYX convention.

    Standard conversion (Fossen 2021, eq. 2.84): roll = atan2(2(wx + yz), 1 - 2(x^2 + y^2)),
    pitch = asin(2(wy - zx)), yaw = atan2(2(wz + xy), 1 - 2(y^2 + z^2)).
    """
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def truth_from_message(msg: mavlink.MAVLink_message, time_s: float) -> TruthSample | None:
    """The true state a truth message carries (one of ``TRUTH_MESSAGE_TYPES``) at ``time_s``; None for others.

    SIM_STATE: degrees (degE7 in lat_int/lon_int when set), m/s. SIMSTATE (ArduPilot's):
    degE7, no velocity (NaN).
    """
    kind = msg.get_type()
    if kind == "HIL_STATE_QUATERNION":
        return _from_hil_state(msg, time_s)
    if kind == "SIM_STATE":
        lat = msg.lat_int / 1e7 if getattr(msg, "lat_int", 0) else msg.lat
        lon = msg.lon_int / 1e7 if getattr(msg, "lon_int", 0) else msg.lon
        return TruthSample(time_s, lat, lon, msg.roll, msg.pitch, msg.yaw, msg.vn, msg.ve, msg.zgyro)
    if kind == "SIMSTATE":
        return TruthSample(time_s, msg.lat / 1e7, msg.lng / 1e7, msg.roll, msg.pitch, msg.yaw, math.nan, math.nan,
                           msg.zgyro)
    return None


def truth_from_hil_state(msg: mavlink.MAVLink_message) -> TruthSample:
    """HIL_STATE_QUATERNION's true state, at the simulation time it carries."""
    return _from_hil_state(msg, msg.time_usec * 1e-6)


def _from_hil_state(msg: mavlink.MAVLink_message, time_s: float) -> TruthSample:
    """HIL_STATE_QUATERNION (degE7, cm/s; true_airspeed carries the speed through the water) at ``time_s``."""
    roll, pitch, yaw = euler_from_quaternion(*msg.attitude_quaternion)
    return TruthSample(time_s, msg.lat / 1e7, msg.lon / 1e7, roll, pitch, yaw, msg.vx * 0.01, msg.vy * 0.01,
                       msg.yawspeed, msg.true_airspeed * 0.01)
