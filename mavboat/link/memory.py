"""A MAVLink link in memory: datagrams handed over by function calls, no socket.

For tests, fuzzing and benchmarks that must push millions of frames or bend time: the
vehicle's side is a real ``Endpoint`` (pymavlink's parser, the router, the encoder), only
the socket is replaced. Each write is one datagram, as on UDP; each read takes one.
"""

from __future__ import annotations

from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.link.wire import FrameEncoder
from mavboat.mavlink import DIALECT, mavutil

Inbox = Callable[[], bytes | None]
"""The next datagram for this end, or None when none is due."""
Outbox = Callable[[bytes], None]
"""Takes a datagram this end sends."""


class MemoryConnection(mavutil.mavfile):
    """A pymavlink connection whose datagrams come from ``inbox`` and go to ``outbox``."""

    def __init__(self, inbox: Inbox, outbox: Outbox, source_system: int, source_component: int) -> None:
        if mavutil.current_dialect != DIALECT:
            mavutil.set_dialect(DIALECT)
        super().__init__(None, "memory", source_system=source_system, source_component=source_component, input=False)
        self._inbox, self._outbox = inbox, outbox

    def recv(self, n: int | None = None) -> bytes:
        """One datagram, or nothing."""
        return self._inbox() or b""

    def write(self, buf: bytes) -> None:
        """Send ``buf`` as one datagram."""
        self._outbox(bytes(buf))

    def recv_msg(self):
        """The next message: from the parser's buffer, else from the next datagram (as pymavlink's UDP link)."""
        self.pre_message()
        data = self.recv()
        if data and self.first_byte:
            self.auto_mavlink_version(data)
        msg = self.mav.parse_char(data)
        if msg is not None:
            self.post_message(msg)
        return msg

    def close(self) -> None:
        """Nothing to release."""


def memory_endpoint(inbox: Inbox, outbox: Outbox, sysid: int, compid: int, index: int,
                    name: str = "memory") -> Endpoint:
    """A vehicle ``Endpoint`` on a memory link (``is_loopback`` is False: it stands for a radio)."""
    conn = MemoryConnection(inbox, outbox, sysid, compid)
    return Endpoint(url=f"{name}:{index}", conn=conn, index=index, encoder=FrameEncoder(sysid, compid))
