"""The simulator's bare UDP link on 127.0.0.1: pymavlink URLs, whole datagrams, who gets the answer."""

import socket
import time
from collections.abc import Iterator

import pytest

from sitl.udp_link import UdpLink


@pytest.fixture
def peer() -> Iterator[socket.socket]:
    """A vehicle stand-in bound to a free loopback port."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    yield sock
    sock.close()


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _received(link: UdpLink, timeout_s: float = 2.0) -> bytes | None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        link.wait(0.05)
        datagram = link.receive()
        if datagram is not None:
            return datagram
    return None


@pytest.mark.parametrize(
    "url, fragment",
    [
        ("tcp:127.0.0.1:5760", "must be udpout:HOST:PORT or udpin:HOST:PORT"),
        ("/dev/ttyUSB0", "must be udpout:HOST:PORT or udpin:HOST:PORT"),
        ("udpout:127.0.0.1", "expected udpout:HOST:PORT"),
        ("udpin:127.0.0.1:70000", "expected udpin:HOST:PORT with a port 0..65535"),
        ("udpout:127.0.0.1:port", "'udpout:127.0.0.1:port'"),
    ],
)
def test_other_urls_are_refused_naming_the_url(url: str, fragment: str) -> None:
    with pytest.raises(ValueError) as error:
        UdpLink.open(url)
    assert fragment in str(error.value)


def test_udpout_sends_to_the_port_and_hears_the_answer(peer: socket.socket) -> None:
    link = UdpLink.open(f"udpout:127.0.0.1:{peer.getsockname()[1]}")
    try:
        assert link.receive() is None
        link.send(b"frame one")
        datagram, sender = peer.recvfrom(65535)
        assert datagram == b"frame one" and sender[1] == link.local_address[1]
        peer.sendto(b"answer", sender)
        assert _received(link) == b"answer"
        assert link.receive() is None
    finally:
        link.close()


def test_udpout_to_a_port_nobody_listens_on_is_silent() -> None:
    link = UdpLink.open(f"udpout:127.0.0.1:{_free_udp_port()}")
    try:
        for _ in range(3):
            link.send(b"anyone?")
            link.wait(0.02)
            assert link.receive() is None
    finally:
        link.close()


def test_udpin_waits_for_a_sender_then_answers_the_last_one(peer: socket.socket) -> None:
    port = _free_udp_port()
    link = UdpLink.open(f"udpin:127.0.0.1:{port}")
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.bind(("127.0.0.1", 0))
    other.settimeout(2.0)
    try:
        link.send(b"to nobody")
        peer.sendto(b"hello", ("127.0.0.1", port))
        assert _received(link) == b"hello"
        link.send(b"to peer")
        assert peer.recv(65535) == b"to peer"
        other.sendto(b"me too", ("127.0.0.1", port))
        assert _received(link) == b"me too"
        link.send(b"to other")
        assert other.recv(65535) == b"to other"
        peer.settimeout(0.1)
        with pytest.raises(TimeoutError):
            peer.recv(65535)  # "to nobody" was dropped, "to other" went elsewhere
    finally:
        other.close()
        link.close()


def test_wait_returns_at_the_timeout_without_a_datagram_and_at_once_with_one(peer: socket.socket) -> None:
    link = UdpLink.open(f"udpout:127.0.0.1:{peer.getsockname()[1]}")
    try:
        started = time.monotonic()
        link.wait(0.2)
        assert 0.19 <= time.monotonic() - started < 1.0
        link.send(b"ping")
        _, sender = peer.recvfrom(65535)
        peer.sendto(b"pong", sender)
        time.sleep(0.05)
        started = time.monotonic()
        link.wait(5.0)
        assert time.monotonic() - started < 1.0 and link.receive() == b"pong"
    finally:
        link.close()
