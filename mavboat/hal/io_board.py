"""The computer's side of the IO board protocol (docs/io-board.md): MAVLink 2 over a serial port.

Up from the board: HEARTBEAT (1 Hz), SCALED_IMU (mG, mrad/s, mgauss; 50-200 Hz),
RC_CHANNELS (20 Hz or more, none while the receiver has lost its transmitter), optionally
BATTERY_STATUS. Down to it: SERVO_OUTPUT_RAW at the control rate (servo1 rudder, servo3
throttle, microseconds) and the computer's HEARTBEAT at 1 Hz. Samples are stamped on the
computer's clock when they arrive, spaced within one read by the board's own time_boot_ms.
"""

from __future__ import annotations

import math

from mavboat.hal.mounting import Matrix3, is_identity, rotate
from mavboat.hal.sitl import battery_from_status
from mavboat.mavlink import mavlink
from mavboat.services.reports import servo_pwm
from mavboat.state import ActuatorCommand, BatteryState, ImuSample, RcInput

BOARD_COMPID = mavlink.MAV_COMP_ID_PERIPHERAL
"""The board's component id (158); it uses the boat's system id."""
HEARTBEAT_PERIOD_S = 1.0
BOARD_SAFE_AFTER_S = 0.5
"""The board's outputs go safe this long after the last SERVO_OUTPUT_RAW."""
BOARD_LOST_AFTER_S = 0.5
"""The computer takes the board for gone this long after its last SCALED_IMU."""
STANDARD_GRAVITY_M_S2 = 9.80665
MILLI_G_M_S2 = STANDARD_GRAVITY_M_S2 * 1e-3
MILLI_RAD = 1e-3
MILLI_GAUSS_T = 1e-7
CENTI_DEGREE = 0.01
_UNUSED_CHANNEL = 65535
_ARMED = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_DISARMED = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED

BoardEvent = ImuSample | RcInput | BatteryState


def imu_from_scaled(msg: mavlink.MAVLink_message, time_s: float, mounting: Matrix3 | None) -> ImuSample:
    """SCALED_IMU (mG, mrad/s, mgauss, cdegC) as an ImuSample in SI, in the boat's axes."""
    accel = (msg.xacc * MILLI_G_M_S2, msg.yacc * MILLI_G_M_S2, msg.zacc * MILLI_G_M_S2)
    gyro = (msg.xgyro * MILLI_RAD, msg.ygyro * MILLI_RAD, msg.zgyro * MILLI_RAD)
    mag = (msg.xmag * MILLI_GAUSS_T, msg.ymag * MILLI_GAUSS_T, msg.zmag * MILLI_GAUSS_T)
    if mounting is not None:
        accel, gyro, mag = rotate(mounting, accel), rotate(mounting, gyro), rotate(mounting, mag)
    temperature = getattr(msg, "temperature", 0)
    return ImuSample(time_s, accel, gyro, mag, 101325.0, temperature * CENTI_DEGREE if temperature else 20.0)


def rc_from_channels(msg: mavlink.MAVLink_message, time_s: float) -> RcInput | None:
    """RC_CHANNELS as an RcInput; None when the receiver reports no channels (it lost the transmitter)."""
    count = min(int(msg.chancount), 18)
    if count == 0:
        return None
    channels = tuple(
        value if value != _UNUSED_CHANNEL else 0
        for value in (getattr(msg, f"chan{i}_raw") for i in range(1, count + 1)))
    return RcInput(time_s, channels, int(msg.rssi))


class IoBoardProtocol:
    """Frames to and from the board: bytes in, sensor events out; commands in, bytes out."""

    def __init__(self, sysid: int, compid: int, mounting: Matrix3) -> None:
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        self._mounting = None if is_identity(mounting) else mounting
        self.last_heartbeat_s: float | None = None
        self.last_imu_s: float | None = None
        self._last_stamp_s = -math.inf
        self.bad_frames = 0

    def feed(self, data: bytes, now_s: float) -> list[BoardEvent]:
        """The sensor events in ``data``, which arrived at ``now_s``."""
        try:
            messages = self._mav.parse_buffer(data) or []
        except mavlink.MAVError:
            self.bad_frames += 1
            return []
        imu_messages = [m for m in messages if m.get_type() == "SCALED_IMU"]
        newest_ms = max((m.time_boot_ms for m in imu_messages), default=0)
        events: list[BoardEvent] = []
        for msg in messages:
            kind = msg.get_type()
            if kind == "SCALED_IMU":
                stamp = max(now_s - (newest_ms - msg.time_boot_ms) * 1e-3, self._last_stamp_s)
                self._last_stamp_s = stamp
                self.last_imu_s = now_s
                events.append(imu_from_scaled(msg, stamp, self._mounting))
            elif kind == "RC_CHANNELS":
                rc = rc_from_channels(msg, now_s)
                if rc is not None:
                    events.append(rc)
            elif kind == "HEARTBEAT":
                self.last_heartbeat_s = now_s
            elif kind == "BATTERY_STATUS":
                events.append(battery_from_status(msg, now_s))
            elif kind == "BAD_DATA":
                self.bad_frames += 1
        return events

    def alive(self, now_s: float) -> bool:
        """True while the board's IMU samples keep coming."""
        return self.last_imu_s is not None and now_s - self.last_imu_s <= BOARD_LOST_AFTER_S

    def forget(self) -> None:
        """The port went away: nothing heard from the board any more."""
        self.last_heartbeat_s = self.last_imu_s = None

    def servo_frame(self, command: ActuatorCommand, now_s: float) -> bytes:
        """SERVO_OUTPUT_RAW of ``command`` (as the ground stations see it, servo_pwm)."""
        pwm = servo_pwm(command)
        return self._mav.servo_output_raw_encode(int(now_s * 1e6) & 0xFFFFFFFF, 0, *pwm).pack(self._mav)

    def heartbeat_frame(self, armed: bool) -> bytes:
        """The computer's HEARTBEAT; the board may hold its outputs safe while it says disarmed."""
        return self._mav.heartbeat_encode(
            mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            _ARMED if armed else _DISARMED, 0, mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY,
        ).pack(self._mav)
