"""The hardware backend on ptys: the reference IO board and a GPS feeder, unplugged and plugged back."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from mavboat.clock import MonotonicClock
from mavboat.hal.config import BoatConfig, GpsConfig, IoConfig
from mavboat.hal.hardware import HardwareBackend
from mavboat.hal.reference_board import ReferenceBoard, StillBoat
from mavboat.state import ActuatorCommand, GpsFix, ImuSample, RcInput
from tests.hardware.feeders import Fix, nmea_epoch
from tests.hardware.ptys import Pty

FIX = Fix(-33.85, 151.21, 1.0, (0.5, 0.0, 0.0))


class Bench:
    """Backend, board and feeder, pumped together for a while."""

    def __init__(self, tmp_path: Path) -> None:
        self.gps_pty, self.io_pty = Pty(tmp_path / "gps"), Pty(tmp_path / "io")
        config = BoatConfig(tmp_path / "boat.toml", GpsConfig(self.gps_pty.path, 38400, "nmea", 0.1),
                            IoConfig(self.io_pty.path, 115200), ())
        self.clock = MonotonicClock()
        self.backend = HardwareBackend(config, self.clock, 1)
        self.backend.open()
        self.hardware = StillBoat()
        self.board = ReferenceBoard(self.io_pty.fd, self.hardware)
        self.events: list = []
        self.notices: list[str] = []
        self.command = ActuatorCommand(0.5, 0.4)
        self.commanding = True
        self._next_fix_s = 0.0

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            now = time.monotonic()
            if self.io_pty.fd is not None:
                self.board.fd = self.io_pty.fd
                self.board.step(now)
            if now >= self._next_fix_s:
                self._next_fix_s = now + 0.1
                self.gps_pty.write(nmea_epoch(FIX, now))
            self.events += self.backend.poll()
            if self.commanding:
                self.backend.write(self.command, True)
            self.notices += [n.text for n in self.backend.drain_notices()]
            time.sleep(0.002)

    def of(self, kind) -> list:
        return [e for e in self.events if isinstance(e, kind)]

    def close(self) -> None:
        self.backend.close()
        self.gps_pty.close()
        self.io_pty.close()


@pytest.fixture
def bench(tmp_path: Path):
    bench = Bench(tmp_path)
    yield bench
    bench.close()


def test_samples_come_in_and_servos_go_out(bench: Bench) -> None:
    bench.pump(1.0)
    imu, rc, gps = bench.of(ImuSample), bench.of(RcInput), bench.of(GpsFix)
    assert 30 <= len(imu) <= 60, "SCALED_IMU at 50 Hz (fewer on a busy machine)"
    assert imu[-1].accel_m_s2 == pytest.approx((0.0, 0.0, -9.80665), abs=0.01)
    assert imu[-1].mag_t == pytest.approx((24e-6, 0.0, 41.6e-6), abs=1e-7)
    assert all(b.time_s >= a.time_s for a, b in zip(imu, imu[1:]))
    assert len(rc) >= 12 and rc[-1].channels_us[7] == 1000
    assert 5 <= len(gps) <= 11 and gps[-1].lat_deg == pytest.approx(-33.85)
    assert gps[-1].time_s == pytest.approx(time.monotonic() - bench.clock._start - 0.1, abs=0.15)
    assert bench.hardware.outputs_us == (1750, 1700), "servo1 rudder, servo3 throttle"
    assert bench.backend.board_alive and "IO board up" in bench.notices


def test_the_board_goes_safe_without_servo_frames(bench: Bench) -> None:
    bench.pump(0.3)
    assert bench.hardware.outputs_us == (1750, 1700)
    bench.commanding = False
    bench.pump(0.7)
    assert bench.board.safe and bench.hardware.outputs_us == (1500, 1500)


def test_unplugged_ports_are_announced_and_reopened(bench: Bench) -> None:
    bench.pump(0.3)
    bench.gps_pty.unplug()
    bench.io_pty.unplug()
    bench.pump(0.8)
    assert "GPS port lost" in bench.notices and "IO board port lost" in bench.notices
    assert "IO board lost: motor stopped" in bench.notices and not bench.backend.board_alive
    bench.events.clear()
    bench.gps_pty.plug()
    bench.io_pty.plug()
    bench.pump(1.2)
    assert "GPS port back" in bench.notices and "IO board port back" in bench.notices
    assert bench.notices[-1] == "IO board up" or "IO board up" in bench.notices[-3:]
    assert bench.of(GpsFix) and bench.of(ImuSample) and bench.backend.board_alive


def test_a_receiver_without_signal_sends_no_channels(bench: Bench) -> None:
    bench.hardware.rc = lambda: None
    bench.pump(0.5)
    assert bench.of(ImuSample) and not bench.of(RcInput), "silence, for the RC failsafe to act on"
