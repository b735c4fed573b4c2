"""Hostile datagrams for the vehicle's ground-station port: noise, broken frames, absurd fields.

Every generator is deterministic for a given ``random.Random``, so a failure can be replayed.
Frames are MAVLink 2 (magic 0xFD) or 1 (0xFE) as the MAVLink serialisation spec lays them out:
header, payload, CRC-16/MCRF4XX over header and payload plus the message's CRC_EXTRA byte.
"""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Iterator

from mavboat.mavlink import mavlink

MAGIC_V2 = 0xFD
MAGIC_V1 = 0xFE
MAX_PAYLOAD = 255
INCOMPAT_SIGNED = 0x01
SIGNATURE_LEN = 13
HOSTILE_FLOATS = (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, -1.0, 0.0, 1e-45, 65535.0, 2.0**31)
FUZZ_SYSID = 250
"""The fuzzer's own MAVLink ids, apart from the 255/190 of the real client beside it."""
FUZZ_COMPID = 200
VEHICLE_SYSID = 1
VEHICLE_COMPID = 1


def crc16(data: bytes, crc_extra: int) -> int:
    """CRC-16/MCRF4XX of ``data`` followed by the CRC_EXTRA byte, as MAVLink checks it."""
    crc = mavlink.x25crc(data)
    crc.accumulate(bytes([crc_extra]))
    return crc.crc


def frame_v2(msg_id: int, payload: bytes, seq: int, crc_extra: int, incompat_flags: int = 0,
             sysid: int = FUZZ_SYSID, compid: int = FUZZ_COMPID) -> bytes:
    """A MAVLink 2 frame with a correct checksum around any payload (0..255 bytes)."""
    header = struct.pack("<BBBBBBHB", len(payload), incompat_flags, 0, seq & 0xFF, sysid, compid,
                         msg_id & 0xFFFF, (msg_id >> 16) & 0xFF)
    return bytes([MAGIC_V2]) + header + payload + struct.pack("<H", crc16(header + payload, crc_extra))


def frame_v1(msg_id: int, payload: bytes, seq: int, crc_extra: int) -> bytes:
    """A MAVLink 1 frame with a correct checksum (message ids 0..255 only)."""
    header = struct.pack("<BBBBB", len(payload), seq & 0xFF, FUZZ_SYSID, FUZZ_COMPID, msg_id & 0xFF)
    return bytes([MAGIC_V1]) + header + payload + struct.pack("<H", crc16(header + payload, crc_extra))


def _random_bytes(rng: random.Random, length: int) -> bytes:
    return bytes(rng.getrandbits(8) for _ in range(length))


def noise(rng: random.Random, count: int) -> Iterator[bytes]:
    """Random datagrams, some empty, some large, some opening with a MAVLink magic byte."""
    for index in range(count):
        length = rng.choice((0, 1, 2, 5, 11, 12, 20, 64, 280, 1400, 4000)) if index % 7 == 0 else rng.randrange(1, 300)
        data = _random_bytes(rng, length)
        if data and index % 3 == 0:
            data = bytes([rng.choice((MAGIC_V2, MAGIC_V1))]) + data[1:]
        yield data


def broken_frames(rng: random.Random, count: int) -> Iterator[bytes]:
    """Frames of real message ids that are wrong in one way: checksum, length, truncation, flags."""
    classes = list(mavlink.mavlink_map.values())
    for seq in range(count):
        cls = rng.choice(classes)
        full_length = cls.unpacker.size
        payload = _random_bytes(rng, full_length)
        kind = seq % 6
        if kind == 0:  # checksum wrong
            frame = bytearray(frame_v2(cls.id, payload, seq, cls.crc_extra))
            frame[-1] ^= 0x5A
            yield bytes(frame)
        elif kind == 1:  # cut off anywhere
            frame = frame_v2(cls.id, payload, seq, cls.crc_extra)
            yield frame[: rng.randrange(1, len(frame))]
        elif kind == 2:  # length field says more than is there (parser must not wait for ever)
            frame = bytearray(frame_v2(cls.id, payload, seq, cls.crc_extra))
            frame[1] = MAX_PAYLOAD
            yield bytes(frame)
        elif kind == 3:  # "signed" without a valid signature
            frame = frame_v2(cls.id, payload, seq, cls.crc_extra, incompat_flags=INCOMPAT_SIGNED)
            yield frame + _random_bytes(rng, SIGNATURE_LEN)
        elif kind == 4:  # unknown incompatibility flags, which a receiver must drop
            yield frame_v2(cls.id, payload, seq, cls.crc_extra, incompat_flags=0xFE)
        else:  # unknown message id with a plausible checksum
            yield frame_v2(rng.randrange(60000, 1 << 24), payload[:40], seq, rng.getrandbits(8))


def random_payload_frames(rng: random.Random, rounds: int) -> Iterator[bytes]:
    """Every message the dialect knows, framed correctly, with random payload bytes.

    These pass the checksum and reach the handlers with arbitrary field values:
    strings that are not text, NaN and infinite floats, out-of-range enums and counts.
    Lengths run from empty (MAVLink 2 zero-trimming) to the full payload.
    """
    seq = 0
    for _ in range(rounds):
        for cls in mavlink.mavlink_map.values():
            full_length = cls.unpacker.size
            length = rng.choice((full_length, full_length, rng.randrange(0, full_length + 1)))
            seq += 1
            yield frame_v2(cls.id, _random_bytes(rng, length), seq, cls.crc_extra)
            if cls.id < 256 and seq % 4 == 0:
                yield frame_v1(cls.id, _random_bytes(rng, full_length), seq, cls.crc_extra)


def hostile_messages(rng: random.Random, command_ids: tuple[int, ...], param_names: tuple[str, ...]) -> Iterator[bytes]:
    """Well-formed messages addressed to the boat whose values are absurd (NaN, inf, huge, negative).

    ``command_ids`` are sent as COMMAND_LONG and COMMAND_INT with absurd parameters, ``param_names``
    as PARAM_SETs of NaN, infinities and +-3.4e38; then mission, stream and stick messages.
    """
    packer = mavlink.MAVLink(None, srcSystem=FUZZ_SYSID, srcComponent=FUZZ_COMPID)
    for generator in (_hostile_commands(rng, command_ids), _hostile_param_sets(rng, param_names),
                      _hostile_mission_messages(rng), _hostile_stream_requests(rng), _hostile_sticks()):
        for msg in generator:
            yield msg.pack(packer)


def _hostile_commands(rng: random.Random, command_ids: tuple[int, ...]) -> Iterator[mavlink.MAVLink_message]:
    for command in command_ids:
        for _ in range(4):
            params = [rng.choice(HOSTILE_FLOATS) for _ in range(7)]
            yield mavlink.MAVLink_command_long_message(
                VEHICLE_SYSID, VEHICLE_COMPID, command, rng.randrange(256), *params)
            yield mavlink.MAVLink_command_int_message(
                VEHICLE_SYSID, VEHICLE_COMPID, rng.randrange(256), command, rng.randrange(256), rng.randrange(256),
                *params[:4], rng.randrange(-2**31, 2**31), rng.randrange(-2**31, 2**31), params[6])


def _hostile_param_sets(rng: random.Random, param_names: tuple[str, ...]) -> Iterator[mavlink.MAVLink_message]:
    for name in param_names:
        for value in (math.nan, math.inf, -math.inf, 3.4e38, -3.4e38):
            yield mavlink.MAVLink_param_set_message(VEHICLE_SYSID, VEHICLE_COMPID, name.encode(), value,
                                                    rng.randrange(1, 11))


def _hostile_mission_messages(rng: random.Random) -> Iterator[mavlink.MAVLink_message]:
    for count in (0, 1, 65535):
        for mission_type in (0, 1, 2, 3, 255):
            yield mavlink.MAVLink_mission_count_message(VEHICLE_SYSID, VEHICLE_COMPID, count, mission_type)
    for seq in (0, 1, 65535):
        floats = [rng.choice(HOSTILE_FLOATS) for _ in range(5)]
        yield mavlink.MAVLink_mission_item_int_message(
            VEHICLE_SYSID, VEHICLE_COMPID, seq, rng.randrange(256), rng.randrange(65536), rng.randrange(4), 1,
            *floats[:4], rng.randrange(-2**31, 2**31), rng.randrange(-2**31, 2**31), floats[4], 0)
        yield mavlink.MAVLink_mission_request_int_message(VEHICLE_SYSID, VEHICLE_COMPID, seq, 0)


def _hostile_stream_requests(rng: random.Random) -> Iterator[mavlink.MAVLink_message]:
    # Message id 0 (HEARTBEAT) is left out: tests/e2e/test_process.py checks it apart.
    for msg_id in (1.0, 30.0, float(rng.randrange(2, 1 << 24)), math.inf, -math.inf, 1e30, -5.0):
        for interval_us in (-1.0, 0.0, 1.0, 2.0**31 - 1, -(2.0**31), math.inf, -math.inf):
            yield mavlink.MAVLink_command_long_message(
                VEHICLE_SYSID, VEHICLE_COMPID, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, interval_us,
                0, 0, 0, 0, 0)
    for rate_hz in (0, 1, 65535):
        yield mavlink.MAVLink_request_data_stream_message(VEHICLE_SYSID, VEHICLE_COMPID, rng.randrange(256), rate_hz, 1)


def _hostile_sticks() -> Iterator[mavlink.MAVLink_message]:
    yield mavlink.MAVLink_manual_control_message(VEHICLE_SYSID, -32768, 32767, 32767, -32768, 65535)
    yield mavlink.MAVLink_rc_channels_override_message(VEHICLE_SYSID, VEHICLE_COMPID, *([65534] * 8))
    yield mavlink.MAVLink_set_mode_message(VEHICLE_SYSID, 0xFF, 0xFFFFFFFF)
