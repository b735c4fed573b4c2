"""``python benchmarks/realtime.py``: speed figures of the whole system, printed, never asserted.

Three figures in one run, on this machine as it is:
1. the physics step alone, in process (the baseline: the fastest the simulation can go);
2. the closed loop (``mavboat sitl --speedup 0``: simulator, HIL link, vehicle, telemetry),
   as a real-time factor and as a ratio to the baseline;
3. the vehicle's share of one core at real-time pace (``--speedup 1``).
Simulated time is read from the ground-truth stream; CPU time from /proc.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time

import mavboat  # noqa: F401
from mavboat.mavlink import DIALECT, mavutil

_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid``."""
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as handle:
            return [int(p) for p in handle.read().split()]
    except OSError:
        return []


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def physics_baseline(steps: int) -> float:
    """Seconds per physics step of the in-process model (rudder and throttle held)."""
    from sitl.scenario import Scenario
    from sitl.simulation import Simulation

    sim = Simulation(Scenario.default())
    for _ in range(200):
        sim.step(0.1, 0.5)
    started = time.perf_counter()
    for _ in range(steps):
        sim.step(0.1, 0.5)
    return (time.perf_counter() - started) / steps


def _pin(core: int | None):
    """preexec_fn that pins the child (and so its simulator) to one core."""
    if core is None:
        return None
    return lambda: os.sched_setaffinity(0, {core})


def closed_loop(speedup: float, wall_s: float, core: int | None = None, lockstep_ms: int = 20) -> dict[str, float]:
    """Run ``mavboat sitl`` for ``wall_s``; return sim seconds per wall second and CPU shares."""
    truth_port, gcs_port = _free_udp_port(), _free_udp_port()
    truth = mavutil.mavlink_connection(f"udpin:127.0.0.1:{truth_port}", dialect=DIALECT)
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", dialect=DIALECT)
    with tempfile.TemporaryDirectory() as state_dir:
        proc = subprocess.Popen(
            [sys.executable, "-m", "mavboat", "--log-level", "WARNING", "sitl", "--speedup", str(speedup),
             "--out", f"udpout:127.0.0.1:{gcs_port}", "--truth", f"udpout:127.0.0.1:{truth_port}",
             "--state-dir", state_dir, "--lockstep-ms", str(lockstep_ms)],
            stdin=subprocess.DEVNULL, preexec_fn=_pin(core),
        )
        try:
            first = _wait_truth(truth, 30.0)
            sim0, wall0 = first, time.monotonic()
            children = _children(proc.pid)
            cpu0 = _cpu_s(proc.pid)
            sitl_cpu0 = sum(_cpu_s(c) for c in children)
            last = sim0
            deadline = wall0 + wall_s
            while time.monotonic() < deadline:
                msg = truth.recv_match(type="HIL_STATE_QUATERNION", blocking=True, timeout=0.2)
                if msg is not None:
                    last = msg.time_usec * 1e-6
                while gcs.recv_match(blocking=False) is not None:
                    pass
            wall = time.monotonic() - wall0
            cpu = _cpu_s(proc.pid) - cpu0
            sitl_cpu = sum(_cpu_s(c) for c in children) - sitl_cpu0
        finally:
            proc.terminate()
            proc.wait(10)
    truth.close()
    gcs.close()
    sim = last - sim0
    return {"sim_s": sim, "wall_s": wall, "rtf": sim / wall, "vehicle_cpu": cpu / wall, "sitl_cpu": sitl_cpu / wall}


def _wait_truth(truth, timeout_s: float) -> float:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = truth.recv_match(type="HIL_STATE_QUATERNION", blocking=True, timeout=0.5)
        if msg is not None:
            return msg.time_usec * 1e-6
    raise RuntimeError("no ground truth from the simulator")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0, help="wall time of each closed-loop run")
    parser.add_argument("--core", type=int, default=0,
                        help="pin simulator and vehicle to this one core (-1: let the system spread them)")
    args = parser.parse_args(argv)
    core = None if args.core < 0 else args.core
    step_s = physics_baseline(20000)
    physics_rtf = 0.01 / step_s
    where = f"both processes on core {core}" if core is not None else "processes spread over the cores"
    print(f"mavboat bench ({where})")
    print(f"physics step alone (baseline) : {step_s * 1e6:8.1f} us/step = {physics_rtf:8.0f}x real time")
    for lockstep_ms in (20, 50):
        fast = closed_loop(0.0, args.seconds, core, lockstep_ms)
        print(f"lockstep {lockstep_ms} ms, --speedup 0 : {fast['rtf']:7.1f}x real time "
              f"({fast['sim_s']:.0f} s simulated in {fast['wall_s']:.0f} s); {fast['rtf'] / physics_rtf:.3f} of the baseline; "
              f"CPU: vehicle {fast['vehicle_cpu'] * 100:5.1f} %, simulator {fast['sitl_cpu'] * 100:5.1f} %")
        real = closed_loop(1.0, args.seconds, core, lockstep_ms)
        print(f"lockstep {lockstep_ms} ms, --speedup 1 : {real['rtf']:7.3f}x real time; "
              f"CPU: vehicle {real['vehicle_cpu'] * 100:5.2f} % of a core, simulator {real['sitl_cpu'] * 100:5.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
