"""End-to-end helpers: ``mavboat sitl`` as a user starts it, the truth stream, real clients.

Everything binds or sends to 127.0.0.1 only. Every class here owns processes or sockets and
has a ``close``/``stop`` that the fixtures call in ``finally``.
"""

from __future__ import annotations

import math
import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from mavboat.mavlink import DIALECT, mavlink, mavutil

ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
EARTH_RADIUS_M = 6_371_000.0
"""Mean Earth radius; plenty for offsets of tens of metres."""
STOP_TIMEOUT_S = 15.0
"""Wall time a stopped ``mavboat sitl`` gets to exit before it is killed."""


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing holds right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wrap_pi(angle_rad: float) -> float:
    """``angle_rad`` wrapped to (-pi, pi]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Heading (ZYX yaw) of a NED-to-FRD attitude quaternion, radians, 0 north, clockwise +."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def north_east_m(lat0_deg: float, lon0_deg: float, lat_deg: float, lon_deg: float) -> tuple[float, float]:
    """Offset of (lat, lon) from (lat0, lon0) in metres north and east (flat Earth, tens of metres)."""
    north_m = math.radians(lat_deg - lat0_deg) * EARTH_RADIUS_M
    east_m = math.radians(math.remainder(lon_deg - lon0_deg, 360.0)) * EARTH_RADIUS_M * math.cos(math.radians(lat0_deg))
    return north_m, east_m


@dataclass(frozen=True)
class TruthSample:
    """The boat as it really is at one instant, from the simulator's HIL_STATE_QUATERNION (SI, NED)."""

    time_s: float
    """Simulation time (the message's time_usec)."""
    lat_deg: float
    lon_deg: float
    yaw_rad: float
    """Heading of the hull, 0 north, clockwise positive, (-pi, pi]."""
    vel_north_m_s: float
    vel_east_m_s: float

    @property
    def speed_m_s(self) -> float:
        """Speed over ground."""
        return math.hypot(self.vel_north_m_s, self.vel_east_m_s)

    @classmethod
    def from_message(cls, msg: mavlink.MAVLink_hil_state_quaternion_message) -> "TruthSample":
        """Decode HIL_STATE_QUATERNION (degE7, cm/s)."""
        return cls(
            time_s=msg.time_usec * 1e-6, lat_deg=msg.lat * 1e-7, lon_deg=msg.lon * 1e-7,
            yaw_rad=yaw_from_quaternion(*msg.attitude_quaternion),
            vel_north_m_s=msg.vx * 0.01, vel_east_m_s=msg.vy * 0.01,
        )


def unwrapped_yaw_change_rad(samples: list[TruthSample]) -> float:
    """Total heading change over ``samples``, clockwise positive, without wrapping at +-pi."""
    return sum(wrap_pi(b.yaw_rad - a.yaw_rad) for a, b in zip(samples, samples[1:]))


def off_heading_chords_rad(samples: list[TruthSample], spacing_s: float, tolerance_rad: float) -> list[float]:
    """Angles between each chord of the track (``spacing_s`` apart) and the mean heading along it.

    Returns the angles (radians) that exceed ``tolerance_rad``; empty when the boat goes where it points.
    """
    chords = []
    start = samples[0]
    for sample in samples[1:]:
        if sample.time_s - start.time_s < spacing_s:
            continue
        north, east = north_east_m(start.lat_deg, start.lon_deg, sample.lat_deg, sample.lon_deg)
        mean_heading = start.yaw_rad + 0.5 * wrap_pi(sample.yaw_rad - start.yaw_rad)
        chords.append(abs(wrap_pi(math.atan2(east, north) - mean_heading)))
        start = sample
    assert len(chords) >= 3, "too few chords to judge the track"
    return [angle for angle in chords if angle > tolerance_rad]


class TruthStream:
    """Listens on the truth port on a thread and keeps every sample, so none is stale or lost.

    A socket left unread fills up and then drops the newest datagrams, so the truth is read
    all the time, not only when a test looks at it.
    """

    def __init__(self, port: int) -> None:
        self.port = port
        self._conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect=DIALECT)
        self._samples: list[TruthSample] = []
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._read, name=f"truth:{port}", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while not self._stopping.is_set():
            msg = self._conn.recv_match(type="HIL_STATE_QUATERNION", blocking=True, timeout=0.2)
            if msg is None:
                continue
            sample = TruthSample.from_message(msg)
            with self._arrived:
                self._samples.append(sample)
                self._arrived.notify_all()

    def wait_for(self, predicate: Callable[[TruthSample], bool], timeout_s: float, what: str) -> TruthSample:
        """The first sample from now on for which ``predicate`` holds; AssertionError after ``timeout_s`` wall."""
        deadline = time.monotonic() + timeout_s
        with self._arrived:
            seen = len(self._samples)
            while True:
                for sample in self._samples[seen:]:
                    if predicate(sample):
                        return sample
                seen = len(self._samples)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    last = self._samples[-1] if self._samples else None
                    raise AssertionError(f"truth never showed {what} within {timeout_s:.0f} s; last: {last}")
                self._arrived.wait(remaining)

    def latest(self, timeout_s: float = 5.0) -> TruthSample:
        """The newest sample (waits for the first one)."""
        with self._lock:
            if self._samples:
                return self._samples[-1]
        return self.wait_for(lambda _: True, timeout_s, "any sample")

    def wait_sim_s(self, duration_s: float, timeout_s: float) -> TruthSample:
        """Wait until simulation time has moved on by ``duration_s``; return that sample."""
        end_s = self.latest().time_s + duration_s
        return self.wait_for(lambda s: s.time_s >= end_s, timeout_s, f"simulation time {end_s:.1f} s")

    def between(self, start_s: float, end_s: float) -> list[TruthSample]:
        """Every sample with start_s <= time_s <= end_s (simulation time)."""
        with self._lock:
            return [s for s in self._samples if start_s <= s.time_s <= end_s]

    def close(self) -> None:
        """Stop the reader and release the port."""
        self._stopping.set()
        self._thread.join(2.0)
        self._conn.close()


class Boat:
    """``python -m mavboat sitl`` with ground-station ports and a truth port on loopback.

    By default the boat sends (udpout) to two ports, ``gcs_port`` and ``sdk_port``, where the
    clients listen; ``outputs`` replaces them (for example a udpin port the test sends to).
    Parameters and missions persist in ``workdir/state``; stderr goes to ``workdir/mavboat.stderr``;
    ``extra`` options are appended to the command line.
    """

    def __init__(self, workdir: Path, speedup: float = 2.0, extra: tuple[str, ...] = (),
                 outputs: tuple[str, ...] | None = None) -> None:
        self.speedup = speedup
        self.gcs_port = free_udp_port()
        self.sdk_port = free_udp_port()
        if outputs is None:
            outputs = (f"udpout:127.0.0.1:{self.gcs_port}", f"udpout:127.0.0.1:{self.sdk_port}")
        self.truth = TruthStream(free_udp_port())
        self.stderr_path = workdir / "mavboat.stderr"
        self._stderr = open(self.stderr_path, "wb")
        out_args = [arg for url in outputs for arg in ("--out", url)]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "mavboat", "sitl", "--speedup", str(speedup), *out_args,
             "--truth", f"udpout:127.0.0.1:{self.truth.port}", "--state-dir", str(workdir / "state"), *extra],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._stderr, cwd=ROOT,
            start_new_session=True,  # its own process group, so a test can "press Ctrl-C" on it alone
        )
        self.leftover: list[int] = []

    def wall_s(self, sim_s: float) -> float:
        """A generous wall-clock allowance for ``sim_s`` of simulation time at this speed-up."""
        return sim_s / self.speedup * 2.0 + 5.0

    def truth_now(self, timeout_s: float = 5.0) -> TruthSample:
        """The newest ground truth."""
        return self.truth.latest(timeout_s)

    def stderr_text(self) -> str:
        """What ``mavboat sitl`` has written to stderr so far (it writes the file itself)."""
        return self.stderr_path.read_text(errors="replace")

    def children(self) -> list[int]:
        """Process ids of the children of ``mavboat sitl`` (the simulator)."""
        return children_of(self.proc.pid)

    def stop(self, sig: signal.Signals = signal.SIGTERM, whole_group: bool = False) -> int:
        """Send ``sig`` (SIGTERM, as a service manager would); return the exit status.

        ``whole_group`` sends it to the process group, as a terminal does on Ctrl-C.
        Afterwards ``leftover`` lists the children still alive 5 s after the parent exited
        (they are then killed, so that no test leaves a simulator behind).
        """
        children = self.children()
        if self.proc.poll() is None:
            if whole_group:
                os.killpg(self.proc.pid, sig)
            else:
                self.proc.send_signal(sig)
        try:
            status = self.proc.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            status = self.proc.wait()
        self._stderr.close()
        self.truth.close()
        for pid in children:
            deadline = time.monotonic() + 5
            while is_alive(pid) and time.monotonic() < deadline:
                time.sleep(0.05)
        self.leftover = [pid for pid in children if is_alive(pid)]
        for pid in self.leftover:
            kill_quietly(pid)
        return status


def children_of(pid: int) -> list[int]:
    """Process ids of the direct children of ``pid`` (Linux /proc)."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as handle:
            return [int(p) for p in handle.read().split()]
    except OSError:
        return []


def is_alive(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def kill_quietly(pid: int) -> None:
    """SIGKILL one process this test started (a child left behind), ignoring one already gone."""
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


class GcsClient:
    """A bare pymavlink ground station (255/190 unless told) that sends to a vehicle's udpin port."""

    def __init__(self, port: int, sysid: int = 255, compid: int = 190) -> None:
        self.sysid = sysid
        self.compid = compid
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", dialect=DIALECT, source_system=sysid, source_component=compid)

    def heartbeat(self) -> None:
        """One GCS HEARTBEAT (it also tells a udpin vehicle where to send)."""
        self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command_long(self, command: int, *params: float) -> None:
        """COMMAND_LONG to vehicle 1/1; missing params are 0."""
        padded = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(1, 1, command, 0, *padded)

    def receive(self, timeout_s: float) -> mavlink.MAVLink_message | None:
        """The next message, or None after ``timeout_s``."""
        return self.conn.recv_match(blocking=True, timeout=timeout_s)

    def ack_for(self, command: int, timeout_s: float = 3.0) -> mavlink.MAVLink_message | None:
        """The COMMAND_ACK for ``command`` addressed to this client, or None."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=remaining)
            if msg is not None and msg.command == command and self.is_addressed(msg):
                return msg
        return None

    def is_addressed(self, msg: mavlink.MAVLink_message) -> bool:
        """True when ``msg`` (with target_system/target_component) is addressed to this client."""
        return (msg.target_system, msg.target_component) == (self.sysid, self.compid)

    def wait_for(self, kinds: str | list[str], timeout_s: float, what: str,
                 predicate: Callable[[mavlink.MAVLink_message], bool] = lambda _: True) -> mavlink.MAVLink_message:
        """The next message of ``kinds`` from vehicle 1/1 for which ``predicate`` holds; AssertionError after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type=kinds, blocking=True, timeout=remaining)
            if msg is not None and (msg.get_srcSystem(), msg.get_srcComponent()) == (1, 1) and predicate(msg):
                return msg
        raise AssertionError(f"the boat never sent {what} within {timeout_s:.0f} s")

    def set_param(self, name: str, value: float, timeout_s: float = 5.0) -> float:
        """PARAM_SET ``name`` (typed as the boat declares it); the value the boat echoes."""
        current = self.read_param(name, timeout_s)
        self.conn.mav.param_set_send(1, 1, name.encode(), value, current.param_type)
        echo = self.wait_for("PARAM_VALUE", timeout_s, f"PARAM_VALUE {name}",
                             lambda m: m.param_id.rstrip("\0") == name)
        return echo.param_value

    def read_param(self, name: str, timeout_s: float = 5.0) -> mavlink.MAVLink_param_value_message:
        """PARAM_REQUEST_READ by name; the boat's PARAM_VALUE."""
        self.conn.mav.param_request_read_send(1, 1, name.encode(), -1)
        return self.wait_for("PARAM_VALUE", timeout_s, f"PARAM_VALUE {name}", lambda m: m.param_id.rstrip("\0") == name)

    def set_mode(self, custom_mode: int, timeout_s: float = 5.0) -> int:
        """MAV_CMD_DO_SET_MODE to Rover mode ``custom_mode``; the ACK's result."""
        command = mavlink.MAV_CMD_DO_SET_MODE
        self.command_long(command, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)
        ack = self.ack_for(command, timeout_s)
        assert ack is not None, f"no COMMAND_ACK for mode {custom_mode}"
        return ack.result

    def arm(self, timeout_s: float = 5.0) -> int:
        """MAV_CMD_COMPONENT_ARM_DISARM(1); the ACK's result."""
        command = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
        self.command_long(command, 1)
        ack = self.ack_for(command, timeout_s)
        assert ack is not None, "no COMMAND_ACK for arming"
        return ack.result

    def upload_mission(self, items: "list[MissionWireItem]", timeout_s: float = 10.0) -> int:
        """Upload ``items`` (seq 0 = home) by the mission protocol, answering each request; the MISSION_ACK type."""
        self.conn.mav.mission_count_send(1, 1, len(items), mavlink.MAV_MISSION_TYPE_MISSION)
        deadline = time.monotonic() + timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.wait_for(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], remaining,
                                "a mission request or ack", self.is_addressed)
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            item = items[msg.seq]
            self.conn.mav.mission_item_int_send(
                1, 1, msg.seq, item.frame, item.command, int(msg.seq == 0), int(item.autocontinue),
                item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z,
                mavlink.MAV_MISSION_TYPE_MISSION)
        raise AssertionError(f"mission upload not finished within {timeout_s:.0f} s")

    def download_mission(self, timeout_s: float = 10.0) -> "list[MissionWireItem]":
        """The boat's mission (seq 0 = home) by MISSION_REQUEST_LIST and one MISSION_REQUEST_INT per item."""
        self.conn.mav.mission_request_list_send(1, 1, mavlink.MAV_MISSION_TYPE_MISSION)
        count = self.wait_for("MISSION_COUNT", timeout_s, "MISSION_COUNT", self.is_addressed).count
        items = []
        for seq in range(count):
            self.conn.mav.mission_request_int_send(1, 1, seq, mavlink.MAV_MISSION_TYPE_MISSION)
            msg = self.wait_for("MISSION_ITEM_INT", timeout_s, f"MISSION_ITEM_INT {seq}",
                                lambda m, seq=seq: self.is_addressed(m) and m.seq == seq)
            items.append(MissionWireItem.from_message(msg))
        self.conn.mav.mission_ack_send(1, 1, mavlink.MAV_MISSION_ACCEPTED, mavlink.MAV_MISSION_TYPE_MISSION)
        return items

    def close(self) -> None:
        """Release the socket."""
        self.conn.close()


@dataclass(frozen=True)
class MissionWireItem:
    """The fields of one MISSION_ITEM_INT that a round trip must keep (lat/lon in degE7)."""

    frame: int
    command: int
    autocontinue: bool
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @classmethod
    def from_message(cls, msg: mavlink.MAVLink_mission_item_int_message) -> "MissionWireItem":
        """Decode MISSION_ITEM_INT."""
        return cls(msg.frame, msg.command, bool(msg.autocontinue), msg.param1, msg.param2, msg.param3,
                   msg.param4, msg.x, msg.y, msg.z)

    @classmethod
    def from_item(cls, item: object) -> "MissionWireItem":
        """From anything with MISSION_ITEM_INT's attribute names (``mission.items.MissionItem``, MAVSDK's)."""
        return cls(int(item.frame), int(item.command), bool(item.autocontinue), float(item.param1),
                   float(item.param2), float(item.param3), float(item.param4), int(item.x), int(item.y),
                   float(item.z))


def run_mavboat(args: list[str], cwd: Path, timeout_s: float = 30.0) -> subprocess.CompletedProcess:
    """Run ``python -m mavboat ARGS`` to completion; stdout and stderr as text."""
    return subprocess.run(
        [sys.executable, "-m", "mavboat", *args], cwd=cwd, stdin=subprocess.DEVNULL,
        capture_output=True, text=True, timeout=timeout_s,
    )


class MavProxy:
    """MAVProxy as a user runs it, typed at through stdin, its console read line by line."""

    def __init__(self, port: int, workdir: Path) -> None:
        self.proc = subprocess.Popen(
            [str(VENV_BIN / "mavproxy.py"), f"--master=udpin:127.0.0.1:{port}", "--no-state",
             "--default-modules=mode,param,cmdlong,rc,wp,arm,link,signing,log,misc,ftp",
             "--streamrate=4"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=workdir,
            text=True, bufsize=1,
        )
        self.lines: "queue.Queue[str]" = queue.Queue()
        self.transcript: list[str] = []
        threading.Thread(target=self._read, name="mavproxy-console", daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        """Type one command line."""
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 20.0) -> re.Match:
        """Wait for a console line matching ``pattern``; the lines before it are consumed."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            self.transcript.append(line)
            match = regex.search(line)
            if match:
                return match
        raise AssertionError(f"MAVProxy never printed {pattern!r}; last lines:\n" + "\n".join(self.transcript[-30:]))

    def fetched_param(self, name: str, timeout_s: float = 5.0) -> float:
        """``param fetch NAME``: the value the boat itself reports now."""
        self.send(f"param fetch {name}")
        return float(self.expect(rf"\b{name} = (-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)", timeout_s).group(1))

    def wait_param(self, name: str, value: float, timeout_s: float = 10.0) -> float:
        """Fetch ``name`` from the boat until it reads ``value`` (MAVProxy sends a set when idle); the last read."""
        deadline = time.monotonic() + timeout_s
        while abs((read := self.fetched_param(name)) - value) > 1e-5 and time.monotonic() < deadline:
            time.sleep(0.2)
        return read

    def close(self) -> None:
        """``exit`` on the console, then end of input; killed if it lingers."""
        if self.proc.poll() is None:
            try:
                self.send("exit")
                self.proc.stdin.close()
            except (BrokenPipeError, ValueError, OSError):
                pass
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
