"""An in-process vehicle with a synthetic sensor feed and a real pymavlink ground station on loopback."""

from __future__ import annotations

import math
import time

import numpy as np

from mavboat.clock import SimClock
from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import DIALECT, mavlink, mavutil
from mavboat.state import BatteryState, GpsFix, ImuSample, RcInput
from mavboat.vehicle import Vehicle, VehicleConfig

GRAVITY = 9.80665
# Earth's field near Lake Vicchio: about 23 uT horizontal, 40 uT down (inclination ~60 deg).
FIELD_NED_T = np.array([23e-6, 1.6e-6, 40e-6])
LAKE = (43.936445, 11.465400)


class FakeBackend:
    """Stands for the hardware: records what the vehicle writes."""

    def __init__(self) -> None:
        self.written = []

    def fds(self):
        return []

    def poll(self):
        return []

    def write(self, command, armed):
        self.written.append((command, armed))

    def close(self):
        pass


def level_imu(time_s: float, heading_rad: float = 0.0) -> ImuSample:
    """A still, level boat facing ``heading_rad`` (true north = 0 here, declination aside)."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    body_from_ned = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return ImuSample(time_s, np.array([0.0, 0.0, -GRAVITY]), np.zeros(3), body_from_ned @ FIELD_NED_T)


class Bench:
    """A vehicle, its clock and a ground station talking to it over UDP on 127.0.0.1."""

    def __init__(self, state_dir, gps: bool = True, rc: bool = False, link_clock=None) -> None:
        self.clock = SimClock()
        self.link_clock = link_clock
        self.backend = FakeBackend()
        endpoint = Endpoint.open("udpin:127.0.0.1:0", 1, 1, 0, allow_any_port=True)
        self.router = Router([endpoint], 1, 1)
        self.vehicle = Vehicle(VehicleConfig(state_dir=state_dir), self.clock, self.backend, self.router, link_clock)
        self.gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{endpoint.local_port}", source_system=255, source_component=190, dialect=DIALECT
        )
        self.with_gps = gps
        self.with_rc = rc
        self.rc_channels = [1500] * 12
        self._backlog: list = []
        self.time_s = 0.0
        self.gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        self.pump()

    def pump(self) -> None:
        """Let the vehicle read what the ground station sent (all of it: the loop polls a backlog at once)."""
        time.sleep(0.002)
        self.router.poll()
        while self.router.backlogged:
            self.router.poll()

    def run(self, seconds: float, heading_rad: float = 0.0) -> None:
        """Feed sensors at 100 Hz (GPS 10 Hz, RC and battery 10 Hz) for ``seconds`` of sim time."""
        steps = int(round(seconds / 0.01))
        for _ in range(steps):
            self.time_s = round(self.time_s + 0.01, 6)
            step = int(round(self.time_s / 0.01))
            events = []
            if step % 10 == 0:
                if self.with_gps:
                    events.append(GpsFix(self.time_s, LAKE[0], LAKE[1], 200.0, (0.0, 0.0, 0.0), 3, 10, 1.2, 2.0))
                events.append(BatteryState(self.time_s, 24.0, 1.0, 10.0, 0.9))
                if self.with_rc:
                    events.append(RcInput(self.time_s, tuple(self.rc_channels)))
            events.append(level_imu(self.time_s, heading_rad))
            self.vehicle.on_events(events)
            if step % 5 == 0:
                self.router.poll()

    def send(self, msg) -> None:
        """Send ``msg`` from the ground station and let the vehicle handle it."""
        self.gcs.mav.send(msg)
        self.pump()

    def command(self, command: int, *params: float) -> None:
        """COMMAND_LONG to the vehicle (missing params are 0)."""
        values = list(params) + [0.0] * (7 - len(params))
        self.send(mavlink.MAVLink_command_long_message(1, 1, command, 0, *values))

    def receive(self, kind: str, timeout_s: float = 1.0, condition=None):
        """The next message of ``kind`` the vehicle sent (optionally matching ``condition``).

        Messages of other kinds read on the way are kept for later calls, in order.
        """
        kinds = (kind,) if isinstance(kind, str) else tuple(kind)

        def matches(msg):
            return msg.get_type() in kinds and (condition is None or condition(msg))

        for index, msg in enumerate(self._backlog):
            if matches(msg):
                del self._backlog[index]
                return msg
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.gcs.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            if matches(msg):
                return msg
            self._backlog.append(msg)
        return None

    def drain(self) -> list:
        """Every message waiting at the ground station (the backlog first)."""
        out, self._backlog = self._backlog, []
        while True:
            msg = self.gcs.recv_match(blocking=False)
            if msg is None:
                return out
            out.append(msg)

    def close(self) -> None:
        self.vehicle.close()
        self.gcs.close()
