"""MAVLink frames written and read without pymavlink's per-message objects: the hot HIL path.

Writing (MAVLink 2, unsigned): the payload is packed with the message class's own
precompiled struct (pymavlink's ``unpacker``, fields in wire order, arrays flattened),
its trailing zero bytes are cut as MAVLink 2 allows (one byte always stays), and it goes
between the 10-byte header (0xFD, payload length, incompat flags 0, compat flags 0,
sequence, system id, component id, 24-bit message id, little-endian) and the
CRC-16/MCRF4XX of header (without the 0xFD) and payload followed by the message's
CRC_EXTRA byte. That is byte for byte what pymavlink's ``message.pack(mav)`` gives; the
sequence number counts up per writer, one per frame and wrapping at 256, as
``MAVLink.send`` counts it.

Reading: the intact MAVLink 1 and 2 frames of a datagram, found and checked the way a
robust parser finds them, so that noise between frames costs nothing but the bytes.
"""

import struct
from collections.abc import Callable, Mapping

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pymavlink.generator import mavcrc

MessageClass = type[mavlink.MAVLink_message]
Fields = tuple[int | float, ...]
"""A message's payload fields in wire order (``ordered_fieldnames``), arrays flattened."""

MAVLINK2_MAGIC = 0xFD
MAVLINK1_MAGIC = 0xFE
_MAVLINK2_HEADER_BYTES = 10
_MAVLINK1_HEADER_BYTES = 6
_CRC_BYTES = 2
_SIGNATURE_BYTES = 13
_INCOMPAT_SIGNED = 0x01
_MAVLINK2_MAGIC_BYTE = bytes((MAVLINK2_MAGIC,))
_CRC = struct.Struct("<H")


def _pymavlink_crc16(data: bytes) -> int:
    return mavcrc.x25crc(data).crc


crc16: Callable[[bytes], int] = mavcrc.mcrf4xx or _pymavlink_crc16
"""CRC-16/MCRF4XX of data (MAVLink's X.25 checksum): fastcrc's C routine, as pymavlink uses it
when fastcrc is installed, else pymavlink's own (the same numbers, slower)."""


class Mavlink2Writer:
    """Frames payloads as one sender (system id, component id), numbering its frames."""

    def __init__(self, system_id: int, component_id: int) -> None:
        self._sender = bytes((system_id, component_id))
        self._sequence = 0
        self._constants: dict[MessageClass, tuple[bytes, bytes]] = {}

    @property
    def sequence(self) -> int:
        """The sequence number the next frame carries (0..255)."""
        return self._sequence

    def frame(self, message_class: MessageClass, fields: Fields) -> bytes:
        """One MAVLink 2 frame of message_class carrying fields (wire order, arrays flattened)."""
        payload = message_class.unpacker.pack(*fields).rstrip(b"\0") or b"\0"
        constants = self._constants.get(message_class)
        if constants is None:
            constants = self._constants[message_class] = self._constants_of(message_class)
        sender_and_id, crc_extra = constants
        sequence = self._sequence
        self._sequence = (sequence + 1) & 0xFF
        checked = bytes((len(payload), 0, 0, sequence)) + sender_and_id + payload
        return _MAVLINK2_MAGIC_BYTE + checked + _CRC.pack(crc16(checked + crc_extra))

    def _constants_of(self, message_class: MessageClass) -> tuple[bytes, bytes]:
        """(system, component and 24-bit message id as header bytes, the CRC_EXTRA byte)."""
        return self._sender + message_class.id.to_bytes(3, "little"), bytes((message_class.crc_extra,))


def frames_in(data: bytes, crc_extras: Mapping[int, int]) -> list[tuple[int, bytes, bytes]]:
    """(message id, payload, whole frame) of each intact frame in data whose id is in crc_extras, in order.

    A frame is intact when it is complete, its MAVLink 2 incompat flags are known (a
    signature is skipped unchecked, as pymavlink does without a key) and its CRC, seeded with
    the id's CRC_EXTRA from crc_extras, matches. Anything else, noise or a frame of another
    id, is stepped over one byte at a time. Payloads are as sent: a MAVLink 2 payload may be
    shorter than the message (trailing zeros cut); see padded_payload.
    """
    frames: list[tuple[int, bytes, bytes]] = []
    size = len(data)
    start = 0
    while start < size:
        magic = data[start]
        if magic == MAVLINK2_MAGIC and start + _MAVLINK2_HEADER_BYTES <= size:
            incompat_flags = data[start + 2]
            known_flags = not incompat_flags & ~_INCOMPAT_SIGNED
            message_id = int.from_bytes(data[start + 7 : start + 10], "little")
            payload_start = start + _MAVLINK2_HEADER_BYTES
            signature_bytes = _SIGNATURE_BYTES if incompat_flags else 0
        elif magic == MAVLINK1_MAGIC and start + _MAVLINK1_HEADER_BYTES <= size:
            known_flags = True
            message_id = data[start + 5]
            payload_start = start + _MAVLINK1_HEADER_BYTES
            signature_bytes = 0
        else:
            start += 1
            continue
        crc_extra = crc_extras.get(message_id)
        crc_start = payload_start + data[start + 1]
        frame_end = crc_start + _CRC_BYTES + signature_bytes
        if (
            known_flags
            and crc_extra is not None
            and frame_end <= size
            and crc16(data[start + 1 : crc_start] + bytes((crc_extra,))) == _CRC.unpack_from(data, crc_start)[0]
        ):
            frames.append((message_id, data[payload_start:crc_start], data[start:frame_end]))
            start = frame_end
        else:
            start += 1
    return frames


def padded_payload(message_class: MessageClass, payload: bytes) -> bytes:
    """The payload at message_class's full length: cut zeros restored, unknown extensions dropped."""
    size = message_class.unpacker.size
    return payload[:size].ljust(size, b"\0")
