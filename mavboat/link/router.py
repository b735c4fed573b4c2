"""The router: every endpoint in one place, messages in to subscribers, messages out to links."""

from __future__ import annotations

import logging
from collections import defaultdict
from typing import Callable, Iterable

from mavboat.link.endpoint import Endpoint
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

Handler = Callable[[Endpoint, mavlink.MAVLink_message], None]
Tap = Callable[[str, Endpoint | None, mavlink.MAVLink_message], None]


class Router:
    """Dispatches received messages by type; sends to one link or to all of them."""

    def __init__(self, endpoints: list[Endpoint], sysid: int, compid: int) -> None:
        self.endpoints = endpoints
        self.sysid = sysid
        self.compid = compid
        self._handlers: dict[str, list[Handler]] = defaultdict(list)
        self.taps: list[Tap] = []

    def subscribe(self, msg_type: str, handler: Handler) -> None:
        """Call ``handler(endpoint, msg)`` for every received message of ``msg_type``."""
        self._handlers[msg_type].append(handler)

    def fds(self) -> list[int]:
        """Descriptors of the links that can be waited on."""
        return [fd for fd in (ep.fd for ep in self.endpoints) if fd is not None]

    def poll(self, readable: Iterable[int] | None = None) -> int:
        """Drain the links (only those whose fd is in ``readable`` when given); return messages handled."""
        handled = 0
        ready = set(readable) if readable is not None else None
        for ep in self.endpoints:
            if ready is not None and ep.fd is not None and ep.fd not in ready:
                continue
            for msg in ep.receive():
                if msg.get_srcSystem() == self.sysid and msg.get_srcComponent() == self.compid:
                    continue  # our own packets echoed back by a loop in the network
                for tap in self.taps:
                    tap("in", ep, msg)
                for handler in self._handlers.get(msg.get_type(), ()):
                    try:
                        handler(ep, msg)
                    except Exception:
                        logger.exception("handler for %s failed on %s", msg.get_type(), ep.url)
                handled += 1
        return handled

    def send(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` on one link (replies go to the link the request came from)."""
        ep.send(msg)
        for tap in self.taps:
            tap("out", ep, msg)

    def broadcast(self, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` on every link."""
        for ep in self.endpoints:
            ep.send(msg)
        for tap in self.taps:
            tap("out", None, msg)

    def is_for_us(self, msg: mavlink.MAVLink_message, component_field: bool = True) -> bool:
        """True when ``msg`` targets this vehicle (or everyone)."""
        target_system = getattr(msg, "target_system", 0)
        if target_system not in (0, self.sysid):
            return False
        if component_field:
            target_component = getattr(msg, "target_component", 0)
            return target_component in (0, self.compid)
        return True

    def close(self) -> None:
        """Close every endpoint."""
        for ep in self.endpoints:
            ep.close()
