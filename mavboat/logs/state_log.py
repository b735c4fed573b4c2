"""The state log: fixed-width binary rows in framed blocks, with the schema in the file.

Why this format: the loop writes up to 50 rows a second and must spend microseconds on each,
so rows are packed as float64 into a buffer and written once a block is full, converted in one numpy
call to a packed structured dtype (float64 where precision needs it, float32 and small
integers elsewhere: about 280 bytes a row, 50 MB an hour at 50 Hz). Reading needs numpy alone:
one ``np.frombuffer`` per block gives named columns. CSV would be five times larger and
slow to write; ``.npy``/``.npz`` cannot be appended to safely; HDF5 and Parquet add a
dependency; DataFlash needs its own FMT machinery (research B3: not for now).

Layout of a segment (little-endian)::

    b"MAVBOAT-STATELOG\\n"            magic line
    uint32 n, then n bytes of JSON      the schema: columns (name, dtype, unit,
                                        description), block layout, run metadata
    blocks, each:
        b"MBLK", uint32 rows, uint32 CRC-32 of the rows, rows x itemsize bytes

A crash can only cut the last block short; a power loss can leave zeros at the end. The
reader stops at the first block whose magic, length or CRC is wrong and warns, keeping
every block before it. Reading by hand, with numpy only::

    head = f.read(17); n = int.from_bytes(f.read(4), "little"); schema = json.loads(f.read(n))
    dtype = np.dtype([(c["name"], c["dtype"]) for c in schema["columns"]])
    then per block: 12-byte header, np.frombuffer(f.read(rows * dtype.itemsize), dtype)
"""

from __future__ import annotations

import json
import logging
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mavboat.logs.segments import SegmentedFile

logger = logging.getLogger(__name__)

MAGIC = b"MAVBOAT-STATELOG\n"
FORMAT_VERSION = 1
BLOCK_MAGIC = b"MBLK"
STATE_LOG_SUFFIX = ".statelog"
STATE_LOG_STEM = "state"
_BLOCK_HEADER = struct.Struct("<4sII")
_LENGTH = struct.Struct("<I")


class StateLogError(ValueError):
    """A file that is not a state log, or segments whose schemas disagree."""


@dataclass(frozen=True)
class ColumnSpec:
    """One column of the state log: name, numpy dtype string, unit and what it holds."""

    name: str
    dtype: str
    unit: str
    description: str


def encode_header(columns: Sequence[ColumnSpec], meta: dict[str, Any]) -> bytes:
    """The segment header: magic line, length, JSON schema."""
    schema = {
        "format": "mavboat-statelog",
        "version": FORMAT_VERSION,
        "columns": [{"name": c.name, "dtype": c.dtype, "unit": c.unit, "description": c.description} for c in columns],
        "block": {"magic": BLOCK_MAGIC.decode(), "header": "<4sII: magic, rows, CRC-32 (zlib) of the row bytes",
                  "byte_order": "little"},
        "meta": meta,
    }
    text = json.dumps(schema, separators=(",", ":")).encode()
    return MAGIC + _LENGTH.pack(len(text)) + text


def row_dtype(columns: Sequence[ColumnSpec]) -> np.dtype:
    """The packed structured dtype of one row."""
    return np.dtype([(c.name, c.dtype) for c in columns])


_FILE_ORDER = tuple(np.dtype(d) for d in ("<f8", "<f4", "<i2", "|u1"))


def file_columns(columns: Sequence[ColumnSpec]) -> tuple[ColumnSpec, ...]:
    """``columns`` in file order: grouped by dtype (float64, float32, int16, uint8), stable within.

    Raises
    ------
    ValueError
        For a dtype outside those four.
    """
    for column in columns:
        if np.dtype(column.dtype) not in _FILE_ORDER:
            raise ValueError(f"state log column {column.name}: dtype {column.dtype} is not f8, f4, i2 or u1")
    return tuple(c for dtype in _FILE_ORDER for c in columns if np.dtype(c.dtype) == dtype)


class StateLogWriter:
    """Stages rows of floats and writes them as framed blocks to a segmented state log.

    Parameters
    ----------
    directory : Path
        The run folder; segments are ``state-NNN.statelog``.
    columns : sequence of ColumnSpec
        The schema; every row has one value per column, in this order (integer columns
        must get finite values). The file stores them grouped by dtype (``file_columns``).
    meta : dict
        Run metadata kept in every segment's header.
    block_rows : int
        Rows per block (50: 2.5 s at the default lockstep frame's 20 Hz, 1 s at 50 Hz): the most
        a crash can lose.
    max_segment_bytes, max_total_bytes : int
        Rotation and size bound (``SegmentedFile``).
    """

    def __init__(self, directory: Path, columns: Sequence[ColumnSpec], meta: dict[str, Any], block_rows: int = 50,
                 max_segment_bytes: int = 64 * 1024 * 1024, max_total_bytes: int = 1024 * 1024 * 1024) -> None:
        if block_rows < 1:
            raise ValueError(f"block_rows must be >= 1, got {block_rows}")
        stored = file_columns(columns)
        self._files = SegmentedFile(directory, STATE_LOG_STEM, STATE_LOG_SUFFIX, encode_header(stored, meta),
                                    max_segment_bytes, max_total_bytes)
        self._width = len(columns)
        self._itemsize = row_dtype(stored).itemsize
        # One gather and one copy per dtype turn a block of float64 rows into packed rows.
        position = {c.name: index for index, c in enumerate(columns)}
        self._groups = [
            (dtype, np.array([position[c.name] for c in stored if np.dtype(c.dtype) == dtype], dtype=np.intp))
            for dtype in _FILE_ORDER if any(np.dtype(c.dtype) == dtype for c in stored)
        ]
        self._block_rows = block_rows
        self._row_struct = struct.Struct(f"<{self._width}d")
        self._staged = bytearray()
        self._rows = 0
        self.rows_written = 0

    @property
    def path(self) -> Path:
        """The segment being written."""
        return self._files.path

    def append(self, row: Sequence[float]) -> None:
        """Stage one row (``len(columns)`` numbers); a full block is written at once."""
        try:
            self._staged += self._row_struct.pack(*row)
        except struct.error:
            raise ValueError(f"state log row of {len(row)} values does not fit the schema's {self._width} numbers: "
                             f"{row!r:.200}") from None
        self._rows += 1
        if self._rows >= self._block_rows:
            self.flush()

    def flush(self) -> None:
        """Write the staged rows as one block."""
        rows = self._rows
        if not rows:
            return
        staged = np.frombuffer(bytes(self._staged), dtype=np.float64).reshape(rows, self._width)
        packed = np.empty((rows, self._itemsize), dtype=np.uint8)
        offset = 0
        for dtype, columns in self._groups:
            part = staged[:, columns].astype(dtype, order="C")
            width = part.shape[1] * dtype.itemsize
            packed[:, offset:offset + width] = part.view(np.uint8).reshape(rows, width)
            offset += width
        payload = packed.tobytes()
        self._files.write(_BLOCK_HEADER.pack(BLOCK_MAGIC, rows, zlib.crc32(payload)) + payload)
        self.rows_written += rows
        self._staged.clear()
        self._rows = 0

    def close(self) -> None:
        """Write the staged rows and close the file."""
        self.flush()
        self._files.close()


@dataclass(frozen=True)
class StateLog:
    """A state log read back: the rows as a structured array, the schema, and any problems."""

    rows: np.ndarray
    columns: tuple[ColumnSpec, ...]
    meta: dict[str, Any] = field(default_factory=dict)
    problems: tuple[str, ...] = ()

    def has(self, name: str) -> bool:
        """True when the log has column ``name``."""
        return name in (self.rows.dtype.names or ())

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` as float64 (NaN where a value was absent)."""
        return self.rows[name].astype(np.float64)

    def unit(self, name: str) -> str:
        """The unit of column ``name``."""
        for column in self.columns:
            if column.name == name:
                return column.unit
        raise KeyError(f"state log has no column {name!r}")


def read_header(data: bytes, name: str) -> tuple[dict[str, Any], int]:
    """(schema, offset of the first block) of a segment; StateLogError when it is not one."""
    if not data.startswith(MAGIC):
        raise StateLogError(f"{name}: not a mavboat state log (no {MAGIC[:-1].decode()} header)")
    start = len(MAGIC) + _LENGTH.size
    if len(data) < start:
        raise StateLogError(f"{name}: header truncated")
    (length,) = _LENGTH.unpack_from(data, len(MAGIC))
    if len(data) < start + length:
        raise StateLogError(f"{name}: header truncated ({len(data) - start} of {length} schema bytes)")
    try:
        schema = json.loads(data[start:start + length])
        columns = schema["columns"]
    except (ValueError, KeyError, TypeError) as exc:
        raise StateLogError(f"{name}: unreadable schema ({exc})") from None
    if schema.get("format") != "mavboat-statelog" or not isinstance(columns, list):
        raise StateLogError(f"{name}: schema is not a mavboat state log's")
    return schema, start + length


def read_state_log(paths: Path | Sequence[Path]) -> StateLog:
    """Read one segment or several in order; a broken block ends a segment with a warning.

    Raises
    ------
    StateLogError
        When a file is not a state log, or segments do not share one schema.
    """
    paths = [paths] if isinstance(paths, Path) else list(paths)
    if not paths:
        raise StateLogError("no state log segments given")
    problems: list[str] = []
    parts: list[np.ndarray] = []
    first_schema: dict[str, Any] | None = None
    dtype: np.dtype | None = None
    for path in paths:
        data = path.read_bytes()
        schema, offset = read_header(data, path.name)
        segment_dtype = np.dtype([(c["name"], c["dtype"]) for c in schema["columns"]])
        if first_schema is None:
            first_schema, dtype = schema, segment_dtype
        elif segment_dtype != dtype:
            raise StateLogError(f"{path.name}: its columns differ from those of {paths[0].name}")
        parts.extend(_read_blocks(data, offset, segment_dtype, path.name, problems))
    columns = tuple(ColumnSpec(c["name"], c["dtype"], c.get("unit", ""), c.get("description", ""))
                    for c in first_schema["columns"])
    rows = np.concatenate(parts) if parts else np.empty(0, dtype=dtype)
    return StateLog(rows=rows, columns=columns, meta=first_schema.get("meta", {}), problems=tuple(problems))


def _read_blocks(data: bytes, offset: int, dtype: np.dtype, name: str, problems: list[str]) -> list[np.ndarray]:
    blocks = []
    rows_read = 0
    size = len(data)
    while offset < size:
        problem = None
        if offset + _BLOCK_HEADER.size > size:
            problem = "truncated block header"
        else:
            magic, rows, crc = _BLOCK_HEADER.unpack_from(data, offset)
            end = offset + _BLOCK_HEADER.size + rows * dtype.itemsize
            if magic != BLOCK_MAGIC:
                problem = "no block marker (damaged or zero-filled)"
            elif end > size:
                problem = f"truncated block ({size - offset - _BLOCK_HEADER.size} of {rows * dtype.itemsize} bytes)"
            elif zlib.crc32(data[offset + _BLOCK_HEADER.size:end]) != crc:
                problem = "block fails its CRC"
        if problem is not None:
            text = f"{name}: {problem} at byte {offset}; read {rows_read} rows up to there"
            logger.warning("%s", text)
            problems.append(text)
            break
        blocks.append(np.frombuffer(data, dtype=dtype, count=rows, offset=offset + _BLOCK_HEADER.size))
        rows_read += rows
        offset = end
    return blocks
