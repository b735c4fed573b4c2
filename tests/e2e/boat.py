"""End-to-end helpers: ``mavboat sitl`` as a user starts it, the truth stream, real clients."""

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
from pathlib import Path

from mavboat.mavlink import DIALECT, mavutil

ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing holds right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Boat:
    """``python -m mavboat sitl`` with two ground-station ports and a truth port on loopback."""

    def __init__(self, state_dir: Path, speedup: float = 2.0, extra: tuple[str, ...] = ()) -> None:
        self.gcs_port = free_udp_port()
        self.sdk_port = free_udp_port()
        self.truth_port = free_udp_port()
        self.truth = mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.truth_port}", dialect=DIALECT)
        self.stderr_path = state_dir / "mavboat.stderr"
        self._stderr = open(self.stderr_path, "wb")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "mavboat", "sitl", "--speedup", str(speedup),
             "--out", f"udpout:127.0.0.1:{self.gcs_port}", "--out", f"udpout:127.0.0.1:{self.sdk_port}",
             "--truth", f"udpout:127.0.0.1:{self.truth_port}", "--state-dir", str(state_dir), *extra],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._stderr, cwd=ROOT,
        )
        self.latest_truth = None

    def truth_now(self, timeout_s: float = 5.0):
        """The newest HIL_STATE_QUATERNION from the simulator (drains what is waiting)."""
        while (msg := self.truth.recv_match(type="HIL_STATE_QUATERNION", blocking=False)) is not None:
            self.latest_truth = msg
        if self.latest_truth is None:
            msg = self.truth.recv_match(type="HIL_STATE_QUATERNION", blocking=True, timeout=timeout_s)
            if msg is None:
                raise AssertionError("no ground truth from the simulator")
            self.latest_truth = msg
        return self.latest_truth

    def children(self) -> list[int]:
        try:
            with open(f"/proc/{self.proc.pid}/task/{self.proc.pid}/children") as handle:
                return [int(p) for p in handle.read().split()]
        except OSError:
            return []

    def stop(self) -> int:
        """SIGTERM, as a service manager would; return the exit status."""
        children = self.children()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            status = self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            status = self.proc.wait()
        self._stderr.close()
        self.truth.close()
        for pid in children:
            deadline = time.monotonic() + 5
            while _alive(pid) and time.monotonic() < deadline:
                time.sleep(0.05)
        self.leftover = [pid for pid in children if _alive(pid)]
        return status


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def north_east_m(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    """Small offsets in metres on a sphere (good to a fraction of a percent over tens of metres)."""
    radius = 6_371_000.0
    return (math.radians(lat - lat0) * radius, math.radians(lon - lon0) * radius * math.cos(math.radians(lat0)))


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
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 20.0) -> re.Match:
        """Wait for a console line matching ``pattern``."""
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

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self.send("exit")
                self.proc.stdin.close()
            except (BrokenPipeError, ValueError):
                pass
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
