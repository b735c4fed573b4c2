"""State that crosses module boundaries: immutable records in SI units.

Frames: NED world, FRD body. Angles in radians, heading 0 = north, clockwise.

The records built at the IMU or control rate (ImuSample, RcInput, NavState, Setpoint,
ActuatorCommand) are typed NamedTuples: as immutable as a frozen dataclass, but built in
C: 0.3 us for ten fields against 1.1 us for a frozen dataclass, whose __init__ goes
through object.__setattr__ field by field; at 100 and 50 records a second that was a
measurable share of the loop. The rest are frozen dataclasses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple


Vector3 = tuple[float, float, float]


class ImuSample(NamedTuple):
    """One IMU reading: specific force (m/s^2), body rates (rad/s), magnetic field (tesla)."""

    time_s: float
    accel_m_s2: Vector3
    gyro_rad_s: Vector3
    mag_t: Vector3
    pressure_pa: float = 101325.0
    temperature_c: float = 20.0


@dataclass(frozen=True)
class GpsFix:
    """One GNSS solution. ``fix_type`` uses GPS_FIX_TYPE numbering (3 = 3D)."""

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: tuple[float, float, float]
    fix_type: int
    satellites: int
    eph_m: float
    epv_m: float

    @property
    def has_fix(self) -> bool:
        return self.fix_type >= 3

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vel_ned_m_s[0], self.vel_ned_m_s[1])

    @property
    def course_rad(self) -> float:
        return math.atan2(self.vel_ned_m_s[1], self.vel_ned_m_s[0])


class RcInput(NamedTuple):
    """RC receiver channels in microseconds (index 0 = channel 1)."""

    time_s: float
    channels_us: tuple[int, ...]
    rssi: int = 255


@dataclass(frozen=True)
class BatteryState:
    """Battery monitor reading. ``remaining`` is 0..1, or None when unknown."""

    time_s: float
    voltage_v: float
    current_a: float
    consumed_mah: float
    remaining: float | None


class NavState(NamedTuple):
    """The vehicle's best estimate of where it is and how it moves."""

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: tuple[float, float, float]
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rates_rad_s: tuple[float, float, float]
    attitude_ok: bool
    position_ok: bool

    @property
    def ground_speed_m_s(self) -> float:
        return math.hypot(self.vel_ned_m_s[0], self.vel_ned_m_s[1])


class Setpoint(NamedTuple):
    """What a mode asks of control: a heading and speed, or direct rudder and throttle."""

    heading_rad: float | None = None
    speed_m_s: float | None = None
    rudder: float | None = None
    throttle: float | None = None


class ActuatorCommand(NamedTuple):
    """Normalised outputs: rudder -1..1 (+ turns to starboard), throttle 0..1 (forward only)."""

    rudder: float = 0.0
    throttle: float = 0.0
    servo_pwm_us: tuple[int, ...] = ()

    @staticmethod
    def safe() -> "ActuatorCommand":
        """Rudder centred, motor stopped."""
        return SAFE_OUTPUTS


SAFE_OUTPUTS = ActuatorCommand(0.0, 0.0)
"""Rudder centred, motor stopped."""


HOME_ALT_MIN_M = -500.0
"""Lowest home altitude accepted (a lake can lie below sea level: the Dead Sea is at -430 m)."""
HOME_ALT_MAX_M = 9000.0
"""Highest home altitude accepted."""


@dataclass(frozen=True)
class Home:
    """Where the boat returns to: mission item 0 and HOME_POSITION."""

    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True)
class SensorHealth:
    """What SYS_STATUS reports as healthy, and whether the pre-arm checks pass."""

    gyro: bool = False
    accel: bool = False
    mag: bool = False
    gps: bool = False
    ahrs: bool = False
    rc: bool = False
    battery: bool = False
    prearm: bool = False
