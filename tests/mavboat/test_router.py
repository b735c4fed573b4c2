"""The router's sending side: packed once, framed per link, one write per link per loop pass."""

from __future__ import annotations

import socket

import pytest

from mavboat.link.endpoint import MAX_WRITE_BYTES, Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink


@pytest.fixture
def links():
    """A router on two udpout links, each to a ground-station socket of the test."""
    stations = []
    for _ in range(2):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(0.5)
        stations.append(sock)
    endpoints = [Endpoint.open(f"udpout:127.0.0.1:{s.getsockname()[1]}", 1, 1, i) for i, s in enumerate(stations)]
    router = Router(endpoints, 1, 1)
    yield router, stations
    router.close()
    for sock in stations:
        sock.close()


def _datagrams(sock: socket.socket) -> list[bytes]:
    out = []
    sock.settimeout(0.05)
    while True:
        try:
            out.append(sock.recv(65535))
        except (socket.timeout, BlockingIOError):
            return out


def _attitude(time_ms: int) -> mavlink.MAVLink_attitude_message:
    return mavlink.MAVLink_attitude_message(time_ms, 0.1, -0.2, 1.5, 0.0, 0.01, 0.02)


def test_a_batch_goes_out_as_one_datagram_per_link_with_each_links_own_numbering(links):
    router, stations = links
    with router.batch:
        router.send_to(router.endpoints, _attitude(1))
        router.send(router.endpoints[1], mavlink.MAVLink_statustext_message(6, b"only on link 1", 0, 0))
        router.broadcast(_attitude(2))
        assert _datagrams(stations[0]) == [] and _datagrams(stations[1]) == []  # held until the batch ends
    per_link = [_datagrams(s) for s in stations]
    assert [len(d) for d in per_link] == [1, 1]
    parser = [mavlink.MAVLink(None) for _ in stations]
    msgs = [parser[i].parse_buffer(per_link[i][0]) for i in range(2)]
    assert [(m.get_type(), m.get_seq()) for m in msgs[0]] == [("ATTITUDE", 0), ("ATTITUDE", 1)]
    assert [(m.get_type(), m.get_seq()) for m in msgs[1]] == [("ATTITUDE", 0), ("STATUSTEXT", 1), ("ATTITUDE", 2)]
    assert msgs[1][1].text == "only on link 1" and msgs[0][1].time_boot_ms == 2


def test_outside_a_batch_each_send_is_written_at_once(links):
    router, stations = links
    router.send(router.endpoints[0], _attitude(1))
    router.send(router.endpoints[0], _attitude(2))
    assert len(_datagrams(stations[0])) == 2
    assert _datagrams(stations[1]) == []


def test_a_long_batch_is_cut_into_datagrams_that_fit_one_ethernet_frame(links):
    router, stations = links
    with router.batch:
        for k in range(100):
            router.send(router.endpoints[0], _attitude(k))
    datagrams = _datagrams(stations[0])
    assert len(datagrams) > 1 and all(len(d) <= MAX_WRITE_BYTES for d in datagrams)
    msgs = mavlink.MAVLink(None).parse_buffer(b"".join(datagrams))
    assert [m.time_boot_ms for m in msgs] == list(range(100))  # every frame whole, in order


def test_a_message_that_cannot_be_packed_is_dropped_and_the_rest_goes_on(links, caplog):
    router, stations = links
    with router.batch:
        router.send(router.endpoints[0], mavlink.MAVLink_heartbeat_message(300, 3, 0, 0, 0, 3))  # type is a uint8
        router.send(router.endpoints[0], _attitude(5))
    (datagram,) = _datagrams(stations[0])
    (msg,) = mavlink.MAVLink(None).parse_buffer(datagram)
    assert msg.get_type() == "ATTITUDE"
    assert "cannot pack HEARTBEAT" in caplog.text


def test_taps_see_each_message_sent_once_with_the_frame_that_went_out(links):
    router, stations = links
    seen = []
    router.taps.append(lambda direction, ep, msg, frame: seen.append((direction, ep, msg.get_type(), frame)))
    router.send_to(router.endpoints, _attitude(1))
    router.send(router.endpoints[1], _attitude(2))
    assert [(d, ep, kind) for d, ep, kind, _ in seen] == [("out", None, "ATTITUDE"), ("out", router.endpoints[1], "ATTITUDE")]
    assert seen[0][3] == _datagrams(stations[0])[0]
