"""``python benchmarks/first_heartbeat.py -- COMMAND ...``: seconds from start to the boat's first HEARTBEAT.

Listens on UDP 127.0.0.1:14550 (where ``mavboat sitl`` sends by default) before it starts
COMMAND in a process group of its own, prints the wall-clock seconds until a HEARTBEAT from
a surface boat arrives, then stops that process group (SIGTERM, SIGKILL after 15 s). For the
fresh-clone figure, COMMAND is a new clone's ``scripts/sitl``, so the set-up is counted:

    d=$(mktemp -d) && git clone -q . "$d/p" && python benchmarks/first_heartbeat.py -- "$d/p/scripts/sitl"

COMMAND's own output goes to stderr; stdout has the figure alone.
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

STOP_GRACE_S = 15.0


def boat_heartbeat(parser: mavlink.MAVLink, datagram: bytes) -> bool:
    """True when ``datagram`` holds a HEARTBEAT of a surface boat (one datagram may hold several frames)."""
    messages = parser.parse_buffer(datagram) or []
    return any(m.get_type() == "HEARTBEAT" and m.type == mavlink.MAV_TYPE_SURFACE_BOAT for m in messages)


def wait_for_heartbeat(sock: socket.socket, process: subprocess.Popen, timeout_s: float) -> float | None:
    """Seconds until the first boat HEARTBEAT on ``sock``; None when ``process`` ends or time runs out first."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    start = time.monotonic()
    sock.settimeout(0.2)
    while time.monotonic() - start < timeout_s and process.poll() is None:
        try:
            datagram = sock.recv(65536)
        except socket.timeout:
            continue
        if boat_heartbeat(parser, datagram):
            return time.monotonic() - start
    return None


def stop_group(process: subprocess.Popen) -> None:
    """SIGTERM to the process group led by ``process``; SIGKILL to it if it has not ended in time."""
    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(STOP_GRACE_S)
    except ProcessLookupError:
        return
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


def main(argv: list[str] | None = None) -> int:
    """Run the measurement; exit status 1 when no HEARTBEAT came."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=14550, help="UDP port on 127.0.0.1 to listen on (default 14550)")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds to wait before giving up (default 900)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the command to start, after --")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("a command is needed, e.g. -- scripts/sitl")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(("127.0.0.1", args.port))
        except OSError as exc:
            print(f"first_heartbeat: cannot listen on 127.0.0.1:{args.port}: {exc}", file=sys.stderr)
            return 2
        # The command's output to file descriptor 2, our stderr: stdout holds the figure alone.
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=2, start_new_session=True)
        try:
            seconds = wait_for_heartbeat(sock, process, args.timeout)
        finally:
            stop_group(process)
    if seconds is None:
        print(f"first_heartbeat: no HEARTBEAT (command exit status {process.returncode})", file=sys.stderr)
        return 1
    print(f"{seconds:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
