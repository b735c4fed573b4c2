"""The whole system in one process: the simulator stepped directly, the vehicle fed its HIL messages.

A public tool for tests, benchmarks, tuning sweeps and users' own scripts. The messages are
the ones ``python -m sitl`` sends, decoded by the vehicle's own HIL backend, and the
vehicle's answer is decoded by pymavlink, so the conversion path is the real one; only the
UDP hop is left out, which makes a five-cycle mission a few seconds of computer time.
This is the one module of mavboat that imports the simulator: the vehicle itself only
ever talks to it over the HIL link.

    from mavboat.closed_loop import ClosedLoop
    loop = ClosedLoop(state_dir, params={"NAV_TYPE": 1})
    loop.wait_ready(); loop.arm()
    loop.vehicle.modes.set_mode(ModeNumber.AUTO, "script")
    loop.run(120.0)
    print(loop.sim.truth())
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import time
from collections.abc import Callable
from pathlib import Path

from mavboat.clock import SimClock
from mavboat.hal.sitl import HilBackend, InProcessHilLink
from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import DIALECT, mavlink, mavutil
from mavboat.vehicle import Vehicle, VehicleConfig
from sitl.hil import DEFAULT_FRAME_STEPS, commands_from_controls, sensor_messages
from sitl.scenario import Scenario
from sitl.simulation import Simulation

GCS_SYSID, GCS_COMPID = 255, 190


class ClosedLoop:
    """A Simulation and a Vehicle in lockstep, with a ground-station port on 127.0.0.1.

    Parameters
    ----------
    state_dir
        Where the vehicle keeps its parameters and missions (a fresh folder for a fresh boat).
    scenario
        The simulated world (default: ``Scenario.default()``, the seed's Lake Vicchio).
    seed
        The simulator's random seed: the same seed and scenario give the same run.
    params
        Parameters set before the first step (name -> value, in the units the registry shows).
    frame_steps
        Physics steps (10 ms each) per lockstep frame; by default as ``mavboat sitl`` runs them.
    """

    def __init__(self, state_dir: Path, scenario: Scenario | None = None, seed: int | None = 1,
                 params: dict[str, float] | None = None, frame_steps: int = DEFAULT_FRAME_STEPS) -> None:
        self.sim = Simulation(scenario or Scenario.default(), seed=seed)
        self.frame_steps = frame_steps
        self._command = (0.0, 0.0)
        self.wire = InProcessHilLink()
        """The in-process HIL link the vehicle answers on (its ``last`` reply)."""
        self._reply_parser = mavlink.MAVLink(None)
        self.backend = HilBackend(self.wire)
        self.gcs_endpoint = Endpoint.open("udpin:127.0.0.1:0", 1, 1, 0, allow_any_port=True)
        self.vehicle = Vehicle(VehicleConfig(state_dir=state_dir), SimClock(), self.backend,
                               Router([self.gcs_endpoint], 1, 1))
        for name, value in (params or {}).items():
            self.vehicle.params.set(name, value)
        self.observers: list[Callable[["ClosedLoop"], None]] = []
        """Called after every physics step (10 ms of simulated time)."""
        self.announced: list[tuple[float, str]] = []
        """Every STATUSTEXT the vehicle sent, with the simulated time it was sent at."""
        self.vehicle.router.taps.append(self._on_sent)
        self.gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{self.gcs_endpoint.local_port}", source_system=GCS_SYSID,
            source_component=GCS_COMPID, dialect=DIALECT)
        """A pymavlink ground station connected to the vehicle (read it, send with it)."""

    def _on_sent(self, direction: str, ep: Endpoint | None, msg: mavlink.MAVLink_message, frame) -> None:
        if direction == "out" and msg.get_type() == "STATUSTEXT":
            self.announced.append((self.sim.time_s, msg.text))

    def gcs_send(self, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` from the ground station; the vehicle handles it at the current simulated time."""
        self.gcs.mav.send(msg)
        time.sleep(0.001)  # the loopback datagram reaches the vehicle's socket
        self.vehicle.router.poll()

    def gcs_heartbeat(self) -> None:
        """One ground-station HEARTBEAT, handled by the vehicle at the current simulated time."""
        self.gcs_send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def texts(self) -> list[str]:
        """Every STATUSTEXT the vehicle has announced so far."""
        return [text for _, text in self.announced]

    def step(self) -> None:
        """One lockstep frame of ``frame_steps`` physics steps, as ``python -m sitl`` runs it.

        The frame's sensor messages reach the vehicle together; its answer drives the frame's
        last step and is held through the next frame's earlier ones.
        """
        messages = []
        for index in range(self.frame_steps):
            if index:
                self._physics_step()
            messages += sensor_messages(self.sim)
        events = [e for e in (self.backend.convert(m.get_msgId(), m) for m in messages) if e is not None]
        self.wire.last = None
        self.vehicle.on_events(events)
        if self.wire.last is None:
            raise RuntimeError("the vehicle did not answer the lockstep frame")
        (reply,) = self._reply_parser.parse_buffer(self.wire.last)  # pymavlink: an independent decoder
        self._command = commands_from_controls(list(reply.controls))
        self._physics_step()

    def _physics_step(self) -> None:
        self.sim.step(*self._command)
        for observer in self.observers:
            observer(self)

    def run(self, seconds: float, until: Callable[["ClosedLoop"], bool] | None = None) -> float:
        """Step for ``seconds`` of simulated time or until ``until(loop)`` is true; return the simulated time."""
        end = self.sim.time_s + seconds
        while self.sim.time_s < end - 1e-9:
            self.step()
            if until is not None and until(self):
                break
        return self.sim.time_s

    def wait_ready(self, timeout_s: float = 30.0) -> None:
        """Run until the pre-arm checks pass; RuntimeError naming the failures if they never do."""
        arming = self.vehicle.arming
        self.run(timeout_s, until=lambda loop: not arming.prearm_failures() and loop.vehicle.state.health.prearm)
        failures = arming.prearm_failures()
        if failures:
            raise RuntimeError(f"not ready to arm after {timeout_s:g} s: {', '.join(failures)}")

    def arm(self) -> None:
        """Arm the boat; RuntimeError with the reason when it refuses."""
        refusal = self.vehicle.arming.arm()
        if refusal:
            raise RuntimeError(refusal)

    def close(self) -> None:
        """Close the vehicle and the ground-station connection."""
        self.vehicle.close()
        self.gcs.close()


REACHED = mavlink.MAVLINK_MSG_ID_MISSION_ITEM_REACHED
