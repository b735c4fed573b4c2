"""A vehicle on emulated ground-station links, everything stepped on one simulated clock.

The vehicle is the real one (router, services, signing gate, scheduler) fed a still, level
boat's IMU at 100 Hz, GPS and battery at 10 Hz; each link is a ``mavboat.link.emulator``
pair of channels in memory, so a test or a benchmark can lose, repeat, reorder and delay
datagrams and run minutes of link time in seconds. Link retry timers, the vehicle's clock
and the channels all read the same clock.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from mavboat.clock import SimClock
from mavboat.link.emulator import EmulatedLink, Impairments
from mavboat.link.memory import MemoryConnection, memory_endpoint
from mavboat.link.router import Router
from mavboat.state import BatteryState, GpsFix, ImuSample
from mavboat.vehicle import Vehicle, VehicleConfig

STEP_S = 0.01
LAKE = (43.936445, 11.465400)
GRAVITY_M_S2 = 9.80665
STILL_IMU = ((0.0, 0.0, -GRAVITY_M_S2), (0.0, 0.0, 0.0), (23e-6, 1.6e-6, 40e-6))
"""Level, at rest, facing north, in the Earth's field near Lake Vicchio."""


class NullBackend:
    """Hardware that is not there: the rig hands the vehicle its sensor events itself."""

    def fds(self) -> list[int]:
        return []

    def poll(self) -> list:
        return []

    def write(self, command, armed: bool) -> None:
        self.last = (command, armed)

    def close(self) -> None:
        pass


class LinkRig:
    """One vehicle; one emulated link per ``(up, down)`` pair, each with a ground-station connection.

    ``ground[i]`` is the pymavlink connection of the ground station on link ``i``, with
    system id ``ground_ids[i]`` (255, 254, ... by default) and component 190.
    """

    def __init__(self, state_dir: Path, links: Sequence[tuple[Impairments, Impairments]], seed: int = 1,
                 ground_ids: Sequence[int] | None = None) -> None:
        self.clock = SimClock()
        self.links = [EmulatedLink(up, down, self.clock.now_s, seed + index) for index, (up, down) in enumerate(links)]
        endpoints = [memory_endpoint(link.up.get, link.down.put, 1, 1, index, name="radio")
                     for index, link in enumerate(self.links)]
        self.router = Router(endpoints, 1, 1)
        self.backend = NullBackend()
        self.vehicle = Vehicle(VehicleConfig(state_dir=state_dir), self.clock, self.backend, self.router, self.clock)
        ids = list(ground_ids) if ground_ids is not None else [255 - index for index in range(len(links))]
        self.ground = [MemoryConnection(link.down.get, link.up.put, ids[index], 190)
                       for index, link in enumerate(self.links)]
        self._steps = 0

    @property
    def now_s(self) -> float:
        """The rig's time (the vehicle's and the links')."""
        return self.clock.now_s()

    def step(self) -> None:
        """10 ms: one IMU sample (with GPS and battery every tenth), the tasks due, then the links read."""
        self._steps += 1
        now = round(self._steps * STEP_S, 9)
        events: list = []
        if self._steps % 10 == 0:
            events.append(GpsFix(now, LAKE[0], LAKE[1], 200.0, (0.0, 0.0, 0.0), 3, 10, 1.2, 2.0))
            events.append(BatteryState(now, 24.0, 1.0, 10.0, 0.9))
        events.append(ImuSample(now, *STILL_IMU))
        self.vehicle.on_events(events)
        self.router.poll()

    def close(self) -> None:
        """Outputs safe, links closed."""
        self.vehicle.close()
