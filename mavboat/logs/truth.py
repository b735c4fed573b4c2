"""Ground truth from the simulator: decoded from its MAVLink stream, read on a loopback socket.

``mavboat sitl`` asks the simulator to send HIL_STATE_QUATERNION (and SIM_STATE) at 25 Hz
to a UDP socket on 127.0.0.1 that this module reads without blocking, once per control
step. Each datagram goes into the tlog and, when the user asked for the truth stream
with ``--truth URL``, on to that URL unchanged, so both get it although the simulator
sends to one place.
"""

from __future__ import annotations

import logging
import math
import socket
from dataclasses import dataclass
from typing import Callable

from mavboat.link.endpoint import LinkError, normalise_url
from mavboat.link.wire import FrameSplitter, layouts_for
from mavboat.logs.tlog import LINK_TRUTH, TlogWriter
from mavboat.mavlink import DIALECT, mavlink, mavutil

logger = logging.getLogger(__name__)

TRUTH_MESSAGE_TYPES = ("HIL_STATE_QUATERNION", "SIM_STATE", "SIMSTATE")
"""Messages that carry a simulator's ground truth (mavboat's sitl, PX4's, ArduPilot's SITL), best first."""
_TRUTH_LAYOUTS = layouts_for(getattr(mavlink, f"MAVLink_{name.lower()}_message") for name in TRUTH_MESSAGE_TYPES)
_HIL_STATE_QUATERNION = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION
MAX_TRUTH_LAG_S = 0.2
"""Truth older than this behind the vehicle's time means datagrams are queued: read on."""


@dataclass(frozen=True)
class TruthSample:
    """The true state of the boat at one instant (SI units, NED world, FRD body).

    Attributes
    ----------
    time_s : float
        Simulation time, s.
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


def truth_from_hil_state(msg: mavlink.MAVLink_message) -> TruthSample:
    """HIL_STATE_QUATERNION (degE7, cm/s; true_airspeed carries the speed through the water)."""
    w, x, y, z = msg.attitude_quaternion
    roll, pitch, yaw = euler_from_quaternion(w, x, y, z)
    return TruthSample(
        time_s=msg.time_usec * 1e-6, lat_deg=msg.lat / 1e7, lon_deg=msg.lon / 1e7,
        roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw, vel_north_m_s=msg.vx * 0.01, vel_east_m_s=msg.vy * 0.01,
        yaw_rate_rad_s=msg.yawspeed, water_speed_m_s=msg.true_airspeed * 0.01,
    )


class TruthReceiver:
    """The vehicle's end of the simulator's truth stream: a non-blocking UDP socket on loopback.

    Parameters
    ----------
    tlog : TlogWriter or None
        Every truth message is logged here (link bits ``LINK_TRUTH``).
    relay_url : str or None
        The user's ``--truth`` URL: each datagram is forwarded there as it came.
    sysid : int
        Source system for the relay connection.
    vehicle_time_s : callable or None
        The vehicle's time (simulated seconds). With it, a poll reads one datagram (the
        simulator sends one per lockstep frame, before the frame) and more only while the
        truth lags by over ``MAX_TRUTH_LAG_S``; without it, a poll reads all that waits.

    Raises
    ------
    LinkError
        When the relay URL cannot be opened.
    """

    def __init__(self, tlog: TlogWriter | None, relay_url: str | None = None, sysid: int = 1,
                 vehicle_time_s: Callable[[], float] | None = None) -> None:
        self._vehicle_time_s = vehicle_time_s
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(("127.0.0.1", 0))
        self._socket.setblocking(False)
        self._splitter = FrameSplitter(_TRUTH_LAYOUTS)
        self._tlog = tlog
        self._relay = None
        if relay_url:
            try:
                self._relay = mavutil.mavlink_connection(normalise_url(relay_url), source_system=sysid,
                                                         dialect=DIALECT)
            except Exception as exc:  # socket and serial errors alike
                self._socket.close()
                raise LinkError(f"--truth {relay_url}: {exc}") from None
        self.latest: TruthSample | None = None

    def attach_tlog(self, tlog: TlogWriter) -> None:
        """Log every truth message received from now on in ``tlog``."""
        self._tlog = tlog

    @property
    def port(self) -> int:
        """The loopback UDP port the simulator should send to."""
        return self._socket.getsockname()[1]

    @property
    def url(self) -> str:
        """The simulator's ``--truth`` argument."""
        return f"udpout:127.0.0.1:{self.port}"

    def poll(self) -> TruthSample | None:
        """Take the waiting datagrams (log them, relay them); return the newest truth known.

        One read per lockstep frame keeps up with the simulator, and saves the read that would
        only find the socket empty; see ``vehicle_time_s``.
        """
        while True:
            try:
                data = self._socket.recv(65535)
            except (BlockingIOError, InterruptedError):
                return self.latest
            except OSError as exc:
                logger.debug("truth socket: %s", exc)
                return self.latest
            if self._relay is not None:
                try:
                    self._relay.write(data)
                except OSError as exc:
                    logger.debug("truth relay: %s", exc)
            frames = self._splitter.frames(data)
            if self._tlog is not None:
                self._tlog.record_frames([frame for _, frame, _ in frames], LINK_TRUTH)
            for msgid, _, payload in frames:
                if msgid == _HIL_STATE_QUATERNION:
                    self.latest = truth_from_hil_state(_TRUTH_LAYOUTS[msgid].decode(payload))
            latest = self.latest
            if (self._vehicle_time_s is not None and latest is not None
                    and latest.time_s >= self._vehicle_time_s() - MAX_TRUTH_LAG_S):
                return latest

    def close(self) -> None:
        """Close the socket and the relay."""
        self._socket.close()
        if self._relay is not None:
            self._relay.close()
