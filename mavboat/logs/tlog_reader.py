"""Reading a ``.tlog`` back: records in order, with damaged and truncated parts reported.

The framing is walked directly (timestamp, then a MAVLink 1 or 2 frame whose length the
header gives, read by the link's ``mavboat.link.wire.frame_at``), so that messages of
unwanted types are skipped without decoding and the exact byte where a file breaks is
known. A truncated last record ends the reading with a warning naming the file, the byte
and how many messages came before it. Bytes that do not frame or fail their CRC in the
middle of a file (a foreign log, a damaged card) are skipped up to the next record that
decodes, with a warning saying how many.
"""

from __future__ import annotations

import heapq
import logging
import mmap
from pathlib import Path
from typing import Callable, Iterable, Iterator, NamedTuple, Sequence

from mavboat.link.wire import MAVLINK1_MAGIC, MAVLINK2_MAGIC, frame_at
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

_STAMP_BYTES = 8
"""Each record starts with its big-endian timestamp in microseconds (``mavboat.logs.tlog``)."""
_MAGIC_BYTES = (MAVLINK1_MAGIC, MAVLINK2_MAGIC)
_RESYNC_WINDOW_S = 24 * 3600.0
"""A record found while resynchronising must be within a day of the last good one."""

ProgressCallback = Callable[[int, int], None]
"""Called with (bytes read, total bytes) as reading goes."""


class TlogRecord(NamedTuple):
    """One logged packet: when (UNIX seconds), its link bits (see ``mavboat.logs.tlog``), the message."""

    unix_time_s: float
    link: int
    msg: mavlink.MAVLink_message


def message_ids(types: Iterable[str]) -> set[int]:
    """MAVLink ids of the named message types (unknown names are ignored)."""
    wanted = set(types)
    return {msg_id for msg_id, cls in mavlink.mavlink_map.items() if cls.msgname in wanted}


def iter_tlog(path: Path, types: Iterable[str] | None = None, problems: list[str] | None = None,
              progress: ProgressCallback | None = None) -> Iterator[TlogRecord]:
    """Every record of the tlog at ``path`` (of ``types`` only, when given), in file order.

    Problems (a truncated end, skipped damaged bytes) are logged as warnings and appended
    to ``problems`` when a list is given.
    """
    wanted = message_ids(types) if types is not None else None
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    with open(path, "rb") as handle:
        size = handle.seek(0, 2)
        if size == 0:
            return
        data = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            yield from _walk(path, data, size, wanted, parser, problems, progress)
        finally:
            data.close()


def iter_tlogs(paths: Sequence[Path], types: Iterable[str] | None = None, problems: list[str] | None = None,
               progress: ProgressCallback | None = None) -> Iterator[TlogRecord]:
    """The records of several tlogs stamped on one clock, merged in time order (see ``iter_tlog``).

    A run's tlog segments and the simulator's log (``mavboat.logs.run_folder``) read as one.
    Progress counts the bytes read over all of them.
    """
    wanted = tuple(types) if types is not None else None
    if len(paths) == 1:
        yield from iter_tlog(paths[0], wanted, problems, progress)
        return
    sizes = [path.stat().st_size for path in paths]
    done = [0] * len(paths)

    def file_progress(index: int) -> ProgressCallback | None:
        if progress is None:
            return None

        def report(read: int, _size: int) -> None:
            done[index] = read
            progress(sum(done), sum(sizes))

        return report

    streams = [iter_tlog(path, wanted, problems, file_progress(i)) for i, path in enumerate(paths)]
    yield from heapq.merge(*streams, key=lambda record: record.unix_time_s)


def _walk(path: Path, data, size: int, wanted: set[int] | None, parser, problems: list[str] | None,
          progress: ProgressCallback | None) -> Iterator[TlogRecord]:
    offset = 0
    count = 0
    last_time_s: float | None = None
    next_progress = 0
    while offset < size:
        if progress is not None and offset >= next_progress:
            progress(offset, size)
            next_progress = offset + max(size // 200, 65536)
        decoded = _decode_at(data, offset, size, wanted, parser)
        if decoded == "truncated":
            _report(problems, f"{path.name}: truncated at byte {offset} of {size}: the last record is "
                              f"incomplete; read {count} messages up to there")
            break
        if decoded == "damaged":
            resumed = _resync(data, offset + 1, size, parser, last_time_s)
            skipped = (resumed if resumed is not None else size) - offset
            if resumed is None:
                _report(problems, f"{path.name}: damaged data from byte {offset} to the end ({skipped} bytes) "
                                  f"skipped; read {count} messages before it")
                break
            _report(problems, f"{path.name}: {skipped} bytes of damaged data skipped at byte {offset}")
            offset = resumed
            continue
        record, length = decoded
        offset += length
        if record is None:
            continue
        last_time_s = record.unix_time_s
        count += 1
        yield record
    if progress is not None:
        progress(size, size)


def _decode_at(data, offset: int, size: int, wanted: set[int] | None, parser):
    """("truncated" | "damaged" | (record or None when skipped, record length)) at ``offset``."""
    frame_start = offset + _STAMP_BYTES
    if frame_start >= size:
        return "truncated"
    frame = frame_at(data, frame_start)
    if frame is None:
        return "damaged"
    msg_id, _, _, frame_end = frame
    if frame_end > size:
        return "truncated"
    if wanted is not None and msg_id not in wanted:
        return None, frame_end - offset
    try:
        msg = parser.decode(bytearray(data[frame_start:frame_end]))
    except mavlink.MAVError:
        return "damaged"
    stamp = int.from_bytes(data[offset:frame_start], "big")
    return TlogRecord(stamp * 1e-6, stamp & 3, msg), frame_end - offset


def _resync(data, start: int, size: int, parser, last_time_s: float | None) -> int | None:
    """The first offset from ``start`` where a known message decodes with its CRC, dated plausibly."""
    for offset in range(start, size - _STAMP_BYTES):
        if data[offset + _STAMP_BYTES] not in _MAGIC_BYTES:
            continue
        decoded = _decode_at(data, offset, size, None, parser)
        if isinstance(decoded, tuple) and not isinstance(decoded[0].msg, mavlink.MAVLink_unknown):
            record = decoded[0]
            if last_time_s is None or abs(record.unix_time_s - last_time_s) <= _RESYNC_WINDOW_S:
                return offset
    return None


def _report(problems: list[str] | None, text: str) -> None:
    logger.warning("%s", text)
    if problems is not None:
        problems.append(text)
