"""Append-only log files that rotate into numbered segments under a total size bound.

A log is a series of files ``<stem>-001<suffix>``, ``<stem>-002<suffix>``, ... in one
folder. Every segment starts with the same header (a state log's schema, nothing for a
tlog), so each one can be read on its own. Writes are whole records or blocks, one
``write`` call each, so a crash can only leave a partial block at the end of the last
segment. When the segments together exceed the total bound the oldest are deleted (the
most recent data is what a lost or damaged boat needs). A write error (disk full, card
pulled) is logged once and the log stops: logging never stops the boat.
"""

from __future__ import annotations

import logging
import os
import re
from pathlib import Path
from typing import BinaryIO

logger = logging.getLogger(__name__)

MIN_SEGMENT_BYTES = 4096
"""Smallest segment size accepted (a header and a few blocks)."""


class LogWriteError(OSError):
    """A log segment could not be created (the folder is missing or not writable)."""


def segment_name(stem: str, index: int, suffix: str) -> str:
    """File name of segment ``index`` (1-based): ``telemetry-001.tlog``."""
    return f"{stem}-{index:03d}{suffix}"


def segment_paths(directory: Path, stem: str, suffix: str) -> list[Path]:
    """The existing segments of one log in ``directory``, oldest first."""
    pattern = re.compile(rf"^{re.escape(stem)}-(\d+){re.escape(suffix)}$")
    found = []
    for path in directory.iterdir() if directory.is_dir() else ():
        match = pattern.match(path.name)
        if match:
            found.append((int(match.group(1)), path))
    return [path for _, path in sorted(found)]


class SegmentedFile:
    """One log written as numbered segments, each at most ``max_segment_bytes`` long.

    Parameters
    ----------
    directory : Path
        The run folder (must exist).
    stem, suffix : str
        Segment names are ``<stem>-NNN<suffix>``.
    header : bytes
        Written at the start of every segment.
    max_segment_bytes : int
        A segment is closed and the next one begun before a write would take it past this.
    max_total_bytes : int
        Oldest segments are deleted while the segments together are larger than this.

    Raises
    ------
    ValueError
        When a bound is too small for the header, or the total is smaller than a segment.
    LogWriteError
        When the first segment cannot be created.
    """

    def __init__(self, directory: Path, stem: str, suffix: str, header: bytes = b"",
                 max_segment_bytes: int = 64 * 1024 * 1024, max_total_bytes: int = 1024 * 1024 * 1024) -> None:
        if max_segment_bytes < max(MIN_SEGMENT_BYTES, 2 * len(header)):
            raise ValueError(f"max_segment_bytes {max_segment_bytes} is too small "
                             f"(at least {max(MIN_SEGMENT_BYTES, 2 * len(header))} for this log)")
        if max_total_bytes < max_segment_bytes:
            raise ValueError(f"max_total_bytes {max_total_bytes} is smaller than max_segment_bytes {max_segment_bytes}")
        self._directory = directory
        self._stem = stem
        self._suffix = suffix
        self._header = header
        self._max_segment_bytes = max_segment_bytes
        self._max_total_bytes = max_total_bytes
        self._index = 0
        self._file: BinaryIO | None = None
        self._size = 0
        self._closed_sizes: list[tuple[Path, int]] = []
        self.failed = False
        try:
            self._open_next()
        except OSError as exc:
            raise LogWriteError(f"{directory / segment_name(stem, 1, suffix)}: {exc.strerror or exc}") from None

    @property
    def path(self) -> Path:
        """The segment being written."""
        return self._directory / segment_name(self._stem, self._index, self._suffix)

    def write(self, data: bytes) -> None:
        """Append ``data`` (whole records) to the current segment, rotating first if it would overflow."""
        if self.failed or self._file is None or not data:
            return
        try:
            if self._size + len(data) > self._max_segment_bytes and self._size > len(self._header):
                self._rotate()
            self._file.write(data)
            self._size += len(data)
        except OSError as exc:
            self._fail(exc)

    def close(self) -> None:
        """Flush the segment to disk (fsync) and close it; at the end of a run, not in the loop."""
        if self._file is None:
            return
        try:
            os.fsync(self._file.fileno())
        except OSError:
            pass
        self._file.close()
        self._file = None

    def _open_next(self) -> None:
        self._index += 1
        self._file = open(self.path, "wb", buffering=0)
        self._size = 0
        if self._header:
            self._file.write(self._header)
            self._size = len(self._header)

    def _rotate(self) -> None:
        # No fsync here: a rotation happens inside the loop, and the kernel has the data already.
        finished = self.path
        self._file.close()
        self._closed_sizes.append((finished, self._size))
        self._open_next()
        self._enforce_total()

    def _enforce_total(self) -> None:
        total = self._size + sum(size for _, size in self._closed_sizes)
        while self._closed_sizes and total > self._max_total_bytes:
            oldest, size = self._closed_sizes.pop(0)
            try:
                oldest.unlink()
            except OSError as exc:
                logger.warning("%s: cannot delete old segment: %s", oldest, exc)
            else:
                logger.warning("%s: deleted to keep the log under %d bytes", oldest.name, self._max_total_bytes)
            total -= size

    def _fail(self, exc: OSError) -> None:
        self.failed = True
        logger.error("%s: write failed (%s); this log stops here", self.path, exc.strerror or exc)
        try:
            if self._file is not None:
                self._file.close()
        except OSError:
            pass
        self._file = None
