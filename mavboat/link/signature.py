"""MAVLink 2 signatures on the wire: the 13 bytes after a signed frame's CRC, made and checked.

A signed frame sets incompatibility flag 0x01 and ends with ``link_id`` (1 byte), a
timestamp (6 bytes, little-endian, in 10 us units since 2015-01-01 UTC) and the first 6
bytes of SHA-256(secret key + the frame up to and including the timestamp). The devguide's
``message_signing.md`` defines it; pymavlink and ArduPilot make the same bytes.
"""

from __future__ import annotations

import hashlib
import hmac
import time
from typing import NamedTuple

SIGNATURE_BYTES = 13
KEY_BYTES = 32
TAG_BYTES = 6
INCOMPAT_SIGNED = 0x01
EPOCH_OFFSET_S = 1420070400
"""2015-01-01 00:00:00 UTC, the signing timestamps' zero."""
TICKS_PER_S = 100_000
"""Signing timestamps count 10 us ticks."""
TIMESTAMP_MAX = (1 << 48) - 1


class SignatureFields(NamedTuple):
    """The signature block of a signed frame, read from its last 13 bytes."""

    link_id: int
    timestamp: int
    tag: bytes


def timestamp_now(unix_s: float | None = None) -> int:
    """The signing timestamp of ``unix_s`` (default: now); 0 before 2015."""
    now_s = time.time() if unix_s is None else unix_s
    return max(0, int((now_s - EPOCH_OFFSET_S) * TICKS_PER_S))


def signature_fields(frame: bytes | bytearray) -> SignatureFields:
    """The signature block of ``frame``, a whole signed frame."""
    block = frame[-SIGNATURE_BYTES:]
    return SignatureFields(block[0], int.from_bytes(block[1:7], "little"), bytes(block[7:]))


def tag(key: bytes, signed_part: bytes | bytearray) -> bytes:
    """The 6-byte tag over ``signed_part`` (the frame from its magic byte to the end of its timestamp)."""
    return hashlib.sha256(key + signed_part).digest()[:TAG_BYTES]


def tag_matches(key: bytes, frame: bytes | bytearray) -> bool:
    """True when ``frame`` (a whole signed frame) carries the tag ``key`` gives it; constant time."""
    return hmac.compare_digest(tag(key, frame[:-TAG_BYTES]), bytes(frame[-TAG_BYTES:]))


def signature_block(key: bytes, unsigned_part: bytes, link_id: int, timestamp: int) -> bytes:
    """The 13 bytes that sign ``unsigned_part`` (header with the signed flag, payload, CRC)."""
    head = bytes((link_id & 0xFF,)) + timestamp.to_bytes(6, "little")
    return head + tag(key, unsigned_part + head)
