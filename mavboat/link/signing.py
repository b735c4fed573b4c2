"""The signing gate: which received messages may act on the boat, and the signer of what it sends.

With no key every message passes. Once a key is set:

* a MAVLink 2 frame signed with the key passes if its timestamp moves its stream on
  (a stream is one link, one sender's link id, system and component): the tag is checked
  first, and only then is the stream's timestamp stored, so a forged frame changes nothing;
* a repeated or older timestamp is a replay; a new stream more than a minute behind the
  boat's signing clock is stale;
* a MAVLink 1 frame is refused (it cannot be signed: the downgrade of CVE-2020-10283);
* an unsigned HEARTBEAT or RADIO_STATUS is *harmless*: it reaches the log and only the
  handlers that subscribed for unsigned input (none acts on the boat); any other unsigned
  message is refused;
* a loopback link (127.0.0.1, ::1) may be exempt, if ``local_exempt()`` says so (the
  SIGNING_LOCAL parameter), as ArduPilot exempts USB.

Every refusal is counted by reason; the first of each reason is logged as a warning.
"""

from __future__ import annotations

import logging
from collections import Counter, OrderedDict
from dataclasses import dataclass
from enum import Enum, IntEnum
from typing import Callable, Mapping

from mavboat.link.endpoint import Endpoint
from mavboat.link.signature import (INCOMPAT_SIGNED, SIGNATURE_BYTES, TICKS_PER_S, TIMESTAMP_MAX, signature_block,
                                    signature_fields, tag_matches, timestamp_now)
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

HARMLESS_UNSIGNED = frozenset({"HEARTBEAT", "RADIO_STATUS"})
"""Messages let in unsigned; they reach only handlers that subscribed for unsigned input."""
NEW_STREAM_SLACK_TICKS = 60 * TICKS_PER_S
"""A new stream may start at most one minute behind the boat's signing clock (the MAVLink rule)."""
MAX_STREAMS = 256
"""Streams remembered; the least recently heard goes first (only correctly signed frames make one)."""
_MAVLINK1_MAGIC = 0xFE


class Verdict(IntEnum):
    """What the gate says of a received message."""

    REJECT = 0
    HARMLESS = 1
    ACCEPT = 2


class Rejection(str, Enum):
    """Why a message was refused."""

    UNSIGNED = "unsigned"
    BAD_SIGNATURE = "bad signature"
    REPLAY = "replay"
    STALE = "stale"
    MAVLINK1 = "mavlink1"


@dataclass(frozen=True)
class SigningCounts:
    """What the gate let in and refused since the start."""

    enabled: bool
    signed: int
    local: int
    harmless: int
    rejected: Mapping[Rejection, int]

    def text(self) -> str:
        """One line for a STATUSTEXT and the log."""
        if not self.enabled:
            return "signing off"
        refused = ", ".join(f"{reason.value} {self.rejected.get(reason, 0)}" for reason in Rejection)
        return f"signing on: signed {self.signed} local {self.local} harmless {self.harmless}; refused {refused}"


StreamKey = tuple[int, int, int, int]
"""(our link index, the sender's link id, its system id, its component id)."""


class SigningGate:
    """Judges each received message and signs each sent frame, with one key for every link."""

    def __init__(self, key: bytes | None, timestamp: int = 0,
                 local_exempt: Callable[[], bool] = lambda: False) -> None:
        self._key = key
        self._timestamp = max(timestamp, timestamp_now())
        self._local_exempt = local_exempt
        self._streams: OrderedDict[StreamKey, int] = OrderedDict()
        self._signed = self._local = self._harmless = 0
        self._rejected: Counter[Rejection] = Counter()

    @property
    def enabled(self) -> bool:
        """True once a key is set."""
        return self._key is not None

    @property
    def timestamp(self) -> int:
        """The boat's signing clock: the newest timestamp sent or correctly received."""
        return self._timestamp

    def set_key(self, key: bytes | None, timestamp: int = 0) -> None:
        """Use ``key`` from now on (None: signing off); the streams heard so far are forgotten."""
        self._key = key
        self._timestamp = max(self._timestamp, min(timestamp, TIMESTAMP_MAX))
        self._streams.clear()

    def counts(self) -> SigningCounts:
        """The counters, as they are now."""
        return SigningCounts(self.enabled, self._signed, self._local, self._harmless, dict(self._rejected))

    # ------------------------------------------------------------------ received
    def check(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> Verdict:
        """The verdict on ``msg`` received on ``ep``; only a correctly signed frame moves a stream on."""
        key = self._key
        if key is None:
            return Verdict.ACCEPT
        frame = msg.get_msgbuf()
        if not frame or frame[0] == _MAVLINK1_MAGIC:
            return self._exempt_or(ep, msg, Rejection.MAVLINK1)
        if not frame[2] & INCOMPAT_SIGNED or len(frame) < SIGNATURE_BYTES + 12:
            if msg.get_type() in HARMLESS_UNSIGNED:
                self._harmless += 1
                return Verdict.HARMLESS
            return self._exempt_or(ep, msg, Rejection.UNSIGNED)
        if not tag_matches(key, frame):
            return self._exempt_or(ep, msg, Rejection.BAD_SIGNATURE)
        fields = signature_fields(frame)
        stream = (ep.index, fields.link_id, msg.get_srcSystem(), msg.get_srcComponent())
        last = self._streams.get(stream)
        if last is not None and fields.timestamp <= last:
            return self._refuse(ep, msg, Rejection.REPLAY)
        if last is None and fields.timestamp + NEW_STREAM_SLACK_TICKS < self._timestamp:
            return self._refuse(ep, msg, Rejection.STALE)
        self._streams[stream] = fields.timestamp
        self._streams.move_to_end(stream)
        if len(self._streams) > MAX_STREAMS:
            self._streams.popitem(last=False)
        self._timestamp = max(self._timestamp, fields.timestamp)
        self._signed += 1
        return Verdict.ACCEPT

    def _exempt_or(self, ep: Endpoint, msg: mavlink.MAVLink_message, reason: Rejection) -> Verdict:
        if ep.is_loopback and self._local_exempt():
            self._local += 1
            return Verdict.ACCEPT
        return self._refuse(ep, msg, reason)

    def _refuse(self, ep: Endpoint, msg: mavlink.MAVLink_message, reason: Rejection) -> Verdict:
        self._rejected[reason] += 1
        level = logging.WARNING if self._rejected[reason] == 1 else logging.DEBUG
        logger.log(level, "signing: refused %s %s from %d/%d on %s (further ones are counted)", reason.value,
                   msg.get_type(), msg.get_srcSystem(), msg.get_srcComponent(), ep.url)
        return Verdict.REJECT

    # ------------------------------------------------------------------ sent
    def next_timestamp(self) -> int:
        """A timestamp for the next frame sent: never behind the wall clock, always past the last one."""
        self._timestamp = min(max(self._timestamp + 1, timestamp_now()), TIMESTAMP_MAX)
        return self._timestamp

    def sign_links(self, endpoints: list[Endpoint]) -> None:
        """Make every link sign what it sends with the current key (or stop signing, without one)."""
        for ep in endpoints:
            ep.encoder.signer = None if self._key is None else self._signer(ep.index & 0xFF)

    def _signer(self, link_id: int) -> Callable[[bytes], bytes]:
        key = self._key
        assert key is not None

        def sign(unsigned_part: bytes) -> bytes:
            return signature_block(key, unsigned_part, link_id, self.next_timestamp())
        return sign
