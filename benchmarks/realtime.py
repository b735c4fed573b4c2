"""``python benchmarks/realtime.py``: speed figures of the whole system, printed, never asserted.

Three figures in one run, on this machine as it is:
1. the physics step alone, in process (the baseline: the fastest the simulation can go);
2. the closed loop (``mavboat sitl --speedup 0``: simulator, HIL link, vehicle, telemetry),
   as a real-time factor and as a ratio to the baseline;
3. the vehicle's share of one core at real-time pace (``--speedup 1``), beside the share of an
   idle Python loop woken at the same rate (the baseline: the cost of waking alone), twice:
   with the core free to enter its idle state between frames, as the machine runs by default,
   and with the core held out of it (a PM QoS request of 0 us on /dev/cpu_dma_latency, where
   this process may write it), the two runs alternating.
Simulated time is read from the vehicle's telemetry; CPU time from /proc (the scheduler's
nanosecond count, not 10 ms ticks).

Why both: on a virtual machine, a core that halts hands its physical CPU back to the host;
whatever the guest charges to the first task to run after the wake-up includes that resume
(caches and TLB refilled after other work, and now and then a stall of milliseconds). The
held figure is the vehicle's own work and an ordinary wake-up; the gap between the two is
what this machine's idle state costs, paid by any process woken twenty times a second.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import socket
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import mavboat  # noqa: E402, F401
from mavboat.mavlink import DIALECT, mavutil  # noqa: E402
from sitl.hil import DEFAULT_FRAME_STEPS  # noqa: E402

_CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
DEFAULT_LOCKSTEP_MS = DEFAULT_FRAME_STEPS * 10
WARMUP_SIM_S = 20.0
"""Simulated seconds before measuring: start-up, and the attitude filters' covariance settling
(~11.5 s at 100 Hz, after which each update costs a third as much; a boat runs for hours)."""


def _cpu_s(pid: int) -> float:
    """CPU seconds of process ``pid``: the scheduler's own count (ns) where Linux has it, else user + system ticks."""
    try:
        total_ns = 0
        for task in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{task}/schedstat") as handle:
                total_ns += int(handle.read().split()[0])
        return total_ns * 1e-9
    except (OSError, ValueError, IndexError):
        pass
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS


def wake_baseline(period_s: float, wall_s: float, core: int | None) -> float:
    """Share of a core of a Python process that only waits in select and wakes every ``period_s``.

    The floor under the vehicle's figure at real-time pace: what being woken twenty times a
    second costs on this machine before any work is done.
    """
    code = ("import select, time\n"
            f"end = time.monotonic() + {wall_s + 2.0}\n"
            f"while time.monotonic() < end: select.select([], [], [], {period_s})\n")
    proc = subprocess.Popen([sys.executable, "-c", code], preexec_fn=_pin(core))
    try:
        time.sleep(1.0)
        cpu0, wall0 = _cpu_s(proc.pid), time.monotonic()
        time.sleep(wall_s)
        return (_cpu_s(proc.pid) - cpu0) / (time.monotonic() - wall0)
    finally:
        proc.wait(wall_s + 10.0)


@contextlib.contextmanager
def cpu_held_awake(enabled: bool):
    """Keep the cores out of their idle states while the block runs (Linux PM QoS, 0 us latency).

    Yields None when the request holds, else why it could not be made (no such device, or no
    permission: it needs root). Closing the file ends the request; nothing outlives the block.
    """
    if not enabled:
        yield None
        return
    try:
        fd = os.open("/dev/cpu_dma_latency", os.O_WRONLY)
    except OSError as exc:
        yield f"/dev/cpu_dma_latency: {exc.strerror}"
        return
    try:
        os.write(fd, struct.pack("i", 0))
        yield None
    finally:
        os.close(fd)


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


def closed_loop(speedup: float, wall_s: float, core: int | None = None, lockstep_ms: int = 20,
                warmup_sim_s: float = WARMUP_SIM_S) -> dict[str, float]:
    """Run ``mavboat sitl`` for ``wall_s`` after ``warmup_sim_s``; return sim seconds per wall second and CPU shares.

    The boat runs as ``mavboat sitl`` runs by default: two ground-station outputs (here two
    loopback ports of this process, as 14550 and 14540 would be) and no truth relay.
    Simulated time is read from the vehicle's ATTITUDE.time_boot_ms, which follows the
    simulation clock in SITL.
    """
    gcs_port, second_port = _free_udp_port(), _free_udp_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", dialect=DIALECT)
    second = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    second.bind(("127.0.0.1", second_port))
    second.setblocking(False)
    with tempfile.TemporaryDirectory() as state_dir:
        proc = subprocess.Popen(
            [sys.executable, "-m", "mavboat", "--log-level", "WARNING", "sitl", "--speedup", str(speedup),
             "--out", f"udpout:127.0.0.1:{gcs_port}", "--out", f"udpout:127.0.0.1:{second_port}",
             "--state-dir", state_dir, "--lockstep-ms", str(lockstep_ms)],
            stdin=subprocess.DEVNULL, preexec_fn=_pin(core), cwd=ROOT,
        )
        try:
            started = _wait_sim_time(gcs, second, 30.0)
            sim0 = _wait_sim_time(gcs, second, 30.0 + warmup_sim_s, after_s=started + warmup_sim_s)
            wall0 = time.monotonic()
            children = _children(proc.pid)
            cpu0 = _cpu_s(proc.pid)
            sitl_cpu0 = sum(_cpu_s(c) for c in children)
            last = sim0
            deadline = wall0 + wall_s
            while time.monotonic() < deadline:
                last = _wait_sim_time(gcs, second, 5.0, after_s=last)
            wall = time.monotonic() - wall0
            cpu = _cpu_s(proc.pid) - cpu0
            sitl_cpu = sum(_cpu_s(c) for c in children) - sitl_cpu0
        finally:
            proc.terminate()
            proc.wait(10)
    gcs.close()
    second.close()
    sim = last - sim0
    return {"sim_s": sim, "wall_s": wall, "rtf": sim / wall, "vehicle_cpu": cpu / wall, "sitl_cpu": sitl_cpu / wall}


def _wait_sim_time(gcs, second: socket.socket, timeout_s: float, after_s: float = 0.0) -> float:
    """Simulated time (s) of the first ATTITUDE later than ``after_s``; the second output is drained meanwhile."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = gcs.recv_match(type="ATTITUDE", blocking=True, timeout=0.2)
        while True:
            try:
                second.recv(65535)
            except BlockingIOError:
                break
        if msg is not None and msg.time_boot_ms * 1e-3 > after_s:
            return msg.time_boot_ms * 1e-3
    raise RuntimeError("no ATTITUDE from the vehicle")


def _median_run(runs: list[dict[str, float]], key: str) -> tuple[dict[str, float], list[float]]:
    """The run whose ``key`` is the (low) median, and every run's ``key``, for the printed range."""
    values = [run[key] for run in runs]
    return runs[values.index(statistics.median_low(values))], values


def main(argv: list[str] | None = None) -> int:
    """Run the three measurements and print them beside their baselines; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="wall time of each closed-loop run at --speedup 0")
    parser.add_argument("--real-seconds", type=float, default=30.0,
                        help="wall time of each run at real-time pace (the noisiest figure: longer runs)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per configuration; the median is printed with the range (a shared machine is noisy)")
    parser.add_argument("--lockstep-ms", type=int, nargs="+", default=[DEFAULT_LOCKSTEP_MS, 20],
                        help="lockstep frame lengths to run (mavboat sitl --lockstep-ms)")
    parser.add_argument("--core", type=int, default=0,
                        help="pin simulator and vehicle to this one core (-1: let the system spread them)")
    parser.add_argument("--held", action=argparse.BooleanOptionalAction, default=True,
                        help="also measure real-time pace with the cores held out of idle (needs root)")
    args = parser.parse_args(argv)
    core = None if args.core < 0 else args.core
    others = os.sched_getaffinity(0) - {core}
    if core is not None and others:
        os.sched_setaffinity(0, others)  # this process reads the truth: keep it off the measured core
    step_s = physics_baseline(20000)
    physics_rtf = 0.01 / step_s
    where = f"both processes on core {core}" if core is not None else "processes spread over the cores"
    print(f"mavboat bench ({where})")
    print(f"physics step alone (baseline) : {step_s * 1e6:8.1f} us/step = {physics_rtf:8.0f}x real time")
    for lockstep_ms in args.lockstep_ms:
        label = f"lockstep {lockstep_ms} ms" + (" (default)" if lockstep_ms == DEFAULT_LOCKSTEP_MS else "")
        middle, rtf = _median_run([closed_loop(0.0, args.seconds, core, lockstep_ms) for _ in range(args.repeat)], "rtf")
        print(f"{label}, --speedup 0 : {middle['rtf']:7.1f}x real time (median of {args.repeat} runs of "
              f"{args.seconds:.0f} s, range {min(rtf):.1f}-{max(rtf):.1f}); {middle['rtf'] / physics_rtf:.3f} of the "
              f"baseline; CPU per simulated second: vehicle {middle['vehicle_cpu'] / middle['rtf'] * 1e3:5.2f} ms, "
              f"simulator {middle['sitl_cpu'] / middle['rtf'] * 1e3:5.2f} ms")
        modes = (False, True) if args.held else (False,)
        results: dict[bool, tuple[list[float], list[dict[str, float]]]] = {held: ([], []) for held in modes}
        refusals: dict[bool, str] = {}
        for _ in range(args.repeat):
            for held in modes:  # alternately, so that both see the machine as it was
                with cpu_held_awake(held) as refused:
                    if refused:
                        refusals[held] = refused
                        continue
                    floors, runs = results[held]
                    floors.append(wake_baseline(lockstep_ms * 1e-3, args.real_seconds, core))
                    runs.append(closed_loop(1.0, args.real_seconds, core, lockstep_ms))
        for held in modes:
            idle = "core held out of idle" if held else "idle states allowed"
            if held in refusals:
                print(f"{label}, --speedup 1, {idle}: not measured ({refusals[held]})")
                continue
            floors, runs = results[held]
            middle, share = _median_run(runs, "vehicle_cpu")
            print(f"{label}, --speedup 1, {idle}: {middle['rtf']:5.3f}x real time; CPU: vehicle "
                  f"{middle['vehicle_cpu'] * 100:5.2f} % of a core (median of {len(runs)} runs of "
                  f"{args.real_seconds:.0f} s, range {min(share) * 100:.2f}-{max(share) * 100:.2f}), simulator "
                  f"{middle['sitl_cpu'] * 100:5.2f} %; an idle Python loop woken every {lockstep_ms} ms "
                  f"(baseline): {statistics.median(floors) * 100:.2f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
