"""QGC WPL 110, the plain-text mission format of QGroundControl, MAVProxy and Mission Planner.

Format (https://mavlink.io/en/file_formats/): a first line ``QGC WPL 110``, then one line per
item with 12 tab-separated fields::

    INDEX CURRENT FRAME COMMAND PARAM1 PARAM2 PARAM3 PARAM4 LAT/X LON/Y ALT/Z AUTOCONTINUE

Row 0 of a MISSION is home. The reader also takes what other tools write: fields separated
by any whitespace (as pymavlink's ``mavwp`` reads them), CRLF line ends, ``#`` comment
lines, blank lines, and Mission Planner's home row with command 0. A file whose commands
are all fence (or all rally) commands is a FENCE (or RALLY) list, as MAVProxy saves them.
Latitude/longitude are written with exactly 7 decimals (degrees x 1e7, the MAVLink
resolution) and read exactly, so nothing drifts through a round trip.
"""

import os
from dataclasses import dataclass
from pathlib import Path

from mission import commands as cmd
from mission.commands import infer_mission_type
from mission.errors import MissionError, MissionFileError
from mission.frames import is_global_frame
from mission.items import Mission, MissionItem, MissionSet, MissionType, degrees_to_e7
from mission.number_format import format_e7, format_float
from mission.validation import validate_mission

WPL_HEADER: str = "QGC WPL 110"
"""The first line of every QGC WPL 110 file."""

_FIELD_NAMES = (
    "INDEX",
    "CURRENT",
    "FRAME",
    "COMMAND",
    "PARAM1",
    "PARAM2",
    "PARAM3",
    "PARAM4",
    "LAT/X",
    "LON/Y",
    "ALT/Z",
    "AUTOCONTINUE",
)
_INT32_LIMIT = 2**31


@dataclass(frozen=True)
class _Row:
    """One item line as read, before its mission type is known."""

    line_number: int
    fields: tuple[str, ...]


def _fail(reason: str, source: str, line_number: int | None) -> MissionFileError:
    return MissionFileError(reason, source=source, location=f"line {line_number}" if line_number else None)


def _integer(row: _Row, index: int, source: str) -> int:
    text = row.fields[index]
    try:
        return int(text)
    except ValueError:
        raise _fail(f"{_FIELD_NAMES[index]} {text!r} is not an integer", source, row.line_number) from None


def _flag(row: _Row, index: int, source: str) -> bool:
    value = _integer(row, index, source)
    if value not in (0, 1):
        raise _fail(f"{_FIELD_NAMES[index]} {value} is not 0 or 1", source, row.line_number)
    return value == 1


def _number(row: _Row, index: int, source: str) -> float:
    text = row.fields[index]
    try:
        return float(text)
    except ValueError:
        raise _fail(f"{_FIELD_NAMES[index]} {text!r} is not a number", source, row.line_number) from None


def _coordinate(row: _Row, index: int, frame: int, source: str) -> int:
    """x or y as MISSION_ITEM_INT carries it: degrees x 1e7 in global frames, else raw."""
    text = row.fields[index]
    value = _number(row, index, source)
    if is_global_frame(frame):
        try:
            encoded = degrees_to_e7(text)
        except (ValueError, ArithmeticError):
            raise _fail(
                f"{_FIELD_NAMES[index]} {text!r} is not a finite number", source, row.line_number
            ) from None
    elif value.is_integer():
        encoded = int(value)
    else:
        raise _fail(
            f"{_FIELD_NAMES[index]} {text!r} must be a whole number in frame {frame}", source, row.line_number
        )
    if not -_INT32_LIMIT <= encoded < _INT32_LIMIT:
        raise _fail(f"{_FIELD_NAMES[index]} {text!r} does not fit MAVLink's int32", source, row.line_number)
    return encoded


def _item(row: _Row, seq: int, mission_type: MissionType, source: str) -> MissionItem:
    frame = _integer(row, 2, source)
    command = _integer(row, 3, source)
    if mission_type == MissionType.MISSION and seq == 0 and command == 0:
        command = cmd.NAV_WAYPOINT  # Mission Planner writes its home row with command 0.
    return MissionItem(
        seq=seq,
        frame=frame,
        command=command,
        current=_flag(row, 1, source),
        autocontinue=_flag(row, 11, source),
        param1=_number(row, 4, source),
        param2=_number(row, 5, source),
        param3=_number(row, 6, source),
        param4=_number(row, 7, source),
        x=_coordinate(row, 8, frame, source),
        y=_coordinate(row, 9, frame, source),
        z=_number(row, 10, source),
        mission_type=mission_type,
    )


def _rows(text: str, source: str) -> list[_Row]:
    lines = text.removeprefix("\ufeff").splitlines()
    header_index = next((index for index, line in enumerate(lines) if line.strip()), None)
    if header_index is None:
        raise _fail(f"empty file; expected {WPL_HEADER!r}", source, None)
    header = lines[header_index].strip()
    if header != WPL_HEADER:
        reason = (
            f"unsupported format version {header!r}; only {WPL_HEADER!r} is read"
            if header.startswith("QGC WPL")
            else f"first line {header[:40]!r} is not {WPL_HEADER!r}"
        )
        raise _fail(reason, source, header_index + 1)
    rows: list[_Row] = []
    for index in range(header_index + 1, len(lines)):
        line = lines[index].strip()
        if not line or line.startswith("#"):
            continue
        row = _Row(index + 1, tuple(line.split()))
        if len(row.fields) != len(_FIELD_NAMES):
            raise _fail(
                f"{len(row.fields)} fields, expected {len(_FIELD_NAMES)} ({' '.join(_FIELD_NAMES)})",
                source,
                row.line_number,
            )
        if _integer(row, 0, source) != len(rows):
            raise _fail(f"INDEX {row.fields[0]} out of order, expected {len(rows)}", source, row.line_number)
        rows.append(row)
    return rows


def parse_wpl(
    text: str, source: str = "<text>", mission_type: MissionType | None = None, validate: bool = True
) -> MissionSet:
    """Read QGC WPL 110 text into a ``MissionSet`` holding the one list it carries.

    Parameters
    ----------
    text : str
        The file's content.
    source : str
        Name used in error messages (the file path).
    mission_type : MissionType | None
        The list the file holds; None infers it from the commands (all fence commands:
        FENCE; all rally points: RALLY; otherwise MISSION).
    validate : bool
        Also run ``validate_mission`` and report its refusal against the line at fault.

    Raises
    ------
    MissionFileError
        Naming the line: bad header, wrong field count, a field that is not a number, an
        index out of order, or (with ``validate``) a refused item.
    """
    rows = _rows(text, source)
    if mission_type is None:
        mission_type = infer_mission_type({_integer(row, 3, source) for row in rows})
    mission = Mission(
        tuple(_item(row, seq, mission_type, source) for seq, row in enumerate(rows)), mission_type
    )
    if validate:
        try:
            validate_mission(mission)
        except MissionError as error:
            line_number = (
                rows[error.seq].line_number if error.seq is not None and error.seq < len(rows) else None
            )
            raise _fail(error.detail, source, line_number) from error
    return MissionSet.of(mission)


def read_wpl(
    path_or_text: str | os.PathLike[str], mission_type: MissionType | None = None, validate: bool = True
) -> MissionSet:
    """Read a QGC WPL 110 file, or text that starts with its header (see ``parse_wpl``).

    A ``str`` beginning with ``QGC WPL`` (after whitespace) is taken as the content; any
    other ``str`` or path-like is a file path.

    Raises
    ------
    MissionFileError
        As ``parse_wpl``, or when the file cannot be read.
    """
    if isinstance(path_or_text, str) and path_or_text.lstrip("\ufeff \t\r\n").startswith("QGC WPL"):
        return parse_wpl(path_or_text, "<text>", mission_type, validate)
    path = Path(path_or_text)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise MissionFileError(f"cannot read: {error}", source=str(path)) from error
    return parse_wpl(text, str(path), mission_type, validate)


def _coordinate_text(item: MissionItem, value: int) -> str:
    return format_e7(value) if item.is_global else str(value)


def write_wpl(mission: Mission) -> str:
    """QGC WPL 110 text for one list (any mission type), one tab-separated line per item."""
    lines = [WPL_HEADER]
    for item in mission.items:
        fields = (
            str(item.seq),
            "1" if item.current else "0",
            str(item.frame),
            str(item.command),
            *(format_float(value) for value in item.params),
            _coordinate_text(item, item.x),
            _coordinate_text(item, item.y),
            format_float(item.z),
            "1" if item.autocontinue else "0",
        )
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"
