"""Hostile datagrams for the fuzzer, every generator deterministic for its ``random.Random``.

* ``noise``: random bytes, some opening with a MAVLink magic byte, some empty or huge;
* ``field_frames``: a correctly framed message of a type the vehicle handles (or any type),
  each field drawn from its wire type's extremes (NaN, infinities, the integer limits,
  strings without an end, random bytes), often addressed to the boat, payload lengths from
  empty to longer than the type's;
* ``sequences``: the protocols' conversations with a hostile turn: mission uploads (counts
  up to 65535, items out of order, repeated, of another type, from a second ground station
  in the middle, cancelled, cleared), parameter sets of every name with absurd values and
  types, commands with absurd parameters, signing set-ups;
* ``mutated``: a valid frame with bytes flipped, cut, inserted, its checksum made good again
  half the time.
"""

from __future__ import annotations

import math
import random
import re
import struct
from collections.abc import Iterator, Sequence

from benchmarks.fuzz_target import FUZZ_COMPID, FUZZ_SYSID, crc16, frame_v2
from benchmarks.radio import survey_mission
from mavboat.mavlink import mavlink

HOSTILE_FLOATS = (math.nan, -math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e-45, -0.0, 0.0, 1.0, -1.0,
                  65535.0, 2.0**31, -2.0**31, 1e7, 90.0, 180.0, 1e-7)
_INT_LIMITS = {"b": (-128, 127), "B": (0, 255), "h": (-2**15, 2**15 - 1), "H": (0, 2**16 - 1),
               "i": (-2**31, 2**31 - 1), "I": (0, 2**32 - 1), "q": (-2**63, 2**63 - 1), "Q": (0, 2**64 - 1)}
_CODE = re.compile(r"(\d*)([bBhHiIqQfds])")
COMMANDS = (11, 16, 17, 19, 20, 21, 218, 176, 177, 178, 179, 181, 183, 184, 189, 192, 193, 195, 200, 201, 203, 206, 211,
            215, 246, 300, 400, 410, 511, 512, 520, 2500, 2501, 31000, 42428, 42429, 65535)
"""Commands the boat handles and some it does not: arming, modes, home, jumps, servos, reboot..."""


def _random_bytes(rng: random.Random, length: int) -> bytes:
    return rng.getrandbits(8 * length).to_bytes(length, "little") if length else b""


def noise(rng: random.Random) -> Iterator[bytes]:
    """Random datagrams, without end."""
    while True:
        length = rng.choice((0, 1, 2, 6, 10, 11, 12, 25, 280, 1400)) if rng.random() < 0.2 else rng.randrange(1, 300)
        data = bytearray(_random_bytes(rng, length))
        if data and rng.random() < 0.5:
            data[0] = rng.choice((0xFD, 0xFE))
        yield bytes(data)


def _value(rng: random.Random, code: str):
    if code in "fd":
        return rng.choice(HOSTILE_FLOATS) if rng.random() < 0.7 else rng.uniform(-1e6, 1e6)
    low, high = _INT_LIMITS[code]
    roll = rng.random()
    if roll < 0.3:
        return rng.choice((low, high, 0, 1, high // 2 + 1))
    if roll < 0.6:
        return rng.randint(max(low, -300), min(high, 300))
    return rng.randint(low, high)


def hostile_payload(rng: random.Random, message_class, aim: bool = True) -> bytes:
    """A payload of ``message_class`` with every field hostile; addressed to the boat when ``aim``."""
    values: list = []
    names = iter(message_class.ordered_fieldnames)
    for count, code in _CODE.findall(message_class.unpacker.format):
        repeat = int(count) if count else 1
        if code == "s":
            name = next(names)
            text = rng.choice((b"", b"\xff" * repeat, _random_bytes(rng, repeat), b"WP_RADIUS", b"SIGNING_LOCAL"))
            values.append(text[:repeat])
            continue
        name = next(names)
        if repeat > 1:  # an array field
            values.extend(_value(rng, code) for _ in range(repeat))
        else:
            values.append(_target(rng, name, code) if aim else _value(rng, code))
    return message_class.unpacker.pack(*values)


def _target(rng: random.Random, name: str, code: str):
    if name == "target_system" and rng.random() < 0.9:
        return 1
    if name == "target_component" and rng.random() < 0.9:
        return rng.choice((0, 1))
    return _value(rng, code)


def field_frames(rng: random.Random, message_classes: Sequence[type], every_type_share: float = 0.1) -> Iterator[bytes]:
    """Framed messages of ``message_classes`` (sometimes of any type) with hostile fields, without end."""
    every_type = list(mavlink.mavlink_map.values())
    seq = 0
    while True:
        cls = rng.choice(every_type) if rng.random() < every_type_share else rng.choice(message_classes)
        payload = hostile_payload(rng, cls)
        roll = rng.random()
        if roll < 0.3:
            payload = payload.rstrip(b"\0")  # as MAVLink 2 trims it
        elif roll < 0.4:
            payload = payload[: rng.randrange(0, len(payload) + 1)]
        elif roll < 0.45:
            payload = (payload + _random_bytes(rng, 40))[:255]
        seq += 1  # each frame from a sender of its own: none is dropped as a repeat of another's
        yield frame_v2(cls.id, payload, seq, cls.crc_extra, sysid=rng.randrange(2, 250), compid=rng.randrange(256))


def mutated(rng: random.Random, seeds: Sequence[bytes]) -> Iterator[bytes]:
    """Valid frames with one to four bytes changed, cut, or inserted; the checksum repaired half the time."""
    while True:
        data = bytearray(rng.choice(seeds))
        for _ in range(rng.randrange(1, 5)):
            where = rng.randrange(len(data))
            action = rng.random()
            if action < 0.6:
                data[where] = rng.getrandbits(8)
            elif action < 0.8:
                del data[where]
            else:
                data.insert(where, rng.getrandbits(8))
            if not data:
                break
        if len(data) > 12 and data[0] == 0xFD and rng.random() < 0.5:
            msgid = data[7] | data[8] << 8 | data[9] << 16
            cls = mavlink.mavlink_map.get(msgid)
            if cls is not None:
                body = bytes(data[1:10 + data[1]])
                data[10 + data[1]:12 + data[1]] = struct.pack("<H", crc16(body, cls.crc_extra))
        yield bytes(data)


RAW_RECORD = 0xFF
"""Selector of a record whose body is a whole datagram; any other selects a handled type to frame the body as."""


def records_to_datagrams(data: bytes, message_classes: Sequence[type]) -> list[bytes]:
    """The datagrams a fuzzer input (or a corpus file) stands for.

    The input is records of a selector byte, a length byte and that many bytes: selector
    ``RAW_RECORD`` sends the bytes as they are, any other frames them (correct checksum) as
    the payload of ``message_classes[selector % len]``, from sender 250/200 with the
    record's index as the frame number. A coverage-guided fuzzer so explores the handlers
    without having to find checksums.
    """
    datagrams, position, index = [], 0, 0
    while position + 2 <= len(data):
        selector, length = data[position], data[position + 1]
        body = data[position + 2:position + 2 + length]
        position += 2 + length
        if selector == RAW_RECORD:
            datagrams.append(body)
        else:
            cls = message_classes[selector % len(message_classes)]
            datagrams.append(frame_v2(cls.id, body, index, cls.crc_extra))
        index += 1
    return datagrams


class _Packer:
    """Packs messages as one sender, numbering its frames."""

    def __init__(self, sysid: int, compid: int) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)

    def __call__(self, msg) -> bytes:
        frame = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return frame


def sequences(rng: random.Random, param_names: Sequence[str]) -> Iterator[bytes]:
    """The protocols' conversations with a hostile turn, without end (two ground stations: 250 and 251)."""
    first, second = _Packer(FUZZ_SYSID, FUZZ_COMPID), _Packer(FUZZ_SYSID + 1, FUZZ_COMPID)
    while True:
        kind = rng.random()
        if kind < 0.45:
            yield from _mission_conversation(rng, first, second)
        elif kind < 0.7:
            name = rng.choice(param_names).encode()
            value = rng.choice(HOSTILE_FLOATS) if rng.random() < 0.6 else rng.uniform(-1e4, 1e4)
            yield first(mavlink.MAVLink_param_set_message(1, 1, name, value, rng.randrange(0, 12)))
            yield first(mavlink.MAVLink_param_request_read_message(1, 1, name, rng.choice((-1, 0, 5, 30000, -32768))))
        elif kind < 0.95:
            params = [rng.choice(HOSTILE_FLOATS) if rng.random() < 0.5 else float(rng.randrange(-5, 300))
                      for _ in range(7)]
            command = rng.choice(COMMANDS)
            if rng.random() < 0.5:
                yield first(mavlink.MAVLink_command_long_message(1, rng.choice((0, 1)), command, rng.randrange(256), *params))
            else:
                yield first(mavlink.MAVLink_command_int_message(
                    1, 1, rng.randrange(256), command, 0, 0, *params[:4],
                    rng.randint(-2**31, 2**31 - 1), rng.randint(-2**31, 2**31 - 1), params[6]))
        else:
            key = rng.choice((bytes(32), _random_bytes(rng, 32)))
            yield first(mavlink.MAVLink_setup_signing_message(1, 1, list(key), rng.randint(0, 2**64 - 1)))


def _mission_conversation(rng: random.Random, first: _Packer, second: _Packer) -> Iterator[bytes]:
    mission_type = rng.choice((0, 0, 0, 1, 2, 3, 255))
    count = rng.choice((0, 1, 2, 5, 12, 700, 701, 65535))
    items = survey_mission(min(max(count, 1), 12), offset=rng.randrange(1000))
    yield first(mavlink.MAVLink_mission_count_message(1, 1, count, mission_type))
    for step in range(min(count, 12) + rng.randrange(3)):
        seq = step if rng.random() < 0.8 else rng.randrange(0, 14)
        item = items[min(seq, len(items) - 1)]
        fields = [item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z]
        if rng.random() < 0.15:
            spot = rng.randrange(7)
            fields[spot] = rng.choice(HOSTILE_FLOATS) if spot not in (4, 5) else rng.randint(-2**31, 2**31 - 1)
        command = item.command if rng.random() < 0.9 else rng.choice(COMMANDS)
        sender = first if rng.random() < 0.9 else second
        item_type = mission_type if rng.random() < 0.95 else rng.randrange(256)
        yield sender(mavlink.MAVLink_mission_item_int_message(
            1, 1, seq, item.frame, command, rng.choice((0, 0, 1, 2)), 1, *fields, item_type))
        turn = rng.random()
        if turn < 0.03:
            yield second(mavlink.MAVLink_mission_clear_all_message(1, 1, mission_type))
        elif turn < 0.05:
            yield second(mavlink.MAVLink_mission_count_message(1, 1, rng.randrange(65536), mission_type))
        elif turn < 0.06:
            yield first(mavlink.MAVLink_mission_ack_message(1, 1, rng.randrange(256), mission_type))
        elif turn < 0.08:
            yield sender(mavlink.MAVLink_mission_request_int_message(1, 1, rng.randrange(65536), mission_type))
        elif turn < 0.09:
            yield sender(mavlink.MAVLink_mission_set_current_message(1, 1, rng.randrange(65536)))
