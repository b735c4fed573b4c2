"""The simulator's end of the HIL link: one non-blocking UDP socket, whole datagrams in and out.

The lockstep loop sends one datagram per frame and waits for one answer; pymavlink's
connection machinery costs more per call than the physics step, so the hot link is a bare
socket and a poll object. The URLs are pymavlink's: ``udpout:HOST:PORT`` sends to HOST:PORT
from an ephemeral port (the vehicle answers to it); ``udpin:HOST:PORT`` (or ``udp:``) binds
HOST:PORT and answers whoever sent the last datagram, sending nothing before the first.
"""

import math
import select
import socket

UDP_MAX_DATAGRAM_BYTES = 65535
_SCHEMES = ("udpout:", "udpin:", "udp:")


class UdpLink:
    """A UDP socket that sends and receives whole datagrams without blocking."""

    def __init__(self, sock: socket.socket, peer: tuple[str, int] | None, answers_sender: bool) -> None:
        self._sock = sock
        self._peer = peer
        self._answers_sender = answers_sender
        self._poller = select.poll()
        self._poller.register(sock.fileno(), select.POLLIN)

    @classmethod
    def open(cls, url: str) -> "UdpLink":
        """The link for a pymavlink UDP URL; ValueError for another scheme or a bad HOST:PORT."""
        scheme = next((prefix for prefix in _SCHEMES if url.startswith(prefix)), None)
        if scheme is None:
            raise ValueError(f"the HIL link must be udpout:HOST:PORT or udpin:HOST:PORT, got {url!r}")
        host, separator, port_text = url[len(scheme) :].rpartition(":")
        if not separator or not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
            raise ValueError(f"expected {scheme}HOST:PORT with a port 0..65535, got {url!r}")
        address = (socket.gethostbyname(host) if host else "0.0.0.0", int(port_text))
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if scheme == "udpout:":
                peer: tuple[str, int] | None = address
            else:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.bind(address)
                peer = None
            sock.setblocking(False)
        except OSError:
            sock.close()
            raise
        return cls(sock, peer, answers_sender=peer is None)

    @property
    def local_address(self) -> tuple[str, int]:
        """(host, port) the socket is bound to (port 0 until the first send for udpout)."""
        return self._sock.getsockname()

    def send(self, datagram: bytes) -> None:
        """Send one datagram to the peer; dropped (as UDP drops) when there is none or it fails."""
        if self._peer is None:
            return
        try:
            self._sock.sendto(datagram, self._peer)
        except OSError:
            pass

    def receive(self) -> bytes | None:
        """The next waiting datagram, or None when none is waiting."""
        try:
            datagram, sender = self._sock.recvfrom(UDP_MAX_DATAGRAM_BYTES)
        except (BlockingIOError, InterruptedError, ConnectionRefusedError):
            return None
        if self._answers_sender:
            self._peer = sender
        return datagram

    def wait(self, timeout_s: float) -> None:
        """Block until a datagram is waiting or timeout_s has passed (a signal may end it sooner)."""
        self._poller.poll(max(0, math.ceil(timeout_s * 1000.0)))

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()
