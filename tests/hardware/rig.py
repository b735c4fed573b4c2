"""A boat on ptys: the SITL physics behind the reference IO board and a GPS feeder, and a 57.6 kbaud radio.

``SimRig`` steps the simulator in real time (10 ms steps) in a thread: the reference board
reads its IMU and RC from the simulation and drives its rudder and motor; the GPS feeder
writes each fix as NMEA or UBX. ``Radio`` carries the boat's telemetry pty to a ground
station on UDP at the serial byte rate, through a radio's buffer, and tells the boat how
full that buffer is with RADIO_STATUS, as a SiK radio does.
"""

from __future__ import annotations

import dataclasses
import math
import select
import socket
import threading
import time
from pathlib import Path

from mavboat.hal.reference_board import ReferenceBoard
from mavboat.mavlink import mavlink
from sitl.scenario import Scenario, StartPose
from sitl.simulation import Simulation
from tests.hardware.feeders import Fix, nmea_epoch, ubx_nav_pvt
from tests.hardware.ptys import Pty

STEP_S = 0.01


class SimHardware:
    """The board's pins, wired to the simulation."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        self.command = (0.0, 0.0)

    def imu(self):
        reading = self.sim.imu()
        return reading.accel_m_s2, reading.gyro_rad_s, reading.mag_t

    def rc(self):
        reading = self.sim.rc()
        return None if reading is None else reading.channels_us

    def drive(self, rudder_us: int, throttle_us: int) -> None:
        self.command = (max(-1.0, min(1.0, (rudder_us - 1500) / 500.0)), max(0.0, min(1.0, (throttle_us - 1500) / 500.0)))


class SimRig:
    """Simulator, reference board and GPS feeder on two ptys, in real time in a thread."""

    def __init__(self, folder: Path, start: StartPose, protocol: str = "nmea", seed: int = 3) -> None:
        self.sim = Simulation(dataclasses.replace(Scenario.default(), start=start), seed=seed)
        self.hardware = SimHardware(self.sim)
        self.gps_pty, self.io_pty = Pty(folder / "gps"), Pty(folder / "io")
        self.board = ReferenceBoard(self.io_pty.fd, self.hardware)
        self.protocol = protocol
        self.rtk_fix_type: int | None = None
        """Report this fix type (5 RTK float, 6 RTK fixed) instead of the simulator's."""
        self.to_gps = bytearray()
        """Every byte the boat wrote to the GPS port (configuration, RTCM)."""
        self.truth = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sim-rig", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now < next_s:
                with self._lock:
                    self._service(now)
                time.sleep(min(0.002, next_s - now))
                continue
            next_s += STEP_S
            if now - next_s > 0.2:
                next_s = now  # the machine stalled: do not race to catch up
            with self._lock:
                self.sim.step(*self.hardware.command)
                reading = self.sim.gps()
                if reading is not None:
                    self.gps_pty.write(self._gps_bytes(reading))
                if self.sim.step_index % 10 == 0:
                    self.truth.append(self.sim.truth())
                self._service(now)

    def _service(self, now: float) -> None:
        self.board.fd = self.io_pty.fd if self.io_pty.fd is not None else -1  # unplugged: it hears nothing
        self.board.step(now)
        self.to_gps += self.gps_pty.read()

    def _gps_bytes(self, reading) -> bytes:
        fix_type = self.rtk_fix_type or reading.fix_type
        fix = Fix(reading.lat_deg, reading.lon_deg, reading.alt_m, reading.vel_ned_m_s, fix_type,
                  reading.satellites, reading.eph_m if math.isfinite(reading.eph_m) else 99.0,
                  max(0.6, reading.eph_m / 2.5) if math.isfinite(reading.eph_m) else 99.0)
        wall_utc = time.time()
        return nmea_epoch(fix, wall_utc) if self.protocol == "nmea" else ubx_nav_pvt(fix, wall_utc)

    def latest_truth(self):
        with self._lock:
            return self.truth[-1]

    def unplug(self, pty: Pty) -> None:
        with self._lock:
            pty.unplug()

    def plug(self, pty: Pty) -> None:
        with self._lock:
            pty.plug()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        self.gps_pty.close()
        self.io_pty.close()


class Radio:
    """A SiK-like radio pair: the boat's pty on one side, a ground station's UDP port on the other.

    Bytes from the boat wait in the radio's buffer (``buffer_bytes``; beyond it they are lost)
    and leave at ``baud / 10`` bytes a second (what does not fit waits in the boat's serial driver, as
    with flow control); the boat hears RADIO_STATUS each second.
    """

    def __init__(self, folder: Path, ground_port: int, baud: int = 57600, buffer_bytes: int = 2048) -> None:
        self.pty = Pty(folder / "radio")
        self.bytes_s = baud / 10.0
        self.buffer_bytes = buffer_bytes
        self._ground = ("127.0.0.1", ground_port)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.setblocking(False)
        self._air = bytearray()
        self.carried_bytes = 0
        self.peak_fill = 0
        self._mav = mavlink.MAVLink(None, srcSystem=51, srcComponent=68)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="radio", daemon=True)

    @property
    def url(self) -> str:
        return f"{self.pty.path},57600"

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        last = time.monotonic()
        credit = 0.0
        next_status = last + 1.0
        while not self._stop.is_set():
            fds = [self._sock.fileno()] + ([self.pty.fd] if self.pty.fd is not None else [])
            room = self.buffer_bytes - len(self._air)
            readable, _, _ = select.select(fds if room > 0 else fds[:1], [], [], 0.005)
            if self.pty.fd in readable:
                # The serial line: bytes the radio has no room for wait in the computer's UART (flow control).
                data = self.pty.read_at_most(room)
                self._air += data
                self.peak_fill = max(self.peak_fill, len(self._air))
            if self._sock.fileno() in readable:
                try:
                    data, _ = self._sock.recvfrom(65535)
                    self.pty.write(data)  # the uplink is light: no pacing needed for the test
                except BlockingIOError:
                    pass
            now = time.monotonic()
            credit = min(credit + (now - last) * self.bytes_s, 256.0)
            last = now
            send = int(credit)
            if send and self._air:
                chunk = bytes(self._air[:send])
                del self._air[:len(chunk)]
                credit -= len(chunk)
                self.carried_bytes += len(chunk)
                try:
                    self._sock.sendto(chunk, self._ground)
                except OSError:
                    pass
            if now >= next_status:
                next_status = now + 1.0
                free = 100 - int(100 * len(self._air) / self.buffer_bytes)
                self.pty.write(self._mav.radio_status_encode(200, 190, free, 0, 0, 0, 0).pack(self._mav))

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        self._sock.close()
        self.pty.close()
