"""``python benchmarks/first_heartbeat.py``: seconds to a boat's first HEARTBEAT, and the command stopped after."""

import socket
import sys
import time
from pathlib import Path

from benchmarks import first_heartbeat

FAKE_BOAT = """
import socket, subprocess, sys, time
from pymavlink.dialects.v20 import ardupilotmega as m
port, mav_type, pid_file = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
open(pid_file, "w").write(f"{child.pid}")
mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
frame = mav.heartbeat_encode(mav_type, m.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0).pack(mav)
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
time.sleep(0.3)
for _ in range(20):
    sock.sendto(frame, ("127.0.0.1", port))
    time.sleep(0.05)
"""


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def gone(pid: int, timeout_s: float = 5.0) -> bool:
    """True once ``pid`` has ended (absent, or a zombie waiting for its reaper)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        status = Path(f"/proc/{pid}/status")
        if not status.exists() or "\nState:\tZ" in status.read_text():
            return True
        time.sleep(0.05)
    return False


def run(port: int, mav_type: int, tmp_path: Path) -> int:
    pid_file = tmp_path / "child.pid"
    command = ["--port", str(port), "--timeout", "20", "--", sys.executable, "-c", FAKE_BOAT, str(port),
               str(mav_type), str(pid_file)]
    status = first_heartbeat.main(command)
    assert gone(int(pid_file.read_text())), "the command's own child outlived the measurement"
    return status


def test_prints_the_seconds_to_a_boat_heartbeat_and_stops_the_whole_process_group(tmp_path, capsys):
    assert run(free_udp_port(), first_heartbeat.mavlink.MAV_TYPE_SURFACE_BOAT, tmp_path) == 0
    seconds = float(capsys.readouterr().out)
    assert 0.3 <= seconds < 10.0


def test_a_heartbeat_of_another_kind_is_not_the_boat(tmp_path, capsys):
    assert run(free_udp_port(), first_heartbeat.mavlink.MAV_TYPE_GCS, tmp_path) == 1
    assert capsys.readouterr().out == ""


def test_a_port_already_bound_is_refused_before_the_command_starts(tmp_path):
    started = tmp_path / "started"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        command = [sys.executable, "-c", f"open({str(started)!r}, 'w')"]
        assert first_heartbeat.main(["--port", str(port), "--", *command]) == 2
    assert not started.exists()
