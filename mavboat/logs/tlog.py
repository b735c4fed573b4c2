"""The telemetry log: every MAVLink message in and out, as pymavlink's ``.tlog``.

Each record is an 8-byte big-endian timestamp in microseconds since the UNIX epoch,
followed by the packet exactly as it went over the wire (pymavlink's ``mavlogfile``,
``mavlogdump.py``, MAVExplorer and ``mavgraph.py`` read it as it is). The timestamp is
``anchor + vehicle time``: in SITL the vehicle clock is simulated time, so a run faster
than real time still has coherent intervals, dated from the moment the run started.

As MAVProxy does, the two low bits of the timestamp say where a packet went (its
``_link`` on reading): 0 received from a ground-station link, 3 sent by the vehicle. The
simulator's own log of a SITL run (``sitl.tlog``, stamped on the same clock) uses 1 for the
HIL frames it sent the vehicle, 2 for its truth and 3 for the vehicle's answers, so the two
files read together give every packet of the run.

A SETUP_SIGNING message is logged with its secret key blanked to 0xFF bytes (MAVLink
signing guide: the key never goes into a log).
"""

from __future__ import annotations

import logging
import struct
import time
from collections.abc import Sequence
from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.logs.segments import SegmentedFile
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

LINK_GROUND_STATION = 0
"""Low timestamp bits of a packet received from a ground-station link."""
LINK_SENT = 3
"""Low timestamp bits of a packet the vehicle sent (on any link)."""

TLOG_SUFFIX = ".tlog"
TLOG_STEM = "telemetry"
_TIMESTAMP = struct.Struct(">Q")
_BLANK_KEY = [0xFF] * 32


class TlogWriter:
    """Buffers packets with their timestamps and appends them to a segmented ``.tlog``.

    Parameters
    ----------
    files : SegmentedFile
        Where the records go (no header).
    unix_time_s : callable
        Seconds since the UNIX epoch to stamp a packet with (anchor + vehicle time).
    sysid, compid : int
        Source ids for packing a message that was never packed (sent on no link).
    flush_bytes : int
        The buffer is written once it holds this many bytes...
    flush_interval_s : float
        ...or this much wall time after the last write, whichever comes first.
    """

    def __init__(self, files: SegmentedFile, unix_time_s: Callable[[], float], sysid: int = 1, compid: int = 1,
                 flush_bytes: int = 32 * 1024, flush_interval_s: float = 1.0) -> None:
        self._files = files
        self._unix_time_s = unix_time_s
        self._packer = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._buffer = bytearray()
        self._flush_bytes = flush_bytes
        self._flush_interval_s = flush_interval_s
        self._last_flush_wall_s = time.monotonic()
        self._failed = False
        self.records = 0

    def record(self, msg: mavlink.MAVLink_message, link: int) -> None:
        """Log ``msg`` now, with ``link`` (0-3) in the timestamp's low bits; never raises."""
        if self._failed:
            return
        try:
            packet = self._packet(msg)
        except Exception:
            self._failed = True
            logger.exception("tlog: cannot log a %s; the tlog stops here (the boat goes on)", msg.get_type())
            return
        self.record_frames((packet,), link)

    def record_frames(self, frames: Sequence[bytes], link: int) -> None:
        """Log packets already on the wire (bytes, each one whole frame) with one timestamp; never raises."""
        if self._failed or not frames:
            return
        try:
            stamp = _TIMESTAMP.pack((int(round(self._unix_time_s() * 1e6)) & ~3) | (link & 3))
        except Exception:
            self._failed = True
            logger.exception("tlog: no time to stamp a packet with; the tlog stops here (the boat goes on)")
            return
        buffer = self._buffer
        for frame in frames:
            buffer += stamp
            buffer += frame
        self.records += len(frames)
        if len(buffer) >= self._flush_bytes or time.monotonic() - self._last_flush_wall_s >= self._flush_interval_s:
            self.flush()

    def tap(self, direction: str, endpoint: Endpoint | None, msg: mavlink.MAVLink_message,
            frame: bytes | None = None) -> None:
        """``Router.taps`` hook: messages received from and sent to the ground-station links.

        A message sent is logged as the frame that went out (``frame``), once however many
        links it went out on.
        """
        if direction == "out" and frame is not None and msg.get_type() != "SETUP_SIGNING":
            self.record_frames((frame,), LINK_SENT)
        else:
            self.record(msg, LINK_SENT if direction == "out" else LINK_GROUND_STATION)

    def flush(self) -> None:
        """Write what is buffered."""
        if self._buffer:
            self._files.write(bytes(self._buffer))
            self._buffer.clear()
        self._last_flush_wall_s = time.monotonic()

    def close(self) -> None:
        """Write what is buffered and close the file."""
        self.flush()
        self._files.close()

    def _packet(self, msg: mavlink.MAVLink_message) -> bytes:
        if msg.get_type() == "SETUP_SIGNING":
            blank = mavlink.MAVLink_setup_signing_message(
                msg.target_system, msg.target_component, _BLANK_KEY, msg.initial_timestamp)
            return bytes(blank.pack(self._packer))
        buffer = msg.get_msgbuf()
        if not buffer:  # never packed: it went out on no link
            buffer = msg.pack(self._packer)
        return bytes(buffer)
