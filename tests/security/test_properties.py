"""Property-based tests (hypothesis) of the input path and of each microservice's state machine.

The vehicle is the real one on an in-memory link (benchmarks.fuzz_target), which checks the
fuzzing invariants after every step: no crash, lists replaced only by a complete accepted
upload, parameters in range, outputs safe while disarmed.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from benchmarks.fuzz import handled_classes
from benchmarks.fuzz_frames import COMMANDS, records_to_datagrams
from benchmarks.fuzz_target import FuzzTarget, frame_v2
from benchmarks.radio import survey_mission
from mavboat.link.endpoint import Endpoint
from mavboat.link.signature import tag_matches, timestamp_now
from mavboat.link.signing import SigningGate, Verdict
from mavboat.mavlink import mavlink
from mission.items import MissionType
from tests.security.frames import Sender

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
A, B = (250, 200), (251, 200)


@pytest.fixture(scope="module")
def target(tmp_path_factory):
    t = FuzzTarget(tmp_path_factory.mktemp("properties"))
    yield t
    t.close()


def assert_intact(target: FuzzTarget) -> None:
    problems = target.crashes + target.violations
    target.crashes, target.violations = [], []
    assert not problems, problems[:3]


class Packer:
    """One ground station's frames, numbered on from example to example (a number again is a repeat)."""

    def __init__(self, ids):
        self.mav = mavlink.MAVLink(None, srcSystem=ids[0], srcComponent=ids[1])

    def __call__(self, msg) -> bytes:
        frame = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return frame


PACKERS = {A: Packer(A), B: Packer(B)}


# ---------------------------------------------------------------------------------- the parser path
@SETTINGS
@given(st.lists(st.binary(max_size=300), max_size=20))
def test_any_datagrams_break_nothing(target, datagrams):
    target.feed(datagrams)
    assert_intact(target)


@SETTINGS
@given(st.binary(max_size=1500))
def test_any_payloads_of_the_handled_types_break_nothing(target, data):
    target.feed(records_to_datagrams(data, handled_classes()))
    assert_intact(target)


@SETTINGS
@given(st.sampled_from(handled_classes()), st.integers(0, 255), st.integers(0, 255))
def test_frames_of_any_length_and_flags_break_nothing(target, cls, length, flags):
    target.feed([frame_v2(cls.id, bytes(length), 1, cls.crc_extra, incompat=flags & 0x01)])
    assert_intact(target)


# ---------------------------------------------------------------------------------- missions
mission_steps = st.lists(st.tuples(
    st.sampled_from((A, B)),
    st.sampled_from(("count", "item", "item", "item", "bad_item", "ack", "clear")),
    st.integers(0, 7)), max_size=30)


@SETTINGS
@given(mission_steps)
def test_a_mission_is_replaced_only_by_one_ground_stations_complete_upload(target, steps):
    senders = PACKERS
    items = survey_mission(6)
    service = target.vehicle.mission_service
    sent: dict[tuple, list] = {A: [], B: []}
    datagrams = []
    for who, op, n in steps:
        pack = senders[who]
        if op == "count":
            datagrams.append(pack(mavlink.MAVLink_mission_count_message(1, 1, n, 0)))
        elif op in ("item", "bad_item"):
            item = items[min(n, 5)]
            x = item.x if op == "item" else 95 * 10**7
            datagrams.append(pack(mavlink.MAVLink_mission_item_int_message(
                1, 1, n, item.frame, item.command, 0, 1, item.param1, item.param2, item.param3, item.param4,
                x, item.y, item.z, 0)))
        elif op == "ack":
            datagrams.append(pack(mavlink.MAVLink_mission_ack_message(1, 1, n, 0)))
        else:
            datagrams.append(pack(mavlink.MAVLink_mission_clear_all_message(1, 1, 0)))
    before = service.missions[MissionType.MISSION]
    target.feed(datagrams, per_step=1)
    assert_intact(target)
    after = service.missions[MissionType.MISSION]
    event("replaced" if after is not before else "kept")
    if after is not before and len(after):
        assert [(i.x, i.y) for i in after.items[1:]] == [(i.x, i.y) for i in items[1:len(after)]]


# ---------------------------------------------------------------------------------- parameters
@SETTINGS
@given(st.data(), st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32), st.integers(-2**31, 2**31)),
       st.integers(0, 255))
def test_parameter_sets_keep_every_parameter_in_range(target, data, value, wire_type):
    params = target.vehicle.params
    name = data.draw(st.one_of(st.sampled_from(params.names()), st.text(max_size=16)))
    before = params.values()
    pack = PACKERS[A]
    target.feed([pack(mavlink.MAVLink_param_set_message(1, 1, name.encode("utf-8", "replace")[:16], float(value),
                                                        wire_type))])
    assert_intact(target)
    changed = {n for n, v in params.values().items() if v != before[n]}
    assert changed <= {name}
    if changed:
        assert math.isclose(params[name], params.spec(name).coerce(float(value)), rel_tol=1e-6)


# ---------------------------------------------------------------------------------- commands
@SETTINGS
@given(st.lists(st.tuples(st.one_of(st.sampled_from(COMMANDS), st.integers(0, 65535)),
                          st.lists(st.floats(width=32), min_size=7, max_size=7)), min_size=1, max_size=8))
def test_every_command_gets_exactly_one_ack_to_its_sender(target, commands):
    acks = []
    tap = lambda direction, ep, msg, frame: acks.append(msg) if direction == "out" and msg.get_type() == "COMMAND_ACK" else None
    target.vehicle.router.taps.append(tap)
    try:
        pack = PACKERS[A]
        for command, params in commands:
            target.feed([pack(mavlink.MAVLink_command_long_message(1, 1, command, 0, *params))])
    finally:
        target.vehicle.router.taps.remove(tap)
    assert_intact(target)
    assert [(a.command, a.target_system, a.target_component) for a in acks] == [(c, *A) for c, _ in commands]


# ---------------------------------------------------------------------------------- signing
KEY = bytes(range(32))


class LoopbackStub:
    """What the gate reads of an endpoint."""

    index = 0
    url = "stub"
    is_loopback = False


def parsed(frame: bytes):
    mav = mavlink.MAVLink(None)
    mav.robust_parsing = True
    messages = mav.parse_buffer(frame) or []
    return [m for m in messages if m.get_type() != "BAD_DATA"]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(("good", "forged", "unsigned", "replay", "flipped")),
                          st.integers(-10**7, 10**12), st.integers(0, 3)), min_size=1, max_size=25))
def test_only_frames_signed_with_the_key_and_moving_their_stream_on_are_accepted(steps):
    gate = SigningGate(KEY)
    senders = {}
    sent_once: list[bytes] = []
    accepted_frames: set[bytes] = set()
    for kind, offset, link_id in steps:
        key = KEY if kind != "forged" else bytes(32)
        sender = senders.setdefault((kind == "forged", link_id),
                                    Sender(key if kind != "unsigned" else None, link_id=link_id,
                                           timestamp=max(0, timestamp_now() + offset)))
        if kind == "replay" and sent_once:
            frame = sent_once[-1]
        else:
            frame = sender.frame(mavlink.MAVLink_command_long_message(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0))
            if kind == "flipped":
                frame = frame[:-1] + bytes((frame[-1] ^ 1,))
        sent_once.append(frame)
        stamp_before = gate.timestamp
        for msg in parsed(frame):
            verdict = gate.check(LoopbackStub(), msg)
            buf = bytes(msg.get_msgbuf())
            if verdict is Verdict.ACCEPT:
                assert buf[2] & 1 and tag_matches(KEY, buf)
                assert buf not in accepted_frames  # never the same frame twice
                accepted_frames.add(buf)
            else:
                assert gate.timestamp == stamp_before  # a refused frame moves no clock
