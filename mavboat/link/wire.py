"""MAVLink frames straight from the bytes: split, CRC-checked, payloads unpacked into tuples.

pymavlink's parser walks a buffer byte by byte and builds a full message object per frame,
about 8 us per HIL_SENSOR; at the 200-odd messages per simulated second of the HIL link
that was a tenth of the vehicle's time. The loopback links from our own
simulator carry a handful of known messages in whole frames, one datagram at a time, so
this module cuts each datagram at the frame lengths, checks each CRC (with the message's
CRC_EXTRA, by fastcrc, the C implementation pymavlink itself uses) and unpacks the payload
of the chosen message types with their precompiled ``struct`` layout. The result carries
pymavlink's field names, so the converters that read pymavlink messages read these too.
Outgoing frames are made here too: a message's payload is packed once (``MessagePayloads``)
and framed for each link with that link's sequence number (``FrameEncoder``), where
pymavlink would pack the whole message again for every link. Reading ground-station
traffic stays with pymavlink. ``frame_at`` is mavboat's one reader of MAVLink frame headers:
the splitter here walks datagrams with it, ``mavboat.logs.tlog_reader`` walks tlogs with it.
"""

from __future__ import annotations

import mmap
import struct
from collections import namedtuple
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from operator import attrgetter

from fastcrc.crc16 import mcrf4xx

from mavboat.mavlink import mavlink

MAVLINK2_MAGIC = 0xFD
MAVLINK1_MAGIC = 0xFE
_V2_HEADER = 10
_V1_HEADER = 6
_CRC_BYTES = 2
_SIGNATURE_BYTES = 13
_INCOMPAT_SIGNED = 0x01
_V2_HEADER_STRUCT = struct.Struct("<BBBBBBBHB")
"""A MAVLink 2 header: magic, length, incompat and compat flags, seq, sysid, compid, msgid low 16 / high 8 bits."""
_V2_FIELDS = struct.Struct("<BB4xHB")
"""After the magic byte: payload length, incompat flags, (compat, seq, sysid, compid), msgid low 16 and high 8 bits."""
Buffer = bytes | bytearray | mmap.mmap
"""Bytes to find frames in: a datagram, or a whole file mapped into memory."""


@dataclass
class FrameCounts:
    """What a ``FrameSplitter`` has seen: good frames, skipped garbage runs, unknown message ids."""

    frames: int = 0
    bad: int = 0
    unknown: int = 0


class PayloadLayout:
    """One message type's payload: its ``struct`` layout and a namedtuple with pymavlink's field names.

    Arrays (``controls[16]``, ``voltages[10]``...) come back as tuples, as pymavlink gives them.
    """

    def __init__(self, message_class: type[mavlink.MAVLink_message]) -> None:
        self.msgid: int = message_class.id
        self.crc_extra_byte = bytes((message_class.crc_extra,))
        self._unpack = message_class.unpacker.unpack
        self._pack = message_class.unpacker.pack
        self.size: int = message_class.unpacker.size
        self.record = namedtuple(f"{message_class.msgname.title().replace('_', '')}Payload",
                                 message_class.ordered_fieldnames)
        spans: list[tuple[int, int]] = []
        start = 0
        for length in message_class.array_lengths:
            count = max(length, 1)
            spans.append((start, count))
            start += count
        self._spans = None if all(length == 0 for length in message_class.array_lengths) else spans

    def decode(self, payload: bytes) -> tuple:
        """The fields of ``payload`` (MAVLink 2 may drop trailing zero bytes: they are put back)."""
        if len(payload) != self.size:
            payload = payload[: self.size].ljust(self.size, b"\0")
        flat = self._unpack(payload)
        if self._spans is None:
            return tuple.__new__(self.record, flat)
        return tuple.__new__(self.record, [flat[s] if n == 1 else flat[s:s + n] for s, n in self._spans])

    def pack_flat(self, *fields) -> bytes:
        """The payload, trimmed as MAVLink 2 sends it, of the fields in wire order with arrays flattened."""
        return trimmed(self._pack(*fields))


def layouts_for(message_classes: Iterable[type[mavlink.MAVLink_message]]) -> dict[int, PayloadLayout]:
    """The payload layouts of ``message_classes``, by message id."""
    return {cls.id: PayloadLayout(cls) for cls in message_classes}


FrameBounds = tuple[int, int, int, int]
"""Where the MAVLink frame starting at offset ``start`` of a buffer lies: ``(msgid, payload_start,
crc_start, frame_end)``, offsets into that buffer.

The payload is ``data[payload_start:crc_start]``, the whole frame ``data[start:frame_end]``,
a signature included. A frame cut short by the end of the buffer (its header included) has
``frame_end`` past that end, and then nothing else in it is to be used. A plain tuple that
its readers unpack at once: a NamedTuple, built for every frame, made splitting a HIL
datagram a third slower.
"""
_SIGNED_TAIL = _CRC_BYTES + _SIGNATURE_BYTES


def frame_at(data: Buffer, start: int) -> FrameBounds | None:
    """The MAVLink 1 or 2 frame whose first byte is ``data[start]``, its CRC unchecked.

    None when no frame may start there: any byte but a magic one, and a MAVLink 2 header
    with incompatibility flags other than "signed" (MAVLink 2 says to drop such frames).
    mavboat reads MAVLink frame headers here and nowhere else (the HIL links, the tlog reader).
    """
    magic = data[start]
    if magic == MAVLINK2_MAGIC:
        if start + _V2_HEADER > len(data):
            return _cut_short(data)
        length, incompat, msgid_low, msgid_high = _V2_FIELDS.unpack_from(data, start + 1)
        if incompat & ~_INCOMPAT_SIGNED:
            return None
        crc_start = start + _V2_HEADER + length
        return (msgid_low | msgid_high << 16, start + _V2_HEADER, crc_start,
                crc_start + (_SIGNED_TAIL if incompat else _CRC_BYTES))
    if magic == MAVLINK1_MAGIC:
        if start + _V1_HEADER > len(data):
            return _cut_short(data)
        crc_start = start + _V1_HEADER + data[start + 1]
        return (data[start + 5], start + _V1_HEADER, crc_start, crc_start + _CRC_BYTES)
    return None


def _cut_short(data: Buffer) -> FrameBounds:
    """A frame whose header the end of ``data`` cuts: its id and length unknown, it ends past ``data``."""
    past_end = len(data) + 1
    return -1, past_end, past_end, past_end


class FrameSplitter:
    """Cuts datagrams into whole, CRC-checked MAVLink 1 and 2 frames of the known message types.

    Parameters
    ----------
    layouts : mapping of message id to PayloadLayout
        The messages to recognise (their CRC_EXTRA checks the frames), as ``layouts_for`` makes it.
        Frames of other ids cannot be checked: they count as ``unknown`` and the search for the
        next frame goes on from the byte after their start, so that nothing good is skipped.
    """

    def __init__(self, layouts: Mapping[int, PayloadLayout]) -> None:
        self.layouts = layouts
        self.counts = FrameCounts()

    def frames(self, data: bytes) -> list[tuple[int, bytes, bytes]]:
        """``(msgid, whole frame, payload)`` for each good frame of ``data``, in order.

        Bytes that do not start a frame, frames cut short by the end of the datagram, frames
        with incompatibility flags other than "signed" (MAVLink 2 says to drop them) and frames
        whose CRC fails are skipped (one ``bad`` per skipped run), as a robust parser does.
        A signature is skipped unchecked: these are loopback links from our own simulator.
        """
        found: list[tuple[int, bytes, bytes]] = []
        counts = self.counts
        layouts = self.layouts
        position, end = 0, len(data)
        in_garbage = False
        while position < end:
            frame = frame_at(data, position)
            if frame is not None and frame[3] <= end:  # frame_end: the whole frame is in the datagram
                msgid, payload_start, crc_start, frame_end = frame
                layout = layouts.get(msgid)
                if layout is None:
                    counts.unknown += 1
                    in_garbage = True
                elif (mcrf4xx(layout.crc_extra_byte, mcrf4xx(data[position + 1:crc_start]))
                      == data[crc_start] | data[crc_start + 1] << 8):
                    in_garbage = False
                    found.append((msgid, data[position:frame_end], data[payload_start:crc_start]))
                    position = frame_end
                    continue
            if not in_garbage:
                counts.bad += 1
                in_garbage = True
            position += 1
        counts.frames += len(found)
        return found


class FrameEncoder:
    """Packs payloads into MAVLink 2 frames as one sender (system, component), numbering them.

    The frames are the ones pymavlink's ``MAVLink.send`` makes, byte for byte (trailing zero
    bytes of the payload dropped but one; signed when given a ``signer``), at a fraction of its cost.
    """

    def __init__(self, sysid: int, compid: int) -> None:
        self.sysid = sysid
        self.compid = compid
        self._seq = 0
        self.signer: Callable[[bytes], bytes] | None = None
        """With a signer, frames are signed: it gives the 13 signature bytes of the frame so far."""

    def frame(self, msgid: int, crc_extra_byte: bytes, payload: bytes) -> bytes:
        """The next frame carrying ``payload`` (already ``trimmed``) of message ``msgid``."""
        signer = self.signer
        header = _V2_HEADER_STRUCT.pack(MAVLINK2_MAGIC, len(payload), 0 if signer is None else _INCOMPAT_SIGNED, 0,
                                        self._seq, self.sysid, self.compid, msgid & 0xFFFF, msgid >> 16)
        self._seq = (self._seq + 1) & 0xFF
        body = header + payload
        crc = mcrf4xx(crc_extra_byte, mcrf4xx(body[1:]))
        framed = body + crc.to_bytes(2, "little")
        return framed if signer is None else framed + signer(framed)


def trimmed(payload: bytes) -> bytes:
    """``payload`` as MAVLink 2 sends it: trailing zero bytes dropped, but never the first byte."""
    return payload.rstrip(b"\0") or b"\0"


class MessagePayloads:
    """The MAVLink 2 payload of any pymavlink message, packed once however many links it goes to.

    Messages of numbers (nearly all telemetry) are packed straight from their fields with the
    class's own ``struct``, ten times faster than ``pack``; messages with text fields go
    through pymavlink's ``pack``, which knows how each dialect version keeps its strings.
    """

    def __init__(self, sysid: int, compid: int) -> None:
        self._scratch = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._packers: dict[type, object] = {}

    def payload(self, msg: mavlink.MAVLink_message) -> bytes:
        """``msg``'s payload, trimmed as MAVLink 2 sends it."""
        packer = self._packers.get(type(msg))
        if packer is None:
            packer = self._packers[type(msg)] = self._packer_for(type(msg))
        return packer(msg)

    def _packer_for(self, cls: type[mavlink.MAVLink_message]):
        if "char" in cls.fieldtypes or not cls.ordered_fieldnames:
            scratch = self._scratch
            return lambda msg: bytes(msg.pack(scratch)[_V2_HEADER:-_CRC_BYTES])
        names = cls.ordered_fieldnames
        pack = cls.unpacker.pack
        if any(cls.array_lengths):
            counts = [max(length, 1) for length in cls.array_lengths]

            def with_arrays(msg):
                flat: list = []
                for name, count in zip(names, counts):
                    value = getattr(msg, name)
                    if count == 1:
                        flat.append(value)
                    else:
                        flat.extend(value)
                return trimmed(pack(*flat))
            return with_arrays
        fields = attrgetter(*names)
        if len(names) == 1:
            return lambda msg: trimmed(pack(fields(msg)))
        return lambda msg: trimmed(pack(*fields(msg)))
