"""The whole system in one process: the simulator stepped directly, the vehicle fed its HIL messages.

The messages are the ones ``python -m sitl`` sends, decoded by the vehicle's own HIL backend,
so the conversion path is the real one; only the UDP hop is left out, which makes a
five-cycle mission a few seconds of test time.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

from mavboat.clock import SimClock
from mavboat.hal.sitl import HilBackend, InProcessHilLink
from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import DIALECT, mavlink, mavutil
from mavboat.vehicle import Vehicle, VehicleConfig
from sitl.hil import commands_from_controls, sensor_messages
from sitl.scenario import Scenario
from sitl.simulation import Simulation


class ClosedLoop:
    """A Simulation and a Vehicle in lockstep, with a loopback ground-station port."""

    def __init__(self, state_dir, scenario: Scenario | None = None, seed: int | None = 1,
                 params: dict[str, float] | None = None, frame_steps: int = 1) -> None:
        self.sim = Simulation(scenario or Scenario.default(), seed=seed)
        self.frame_steps = frame_steps
        self._command = (0.0, 0.0)
        self.wire = InProcessHilLink()
        self._reply_parser = mavlink.MAVLink(None)
        self.backend = HilBackend(self.wire)
        self.gcs_endpoint = Endpoint.open("udpin:127.0.0.1:0", 1, 1, 0, allow_any_port=True)
        self.vehicle = Vehicle(VehicleConfig(state_dir=state_dir), SimClock(), self.backend,
                               Router([self.gcs_endpoint], 1, 1))
        for name, value in (params or {}).items():
            self.vehicle.params.set(name, value)
        self.observers: list = []
        self.announced: list[tuple[float, str]] = []
        send_text = self.vehicle.status.send

        def record(severity: int, text: str) -> None:
            self.announced.append((self.sim.time_s, text))
            send_text(severity, text)

        self.vehicle.status.send = record
        self.gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{self.gcs_endpoint.local_port}", source_system=255, source_component=190,
            dialect=DIALECT)

    def gcs_heartbeat(self) -> None:
        """One ground-station HEARTBEAT, handled by the vehicle at the current sim time."""
        self.gcs.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        import time

        time.sleep(0.001)
        self.vehicle.router.poll()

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
        assert self.wire.last is not None, "the vehicle did not answer the frame"
        (reply,) = self._reply_parser.parse_buffer(self.wire.last)  # pymavlink: an independent decoder
        self._command = commands_from_controls(list(reply.controls))
        self._physics_step()

    def _physics_step(self) -> None:
        self.sim.step(*self._command)
        for observer in self.observers:
            observer(self)

    def run(self, seconds: float, until=None) -> float:
        """Step for ``seconds`` of simulated time or until ``until(loop)`` is true; return sim time."""
        end = self.sim.time_s + seconds
        while self.sim.time_s < end - 1e-9:
            self.step()
            if until is not None and until(self):
                break
        return self.sim.time_s

    def wait_ready(self, timeout_s: float = 30.0) -> None:
        """Run until the pre-arm checks pass."""
        self.run(timeout_s, until=lambda loop: not loop.vehicle.prearm_failures() and loop.vehicle.health.prearm)
        failures = self.vehicle.prearm_failures()
        assert not failures, failures

    def arm(self) -> None:
        refusal = self.vehicle.arm()
        assert refusal is None, refusal

    def close(self) -> None:
        self.vehicle.close()
        self.gcs.close()


REACHED = mavlink.MAVLINK_MSG_ID_MISSION_ITEM_REACHED
