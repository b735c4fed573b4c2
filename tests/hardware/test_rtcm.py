"""GPS_RTCM_DATA reassembly: order, sequence ids, duplicates, broken sequences, pyrtcm's check."""

from __future__ import annotations

from pyrtcm import RTCMMessage

from mavboat.hal.rtcm import FRAGMENT_BYTES, RtcmReassembler


def rtcm_frame(payload_bytes: int, seed: int) -> bytes:
    """A valid RTCM 3 frame (message 1005 header, padded) of about ``payload_bytes``."""
    body = b"\x3e\xd0" + bytes((seed + i) % 256 for i in range(payload_bytes - 2))
    return RTCMMessage(payload=body).serialize()


def fragments(data: bytes, sequence: int) -> list[tuple[int, bytes]]:
    chunks = [data[i:i + FRAGMENT_BYTES] for i in range(0, len(data), FRAGMENT_BYTES)]
    if len(data) % FRAGMENT_BYTES == 0 and len(chunks) < 4:
        chunks.append(b"")
    return [(1 | (i << 1) | (sequence << 3), chunk) for i, chunk in enumerate(chunks)]


def test_unfragmented_passes_byte_for_byte() -> None:
    data = rtcm_frame(19, 0) + rtcm_frame(40, 1)
    assert RtcmReassembler().add(0, data) == data


def test_fragments_in_order_and_duplicates_dropped() -> None:
    data = rtcm_frame(400, 3)
    rtcm = RtcmReassembler()
    parts = fragments(data, 5)
    assert len(parts) == 3
    out = b"".join(rtcm.add(flags, chunk) for flags, chunk in [parts[0], parts[0], parts[2], parts[1]])
    assert out == data
    assert rtcm.add(*parts[1]) == b"" and rtcm.counts.duplicates == 2


def test_a_broken_sequence_is_discarded() -> None:
    first, second = rtcm_frame(300, 1), rtcm_frame(300, 2)
    rtcm = RtcmReassembler()
    assert rtcm.add(*fragments(first, 1)[0]) == b""
    out = b"".join(rtcm.add(flags, chunk) for flags, chunk in fragments(second, 2))
    assert out == second and rtcm.counts.broken_sequences == 1


def test_a_corrupt_frame_is_dropped_the_rest_kept() -> None:
    good, bad = rtcm_frame(50, 1), bytearray(rtcm_frame(50, 2))
    bad[10] ^= 0xFF
    rtcm = RtcmReassembler()
    assert rtcm.add(0, bytes(bad) + good) == good
    assert rtcm.counts.bad_frames == 1
