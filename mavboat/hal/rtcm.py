"""RTK corrections from a ground station: GPS_RTCM_DATA reassembled, checked with pyrtcm, for the GPS port.

GPS_RTCM_DATA carries up to 180 bytes; ``flags`` bit 0 says the message is fragmented, bits
1-2 are the fragment (0-3) and bits 3-7 the sequence id (0-31). A fragment shorter than 180
bytes is the last of its message. A message is given on once whole, in order; a fragment
of a sequence already given on, or a repeat of the last unfragmented message, is a
duplicate and is dropped; a new sequence before the current one is whole discards it (a
broken sequence). The whole message is then cut into RTCM 3 frames; each passes pyrtcm's
CRC-24Q check or is dropped, and the good ones go to the receiver byte for byte.
"""

from __future__ import annotations

from dataclasses import dataclass

from pyrtcm import RTCMReader, VALCKSUM
from pyrtcm.exceptions import RTCMMessageError, RTCMParseError, RTCMTypeError

FRAGMENT_BYTES = 180
MAX_FRAGMENTS = 4
RTCM3_PREAMBLE = 0xD3
RTCM3_HEADER_BYTES = 3
RTCM3_CRC_BYTES = 3


@dataclass
class RtcmCounts:
    """What the corrections did: messages and bytes given on, what was dropped and why."""

    messages: int = 0
    frames: int = 0
    bytes_out: int = 0
    duplicates: int = 0
    broken_sequences: int = 0
    bad_frames: int = 0


class RtcmReassembler:
    """GPS_RTCM_DATA payloads in (flags, data), checked RTCM 3 bytes out."""

    def __init__(self) -> None:
        self.counts = RtcmCounts()
        self._sequence: int | None = None
        self._fragments: dict[int, bytes] = {}
        self._last_fragment: int | None = None
        self._done_sequence: int | None = None
        self._last_whole: bytes | None = None
        self._partial = bytearray()

    def add(self, flags: int, data: bytes) -> bytes:
        """One GPS_RTCM_DATA; the checked bytes it completes (b"" when none)."""
        if not flags & 1:
            if data == self._last_whole:
                self.counts.duplicates += 1
                return b""
            self._last_whole = data
            return self._message(data)
        fragment, sequence = (flags >> 1) & 0x3, (flags >> 3) & 0x1F
        if sequence == self._done_sequence:
            self.counts.duplicates += 1
            return b""
        if sequence != self._sequence:
            if self._fragments:
                self.counts.broken_sequences += 1
            self._sequence, self._fragments, self._last_fragment = sequence, {}, None
        if fragment in self._fragments:
            self.counts.duplicates += 1
            return b""
        self._fragments[fragment] = data
        if len(data) < FRAGMENT_BYTES or fragment == MAX_FRAGMENTS - 1:
            self._last_fragment = fragment
        last = self._last_fragment
        if last is None or any(i not in self._fragments for i in range(last + 1)):
            return b""
        whole = b"".join(self._fragments[i] for i in range(last + 1))
        self._done_sequence, self._sequence, self._fragments, self._last_fragment = sequence, None, {}, None
        return self._message(whole)

    def _message(self, data: bytes) -> bytes:
        self.counts.messages += 1
        good = bytearray()
        for frame in self._frames(data):
            try:
                RTCMReader.parse(frame, validate=VALCKSUM)
            except (RTCMParseError, RTCMMessageError, RTCMTypeError, ValueError):
                self.counts.bad_frames += 1
                continue
            self.counts.frames += 1
            good += frame
        self.counts.bytes_out += len(good)
        return bytes(good)

    def _frames(self, data: bytes) -> list[bytes]:
        """The RTCM 3 frames in ``data``; bytes outside any frame are counted as bad and skipped."""
        frames = []
        index = 0
        while index < len(data):
            if data[index] != RTCM3_PREAMBLE:
                next_start = data.find(bytes((RTCM3_PREAMBLE,)), index)
                self.counts.bad_frames += 1
                if next_start < 0:
                    break
                index = next_start
                continue
            if index + RTCM3_HEADER_BYTES > len(data):
                self.counts.bad_frames += 1
                break
            length = int.from_bytes(data[index + 1:index + 3], "big") & 0x3FF
            end = index + RTCM3_HEADER_BYTES + length + RTCM3_CRC_BYTES
            if end > len(data):
                self.counts.bad_frames += 1
                break
            frames.append(data[index:end])
            index = end
        return frames
