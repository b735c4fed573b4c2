"""The frame walker, splitter and encoder against pymavlink, the reference they must agree with."""

from __future__ import annotations

import math
import random

import pytest

from mavboat.hal.sitl import ACTUATOR_LAYOUT, HIL_LAYOUTS
from mavboat.link.wire import FrameEncoder, FrameSplitter, MessagePayloads, PayloadLayout, frame_at, layouts_for
from mavboat.mavlink import mavlink


def _random_message(rng: random.Random) -> mavlink.MAVLink_message:
    """One HIL message with random fields, some zero so that MAVLink 2 truncates the payload."""
    kind = rng.randrange(5)
    f = lambda: rng.choice([0.0, rng.uniform(-1e3, 1e3)])  # noqa: E731
    if kind == 0:
        return mavlink.MAVLink_hil_sensor_message(rng.randrange(2**40), *(f() for _ in range(13)),
                                                  rng.choice([0, 0x1FFF]), rng.choice([0, 3]))
    if kind == 1:
        return mavlink.MAVLink_hil_gps_message(rng.randrange(2**40), 3, rng.randrange(-2**31, 2**31),
                                               rng.randrange(-2**31, 2**31), rng.randrange(-2**20, 2**20),
                                               rng.randrange(65536), rng.randrange(65536), rng.randrange(65536),
                                               rng.randrange(-30000, 30000), rng.randrange(-30000, 30000),
                                               rng.randrange(-30000, 30000), rng.randrange(65536), rng.randrange(20),
                                               rng.choice([0, 1]), rng.choice([0, 9000]))
    if kind == 2:
        return mavlink.MAVLink_hil_rc_inputs_raw_message(rng.randrange(2**40),
                                                         *(rng.choice([0, rng.randrange(900, 2100)]) for _ in range(12)),
                                                         rng.randrange(256))
    if kind == 3:
        voltages = [rng.choice([65535, rng.randrange(3000, 4300)]) for _ in range(10)]
        return mavlink.MAVLink_battery_status_message(0, 1, 1, 2500, voltages, rng.randrange(-1, 3000),
                                                      rng.randrange(-1, 6000), -1, rng.randrange(-1, 101))
    return mavlink.MAVLink_heartbeat_message(1, 3, 0, 0, 0, 3)  # not a HIL message: to be skipped


def _fields(msg: mavlink.MAVLink_message) -> dict:
    return {name: getattr(msg, name) for name in msg.ordered_fieldnames}


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


def test_every_intact_frame_is_found_among_garbage_with_pymavlinks_fields():
    """Datagrams of random HIL frames, garbage, flipped bits and a cut end: exactly the intact
    frames of HIL messages come out, in order, and their fields are those pymavlink decodes."""
    rng = random.Random(3)
    packer = mavlink.MAVLink(None, 1, 25)
    splitter = FrameSplitter(HIL_LAYOUTS)
    checked = 0
    for _ in range(400):
        data = bytearray()
        intact: list[tuple[int, bytes]] = []
        for _ in range(rng.randrange(1, 6)):
            if rng.random() < 0.2:
                data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 30)))  # garbage
            msg = _random_message(rng)
            frame = bytearray(msg.pack(packer))
            damaged = rng.random() < 0.1
            if damaged:
                frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)  # a flipped bit
            start = len(data)
            data += frame
            if not damaged and msg.get_msgId() in HIL_LAYOUTS:
                intact.append((start, bytes(frame)))
        if rng.random() < 0.2:
            data = data[: rng.randrange(1, len(data))]  # cut short
        expected = [frame for start, frame in intact if start + len(frame) <= len(data)]
        found = splitter.frames(bytes(data))
        assert [frame for _, frame, _ in found] == expected
        for msgid, frame, payload in found:
            (reference,) = mavlink.MAVLink(None).parse_buffer(frame)
            decoded = HIL_LAYOUTS[msgid].decode(payload)._asdict()
            assert all(_same(value, decoded[name]) for name, value in _fields(reference).items()), reference
            checked += 1
    assert checked > 500


def test_the_walker_finds_the_payload_and_the_end_of_mavlink1_2_and_signed_frames():
    msg = mavlink.MAVLink_attitude_message(1234, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    signer = mavlink.MAVLink(None, 1, 1)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.sign_outgoing = True
    for frame, header in ((msg.pack(mavlink.MAVLink(None, 1, 1)), 10),
                          (msg.pack(mavlink.MAVLink(None, 1, 1), force_mavlink1=True), 6),
                          (msg.pack(signer), 10)):
        data = b"\x55" + bytes(frame)
        msgid, payload_start, crc_start, frame_end = frame_at(data, 1)
        assert (msgid, payload_start, frame_end) == (msg.id, 1 + header, len(data))
        assert data[payload_start:crc_start] == bytes(frame[header:header + frame[1]])
        assert frame_at(data, 0) is None


def test_the_walker_says_a_cut_header_ends_past_the_data_and_refuses_unknown_flags():
    frame = bytearray(mavlink.MAVLink_attitude_message(1234, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0).pack(mavlink.MAVLink(None)))
    assert frame_at(bytes(frame[:6]), 0)[3] > 6
    assert frame_at(bytes(frame[:-1]), 0)[3] == len(frame)
    frame[2] = 0x02
    assert frame_at(bytes(frame), 0) is None


def test_mavlink1_frames_are_split_too():
    packer = mavlink.MAVLink(None, 1, 25)
    msg = mavlink.MAVLink_hil_rc_inputs_raw_message(123, *range(1000, 1012), 77)
    frame = msg.pack(packer, force_mavlink1=True)
    assert frame[0] == 0xFE
    ((msgid, whole, payload),) = FrameSplitter(HIL_LAYOUTS).frames(frame)
    assert whole == frame
    assert HIL_LAYOUTS[msgid].decode(payload).chan12_raw == 1011


def test_counts_garbage_runs_and_unknown_ids():
    packer = mavlink.MAVLink(None, 1, 25)
    good = mavlink.MAVLink_hil_rc_inputs_raw_message(1, *([1500] * 12), 0).pack(packer)
    other = mavlink.MAVLink_heartbeat_message(1, 3, 0, 0, 0, 3).pack(packer)
    splitter = FrameSplitter(HIL_LAYOUTS)
    frames = splitter.frames(b"\x01\x02\x03" + good + other + good + b"\xfd\x09")
    assert len(frames) == 2
    assert splitter.counts.unknown == 1
    assert splitter.counts.bad == 2  # the leading bytes, the frame cut short at the end
    assert splitter.counts.frames == 2


def test_a_frame_with_an_unknown_incompatibility_flag_is_dropped():
    packer = mavlink.MAVLink(None, 1, 25)
    frame = bytearray(mavlink.MAVLink_hil_rc_inputs_raw_message(1, *([1500] * 12), 0).pack(packer))
    frame[2] = 0x02  # not "signed": a reader that does not know the flag must not use the frame
    good = mavlink.MAVLink_hil_rc_inputs_raw_message(2, *([1500] * 12), 0).pack(packer)
    found = FrameSplitter(HIL_LAYOUTS).frames(bytes(frame) + good)
    assert [frame for _, frame, _ in found] == [good]


def test_encoder_makes_pymavlinks_frames_byte_for_byte():
    rng = random.Random(5)
    reference = mavlink.MAVLink(None, 7, 1)
    encoder = FrameEncoder(7, 1)
    for _ in range(300):  # past the 255 wrap of the sequence number
        controls = [rng.choice([0.0, rng.uniform(-1, 1)]) for _ in range(16)]
        time_usec, mode, flags = rng.randrange(2**50), rng.choice([0, 129]), rng.choice([0, 1])
        expected = mavlink.MAVLink_hil_actuator_controls_message(time_usec, controls, mode, flags).pack(reference)
        reference.seq = (reference.seq + 1) % 256  # as MAVLink.send does after packing
        payload = ACTUATOR_LAYOUT.pack_flat(time_usec, flags, *controls, mode)
        assert encoder.frame(ACTUATOR_LAYOUT.msgid, ACTUATOR_LAYOUT.crc_extra_byte, payload) == expected


def test_an_all_zero_payload_keeps_one_byte():
    layout = PayloadLayout(mavlink.MAVLink_hil_actuator_controls_message)
    frame = FrameEncoder(1, 1).frame(layout.msgid, layout.crc_extra_byte, layout.pack_flat(0, 0, *[0.0] * 16, 0))
    (msg,) = mavlink.MAVLink(None).parse_buffer(frame)
    assert frame[1] == 1 and msg.time_usec == 0 and list(msg.controls) == [0.0] * 16


def test_payload_longer_than_known_is_cut_to_the_known_fields():
    (layout,) = layouts_for([mavlink.MAVLink_hil_rc_inputs_raw_message]).values()
    payload = layout.pack_flat(5, *range(1, 13), 9) + b"\x01\x02"  # a newer dialect's extension
    assert layout.decode(payload).rssi == 9


@pytest.mark.parametrize("name", ["HIL_SENSOR", "HIL_GPS", "HIL_RC_INPUTS_RAW", "BATTERY_STATUS"])
def test_layouts_name_pymavlinks_fields(name):
    cls = getattr(mavlink, f"MAVLink_{name.lower()}_message")
    assert HIL_LAYOUTS[cls.id].record._fields == tuple(cls.ordered_fieldnames)


_INTEGER_RANGES = {"int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-2**15, 2**15 - 1),
                   "uint16_t": (0, 2**16 - 1), "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1),
                   "int64_t": (-2**63, 2**63 - 1), "uint64_t": (0, 2**64 - 1)}


def _field_value(rng: random.Random, field_type: str, length: int):
    """A random value of one field, zero now and then so that payloads get truncated."""
    if field_type == "char":
        return bytes(rng.randrange(32, 127) for _ in range(rng.randrange(length + 1)))

    def one():
        if rng.random() < 0.3:
            return 0.0 if field_type in ("float", "double") else 0
        if field_type in ("float", "double"):
            return rng.uniform(-1e4, 1e4)
        low, high = _INTEGER_RANGES[field_type.removesuffix("_mavlink_version")]
        return rng.randint(low, high)

    return [one() for _ in range(length)] if length else one()


def _random_of(rng: random.Random, cls):
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    values = [_field_value(rng, field_type, lengths[name]) for name, field_type in zip(cls.fieldnames, cls.fieldtypes)]
    return cls(*values)


def test_payloads_framed_per_link_are_pymavlinks_frames_for_every_message_of_the_dialect():
    """Every message type, numbers, arrays and text: payload packed once, framed with each link's sequence."""
    rng = random.Random(11)
    payloads = MessagePayloads(1, 1)
    links = [(FrameEncoder(1, 1), mavlink.MAVLink(None, 1, 1)) for _ in range(2)]
    # the two links number their frames apart: the second has sent 200 frames already
    links[1][1].seq = 200
    for _ in range(200):
        links[1][0].frame(0, b"\x32", b"\0")
    checked = 0
    for cls in sorted(mavlink.mavlink_map.values(), key=lambda c: c.id):
        for _ in range(3):
            msg = _random_of(rng, cls)
            payload = payloads.payload(msg)
            for encoder, reference in links:
                expected = msg.pack(reference)
                reference.seq = (reference.seq + 1) % 256
                assert encoder.frame(cls.id, bytes((cls.crc_extra,)), payload) == expected, cls.msgname
            checked += 1
    assert checked > 600  # the whole dialect, not a handful


def test_statustext_is_framed_with_its_message_id_not_its_id_field():
    msg = mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, b"hello", 7, 0)
    frame = FrameEncoder(1, 1).frame(type(msg).id, bytes((msg.crc_extra,)), MessagePayloads(1, 1).payload(msg))
    (parsed,) = mavlink.MAVLink(None).parse_buffer(frame)
    assert parsed.get_type() == "STATUSTEXT" and parsed.text == "hello" and parsed.id == 7
