"""The router: every endpoint in one place, messages in to subscribers, messages out to links."""

from __future__ import annotations

import logging
import time
from collections import defaultdict, deque
from typing import Callable, Iterable, Sequence

from mavboat.link.endpoint import MESSAGES_PER_RECEIVE, Endpoint
from mavboat.link.sequence import SequenceFilter
from mavboat.link.signing import Verdict
from mavboat.link.wire import MessagePayloads
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

_CRC_EXTRA_BYTES = tuple(bytes((value,)) for value in range(256))

LINK_BUDGET_S = 0.003
"""Handling time the links share per poll: 15 % of the 20 ms control period."""

Handler = Callable[[Endpoint, mavlink.MAVLink_message], None]
Gate = Callable[[Endpoint, mavlink.MAVLink_message], Verdict]
"""Judges each received message (the signing gate): refused, harmless (unsigned) or accepted."""
Tap = Callable[[str, Endpoint | None, mavlink.MAVLink_message, bytes | None], None]
"""(direction "in" or "out", the link or None for several, the message, the frame sent or None)."""


class _Batch:
    """``with router.batch:`` holds every frame sent inside until the outermost block ends."""

    def __init__(self, router: "Router") -> None:
        self._router = router
        self.depth = 0

    def __enter__(self) -> None:
        self.depth += 1

    def __exit__(self, *exc) -> None:
        self.depth -= 1
        if not self.depth:
            self._router.flush()


class Router:
    """Dispatches received messages by type; sends to one link or to all of them.

    A message is packed once and framed per link (each link numbers its own frames).
    Inside ``with router.batch:`` (one pass of the vehicle's loop) frames wait and each link
    writes them in one go at the end; outside, every send is written at once.
    """

    def __init__(self, endpoints: list[Endpoint], sysid: int, compid: int) -> None:
        self.endpoints = endpoints
        self.sysid = sysid
        self.compid = compid
        self._handlers: dict[str, list[Handler]] = defaultdict(list)
        self._unsigned_handlers: dict[str, list[Handler]] = defaultdict(list)
        self.gate: Gate | None = None
        """With a gate, refused messages reach nobody, harmless ones only the taps and the unsigned handlers."""
        self.sequences = SequenceFilter()
        """Drops frames a radio repeated or delivered late (before the gate: a signed copy is no forgery)."""
        self.taps: list[Tap] = []
        self._pending: dict[int, deque[mavlink.MAVLink_message]] = defaultdict(deque)
        """Messages read from a link and not yet handled (its budget ran out)."""
        self._payloads = MessagePayloads(sysid, compid)
        self.batch = _Batch(self)

    def subscribe(self, msg_type: str, handler: Handler, unsigned: bool = False) -> None:
        """Call ``handler(endpoint, msg)`` for every received message of ``msg_type`` the gate accepts.

        ``unsigned``: also for the harmless ones it lets in unsigned (the handler must not act on them).
        """
        self._handlers[msg_type].append(handler)
        if unsigned:
            self._unsigned_handlers[msg_type].append(handler)

    @property
    def backlogged(self) -> bool:
        """True when a link has messages left from the last poll: poll again without waiting for a fd."""
        return any(ep.backlog for ep in self.endpoints) or any(self._pending.values())

    def fds(self) -> list[int]:
        """Descriptors of the links that can be waited on (a TCP link's changes when a client connects)."""
        return [fd for fd in (ep.fd for ep in self.endpoints) if fd is not None]

    def poll(self, readable: Iterable[int] | None = None, budget_s: float = LINK_BUDGET_S) -> int:
        """Handle what the links sent (only those whose fd is in ``readable`` when given, and the backlogged).

        The links share ``budget_s`` of handling time equally, each at least one message, so
        that a flood on one link neither starves the control loop nor the other links: what
        is left waits for the next poll, and the router is ``backlogged`` until then. The
        replies go out together when the links have been read. Returns the messages handled.
        """
        handled = 0
        ready = set(readable) if readable is not None else None
        share_s = budget_s / max(len(self.endpoints), 1)
        with self.batch:
            for ep in self.endpoints:
                waiting = self._pending[ep.index]
                if not waiting and ready is not None and ep.fd is not None and ep.fd not in ready and not ep.backlog:
                    continue
                deadline = time.perf_counter() + share_s
                read_once = False
                while True:
                    if not waiting:
                        if read_once and not ep.backlog:
                            break  # what the link had is handled
                        waiting.extend(ep.receive(MESSAGES_PER_RECEIVE))
                        read_once = True
                        if not waiting:
                            break
                    self._dispatch(ep, waiting.popleft())
                    handled += 1
                    if time.perf_counter() >= deadline:
                        break
        return handled

    def _dispatch(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        """``msg`` through the sequence filter and the gate, to the taps and the handlers."""
        if msg.get_srcSystem() == self.sysid and msg.get_srcComponent() == self.compid:
            return  # our own packets echoed back by a loop in the network
        if not self.sequences.fresh(ep.index, msg.get_srcSystem(), msg.get_srcComponent(), msg.get_seq()):
            return
        verdict = Verdict.ACCEPT if self.gate is None else self.gate(ep, msg)
        if verdict is Verdict.REJECT:
            return
        for tap in self.taps:
            tap("in", ep, msg, None)
        handlers = self._handlers if verdict is Verdict.ACCEPT else self._unsigned_handlers
        for handler in handlers.get(msg.get_type(), ()):
            try:
                handler(ep, msg)
            except Exception:
                logger.exception("handler for %s failed on %s", msg.get_type(), ep.url)

    def send(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` on one link (replies go to the link the request came from)."""
        self.send_to((ep,), msg)

    def broadcast(self, msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` on every link."""
        self.send_to(self.endpoints, msg)

    def send_to(self, endpoints: Sequence[Endpoint], msg: mavlink.MAVLink_message) -> None:
        """Send ``msg`` on each of ``endpoints``, packed once; the taps see it once (with the link, if only one).

        A message that cannot be packed (a field out of its type's range) is a programming
        error: it is logged and dropped, and the loop goes on.
        """
        if not endpoints:
            return
        try:
            payload = self._payloads.payload(msg)
        except Exception:
            logger.exception("cannot pack %s; not sent", msg.get_type())
            return
        message_class = type(msg)  # not msg.id: STATUSTEXT has a field of that name
        msgid, crc_extra_byte = message_class.id, _CRC_EXTRA_BYTES[message_class.crc_extra]
        first = None
        for ep in endpoints:
            frame = ep.encoder.frame(msgid, crc_extra_byte, payload)
            ep.queue(frame)
            if first is None:
                first = frame
        sent_on = endpoints[0] if len(endpoints) == 1 else None
        for tap in self.taps:
            tap("out", sent_on, msg, first)
        if not self.batch.depth:
            for ep in endpoints:
                ep.flush()

    def flush(self) -> None:
        """Write what every link has queued."""
        for ep in self.endpoints:
            ep.flush()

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
