"""The parameter registry: every tunable declared once, typed, ranged and persisted.

Names are at most 16 characters and follow ArduPilot Rover's where the meaning is
the same. Values are held in the units shown to users (the edges convert), typed
as the MAVLink parameter protocol types them; integers travel C-cast as floats.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import Callable, Iterable

logger = logging.getLogger(__name__)

MAX_NAME_LENGTH = 16
PARAM_FILE_NAME = "params.parm"


class ParamType(IntEnum):
    """MAV_PARAM_TYPE values used here."""

    INT8 = 2
    INT16 = 4
    INT32 = 6
    REAL32 = 9


_INT_LIMITS = {
    ParamType.INT8: (-128, 127),
    ParamType.INT16: (-32768, 32767),
    ParamType.INT32: (-(2**31), 2**31 - 1),
}


class ParamError(ValueError):
    """A refused parameter name or value; the message says why, short enough for STATUSTEXT."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: name, type, default, inclusive range, units and a one-line description."""

    name: str
    ptype: ParamType
    default: float
    minimum: float
    maximum: float
    units: str
    description: str
    reboot_required: bool = False

    def __post_init__(self) -> None:
        if not self.name or len(self.name) > MAX_NAME_LENGTH or not self.name.isascii():
            raise ValueError(f"parameter name {self.name!r} must be 1-{MAX_NAME_LENGTH} ASCII characters")
        if not self.minimum <= self.default <= self.maximum:
            raise ValueError(f"{self.name}: default {self.default} outside [{self.minimum}, {self.maximum}]")
        if self.ptype in _INT_LIMITS:
            low, high = _INT_LIMITS[self.ptype]
            if self.minimum < low or self.maximum > high:
                raise ValueError(f"{self.name}: range does not fit {self.ptype.name}")

    def coerce(self, value: float) -> float:
        """Return ``value`` as this parameter stores it, or raise ParamError."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{self.name}: not a number")
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(f"{self.name}: value must be finite")
        if self.ptype != ParamType.REAL32:
            if abs(value - round(value)) > 1e-6:
                raise ParamError(f"{self.name}: must be a whole number")
            value = float(round(value))
        if not self.minimum <= value <= self.maximum:
            raise ParamError(f"{self.name}={_format(value)} out of range {_format(self.minimum)}..{_format(self.maximum)}")
        if self.ptype == ParamType.REAL32:
            value = _as_float32(value)
        return value


def _as_float32(value: float) -> float:
    """Round to the nearest float32, so the echo matches what a ground station sent."""
    import struct

    return struct.unpack("<f", struct.pack("<f", value))[0]


def _format(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else f"{value:.7g}"


class ParamRegistry:
    """Declared parameters and their current values, with change listeners and persistence."""

    def __init__(self, specs: Iterable[ParamSpec] = ()) -> None:
        self._specs: dict[str, ParamSpec] = {}
        self._values: dict[str, float] = {}
        self._order: list[str] = []
        self._listeners: list[Callable[[str, float], None]] = []
        self._guards: dict[str, Callable[[str, float], str | None]] = {}
        self.store: "ParamStore | None" = None
        for spec in specs:
            self.declare(spec)

    def declare(self, spec: ParamSpec) -> None:
        """Add one parameter; declaring the same name twice is a programming error."""
        if spec.name in self._specs:
            raise ValueError(f"parameter {spec.name} declared twice")
        self._specs[spec.name] = spec
        self._values[spec.name] = spec.coerce(spec.default)
        self._order = sorted(self._specs)

    def declare_all(self, specs: Iterable[ParamSpec]) -> None:
        """Declare each of ``specs``."""
        for spec in specs:
            self.declare(spec)

    def __contains__(self, name: str) -> bool:
        return name in self._specs

    def __len__(self) -> int:
        return len(self._specs)

    def names(self) -> list[str]:
        """Names in index order (the order PARAM_VALUE.param_index counts)."""
        return list(self._order)

    def spec(self, name: str) -> ParamSpec:
        """The declaration of ``name``; ParamError when unknown."""
        try:
            return self._specs[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name}") from None

    def index_of(self, name: str) -> int:
        """Position of ``name`` in the list."""
        self.spec(name)
        return self._order.index(name)

    def name_at(self, index: int) -> str:
        """Name at list position ``index``; ParamError when out of range."""
        if not 0 <= index < len(self._order):
            raise ParamError(f"no parameter at index {index}")
        return self._order[index]

    def get(self, name: str) -> float:
        """Current value of ``name``; ParamError when unknown (read at the control rate: one dict lookup)."""
        try:
            return self._values[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name}") from None

    __getitem__ = get

    def values(self) -> dict[str, float]:
        """A copy of every current value."""
        return dict(self._values)

    def on_change(self, listener: Callable[[str, float], None]) -> None:
        """Call ``listener(name, value)`` after every accepted change."""
        self._listeners.append(listener)

    def guard(self, name: str, check: Callable[[str, float], str | None]) -> None:
        """Ask ``check(name, value)`` before every change of ``name``: a reason refuses the change."""
        self.spec(name)
        self._guards[name] = check

    def set(self, name: str, value: float, persist: bool = True) -> float:
        """Validate and store ``value``; return the stored value or raise ParamError (value unchanged)."""
        spec = self.spec(name)
        stored = spec.coerce(value)
        if stored == self._values[name]:
            return stored
        guard = self._guards.get(name)
        refusal = guard(name, stored) if guard is not None else None
        if refusal:
            raise ParamError(refusal)
        self._values[name] = stored
        if persist and self.store is not None:
            self.store.save(self._values, self._specs)
        for listener in self._listeners:
            listener(name, stored)
        return stored

    def set_many(self, values: dict[str, float]) -> list[str]:
        """Apply several values at once with one save; return a problem line per refused entry."""
        problems = []
        for name, value in values.items():
            try:
                self.set(name, value, persist=False)
            except ParamError as exc:
                problems.append(str(exc))
        if self.store is not None:
            self.store.save(self._values, self._specs)
        return problems


def parse_param_text(text: str, source: str) -> tuple[dict[str, float], list[str]]:
    """Read MAVProxy ``.parm`` (``NAME VALUE``), Mission Planner (``NAME,VALUE``) or QGC files.

    QGC rows are ``SYSID<TAB>COMPID<TAB>NAME<TAB>VALUE<TAB>TYPE``. Returns the values and a
    list of problems, each naming ``source`` and the line.
    """
    values: dict[str, float] = {}
    problems: list[str] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split("\t") if "\t" in line else line.replace(",", " ").split()
        fields = [f.strip() for f in fields if f.strip()]
        if len(fields) == 5 and fields[0].isdigit() and fields[1].isdigit():
            name, value_text = fields[2], fields[3]
        elif len(fields) == 2:
            name, value_text = fields
        else:
            problems.append(f"{source}:{number}: expected 'NAME VALUE', got {line!r}")
            continue
        try:
            value = float(value_text)
        except ValueError:
            problems.append(f"{source}:{number}: {name}: {value_text!r} is not a number")
            continue
        values[name] = value
    return values, problems


def format_parm(values: dict[str, float], specs: dict[str, ParamSpec] | None = None) -> str:
    """Write values as a MAVProxy/ArduPilot ``.parm`` file, one ``NAME VALUE`` per line."""
    lines = ["# mavboat parameters"]
    for name in sorted(values):
        value = values[name]
        integer = specs is not None and specs[name].ptype != ParamType.REAL32
        lines.append(f"{name} {int(value) if integer else repr(float(value))}")
    return "\n".join(lines) + "\n"


def format_qgc(values: dict[str, float], specs: dict[str, ParamSpec], sysid: int, compid: int) -> str:
    """Write values as a QGroundControl parameter file."""
    lines = [
        f"# Onboard parameters for Vehicle {sysid}",
        "#",
        "# Vehicle-Id Component-Id Name Value Type",
    ]
    for name in sorted(values):
        spec = specs[name]
        value = values[name]
        text = str(int(value)) if spec.ptype != ParamType.REAL32 else f"{value:.18g}"
        lines.append(f"{sysid}\t{compid}\t{name}\t{text}\t{int(spec.ptype)}")
    return "\n".join(lines) + "\n"


class ParamStore:
    """Persists the parameter set under the state directory, atomically."""

    def __init__(self, state_dir: Path, write: Callable[[Path, bytes], None]) -> None:
        self.path = Path(state_dir) / PARAM_FILE_NAME
        self._write = write

    def save(self, values: dict[str, float], specs: dict[str, ParamSpec]) -> None:
        """Write every value; a kill at any moment leaves the old file or the new one."""
        self._write(self.path, format_parm(values, specs).encode())

    def load_into(self, registry: ParamRegistry) -> list[str]:
        """Apply the saved values to ``registry``; return problems (unknown names, bad values)."""
        if not self.path.exists():
            return []
        try:
            text = self.path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            return [f"{self.path}: not a text file; defaults used, the file kept as {self._keep_aside()}"]
        except OSError as exc:
            return [f"{self.path}: unreadable ({exc}); defaults used"]
        values, problems = parse_param_text(text, str(self.path))
        for name, value in values.items():
            if name not in registry:
                problems.append(f"{self.path}: unknown parameter {name} ignored")
                continue
            try:
                registry.set(name, value, persist=False)
            except ParamError as exc:
                problems.append(f"{self.path}: {exc}")
        if problems:
            kept = self._keep_aside()
            logger.warning("parameter file problems: %s; the file is kept as %s", "; ".join(problems), kept)
        return problems

    def _keep_aside(self) -> Path:
        """Copy a file that did not load cleanly to ``params.parm.badN``: the next save rewrites it."""
        number = 1
        while (aside := self.path.with_name(f"{self.path.name}.bad{number}")).exists():
            number += 1
        self._write(aside, self.path.read_bytes())
        return aside


def ensure_dir(path: Path) -> Path:
    """Create ``path`` (and parents) if needed and return it."""
    os.makedirs(path, exist_ok=True)
    return path
