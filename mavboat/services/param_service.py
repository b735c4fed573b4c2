"""The parameter microservice: PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET.

Values travel C-cast (an integer parameter's value is sent as a plain float), as
ArduPilot does and as MAVSDK and MAVProxy expect from an ArduPilot vehicle. A set
is decoded with the parameter's own type, never the wire type, and echoed with the
stored value; a refused set is announced and echoed unchanged.
"""

from __future__ import annotations

from collections import deque
from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.params import ParamError, ParamRegistry

# Parameters streamed per loop tick while a list is being sent (a slow radio is not flooded).
LIST_BATCH = 25


class ParamService:
    """Serves the registry over MAVLink."""

    def __init__(self, router: Router, registry: ParamRegistry, warn: Callable[[str], None]) -> None:
        self._router = router
        self._registry = registry
        self._warn = warn
        self._queues: dict[int, deque[str]] = {}
        router.subscribe("PARAM_REQUEST_LIST", self._on_list)
        router.subscribe("PARAM_REQUEST_READ", self._on_read)
        router.subscribe("PARAM_SET", self._on_set)

    def value_message(self, name: str) -> mavlink.MAVLink_message:
        """PARAM_VALUE for ``name`` with its index and the total count."""
        spec = self._registry.spec(name)
        return mavlink.MAVLink_param_value_message(
            name.encode("ascii"), float(self._registry.get(name)), int(spec.ptype),
            len(self._registry), self._registry.index_of(name),
        )

    def update(self, now_s: float) -> None:
        """Send the next slice of any PARAM_REQUEST_LIST in progress."""
        if not self._queues:
            return
        for ep in self._router.endpoints:
            queue = self._queues.get(ep.index)
            for _ in range(min(LIST_BATCH, len(queue) if queue else 0)):
                self._router.send(ep, self.value_message(queue.popleft()))
            if queue is not None and not queue:
                del self._queues[ep.index]

    def _on_list(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if self._router.is_for_us(msg):
            self._queues[ep.index] = deque(self._registry.names())

    def _on_read(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        try:
            if msg.param_index >= 0:
                name = self._registry.name_at(msg.param_index)
            else:
                name = _decode_name(msg.param_id)
                self._registry.spec(name)
        except ParamError as exc:
            self._warn(str(exc))
            return
        self._router.send(ep, self.value_message(name))

    def _on_set(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        name = _decode_name(msg.param_id)
        if name not in self._registry:
            self._warn(f"unknown parameter {name}")
            return
        try:
            self._registry.set(name, float(msg.param_value))
        except ParamError as exc:
            self._warn(f"refused: {exc}")
        # Echo on every link, so each ground station sees the value that stands.
        self._router.broadcast(self.value_message(name))


def _decode_name(raw: str | bytes) -> str:
    """A param_id field (up to 16 chars, NUL padded) as text."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\0", 1)[0].strip()
