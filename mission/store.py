"""Persistence of the accepted missions: one file per mission type, replaced atomically.

A save writes a temporary file in the same directory, flushes and fsyncs it, renames it over
the old file (``os.replace`` is atomic on POSIX) and fsyncs the directory so the rename itself
survives a power cut. A kill at any moment therefore leaves the old file or the new one,
never a torn one (research: users-reliability-security.md B.2). Each file records its item
count and a SHA-256 of its content, so a foreign or damaged file is reported and moved aside
rather than half-loaded; nothing here raises for a bad file on load.
"""

import contextlib
import hashlib
import json
import logging
import math
import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path

from mission.errors import MissionError
from mission.items import Mission, MissionItem, MissionSet, MissionType
from mission.validation import validate_mission

logger = logging.getLogger(__name__)

STORE_FORMAT: str = "mavboat-mission"
"""The ``format`` tag of a store file."""
STORE_VERSION: int = 1
"""The store file layout version."""

_TEMP_PREFIX = "."
_TEMP_SUFFIX = ".tmp"
_NEW_FILE_MODE = 0o644
_FILE_NAMES = {
    MissionType.MISSION: "mission.json",
    MissionType.FENCE: "fence.json",
    MissionType.RALLY: "rally.json",
}
_ITEM_KEYS = (
    "seq",
    "frame",
    "command",
    "current",
    "autocontinue",
    "param1",
    "param2",
    "param3",
    "param4",
    "x",
    "y",
    "z",
)


def _fsync_directory(directory: Path) -> None:
    descriptor = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def _mode_for(target: Path) -> int:
    """The permission bits a replacement of ``target`` should have."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        return _NEW_FILE_MODE


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace ``path`` with ``data`` so that a crash leaves either the old or the new content.

    Steps: temporary file in the same directory, write, flush, fsync, ``os.replace``, fsync
    the directory. On an error the temporary file is removed and the old file is untouched.
    The new file keeps the old file's permissions, or gets 0644 when there was none.

    Raises
    ------
    OSError
        When the directory cannot be written.
    """
    target = Path(path)
    descriptor, temp_name = tempfile.mkstemp(
        dir=target.parent, prefix=_TEMP_PREFIX + target.name + ".", suffix=_TEMP_SUFFIX
    )
    temp_path = Path(temp_name)
    try:
        with os.fdopen(descriptor, "wb") as temp_file:
            os.fchmod(temp_file.fileno(), _mode_for(target))
            temp_file.write(data)
            temp_file.flush()
            os.fsync(temp_file.fileno())
        os.replace(temp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            temp_path.unlink()
        raise
    _fsync_directory(target.parent)


@dataclass(frozen=True)
class StoreProblem:
    """A store file that could not be loaded: where it was, why, and where it was moved."""

    path: Path
    reason: str
    moved_to: Path | None


@dataclass(frozen=True)
class StoredMissions:
    """What ``MissionStore.load_all`` found: the lists loaded (None: nothing stored) and problems."""

    missions: MissionSet
    problems: tuple[StoreProblem, ...]


class StoreFormatError(ValueError):
    """A store file is not a complete, intact mavboat mission file."""


def _number_to_json(value: float) -> float | None:
    return None if math.isnan(value) else value


def _number_from_json(value: object, name: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StoreFormatError(f"{name} is {value!r}, not a number")
    return float(value)


def _item_to_json(item: MissionItem) -> dict[str, object]:
    return {
        "seq": item.seq,
        "frame": item.frame,
        "command": item.command,
        "current": item.current,
        "autocontinue": item.autocontinue,
        "param1": _number_to_json(item.param1),
        "param2": _number_to_json(item.param2),
        "param3": _number_to_json(item.param3),
        "param4": _number_to_json(item.param4),
        "x": item.x,
        "y": item.y,
        "z": _number_to_json(item.z),
    }


def _integer(raw: dict[str, object], key: str, index: int) -> int:
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise StoreFormatError(f"items[{index}].{key} is {value!r}, not an integer")
    return value


def _flag(raw: dict[str, object], key: str, index: int) -> bool:
    value = raw[key]
    if not isinstance(value, bool):
        raise StoreFormatError(f"items[{index}].{key} is {value!r}, not true/false")
    return value


def _item_from_json(raw: object, index: int, mission_type: MissionType) -> MissionItem:
    if not isinstance(raw, dict) or set(raw) != set(_ITEM_KEYS):
        raise StoreFormatError(f"items[{index}] does not have the keys {', '.join(_ITEM_KEYS)}")
    return MissionItem(
        seq=_integer(raw, "seq", index),
        frame=_integer(raw, "frame", index),
        command=_integer(raw, "command", index),
        current=_flag(raw, "current", index),
        autocontinue=_flag(raw, "autocontinue", index),
        param1=_number_from_json(raw["param1"], f"items[{index}].param1"),
        param2=_number_from_json(raw["param2"], f"items[{index}].param2"),
        param3=_number_from_json(raw["param3"], f"items[{index}].param3"),
        param4=_number_from_json(raw["param4"], f"items[{index}].param4"),
        x=_integer(raw, "x", index),
        y=_integer(raw, "y", index),
        z=_number_from_json(raw["z"], f"items[{index}].z"),
        mission_type=mission_type,
    )


def _digest(mission_type_name: str, items: list[dict[str, object]]) -> str:
    canonical = json.dumps([mission_type_name, items], sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def encode_mission(mission: Mission) -> bytes:
    """The store file content for ``mission`` (JSON with item count and SHA-256)."""
    items = [_item_to_json(item) for item in mission.items]
    document = {
        "format": STORE_FORMAT,
        "version": STORE_VERSION,
        "mission_type": mission.mission_type.name,
        "count": len(items),
        "items": items,
        "sha256": _digest(mission.mission_type.name, items),
    }
    return (json.dumps(document, indent=1, allow_nan=False) + "\n").encode("utf-8")


def decode_mission(data: bytes, expected_type: MissionType) -> Mission:
    """The mission in a store file's content, checked whole before anything is returned.

    Raises
    ------
    StoreFormatError
        When the content is not JSON, is another format or version, holds another mission
        type, its count or checksum does not match, or an item is malformed.
    MissionError
        When the mission it holds is not valid under the current rules.
    """
    try:
        document = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise StoreFormatError(f"not a JSON document ({error})") from error
    if not isinstance(document, dict) or document.get("format") != STORE_FORMAT:
        raise StoreFormatError(f"not a {STORE_FORMAT} file")
    if document.get("version") != STORE_VERSION:
        raise StoreFormatError(f"version {document.get('version')!r}, expected {STORE_VERSION}")
    if document.get("mission_type") != expected_type.name:
        raise StoreFormatError(f"holds {document.get('mission_type')!r}, expected {expected_type.name}")
    items = document.get("items")
    if not isinstance(items, list) or document.get("count") != len(items):
        raise StoreFormatError(f"count {document.get('count')!r} does not match the items")
    try:
        digest = _digest(expected_type.name, items)
    except (TypeError, ValueError) as error:
        raise StoreFormatError(f"items cannot be checksummed ({error})") from error
    if document.get("sha256") != digest:
        raise StoreFormatError("checksum mismatch (file damaged or edited)")
    mission = Mission(
        tuple(_item_from_json(raw, index, expected_type) for index, raw in enumerate(items)), expected_type
    )
    validate_mission(mission)
    return mission


class MissionStore:
    """The accepted missions, kept in ``state_dir`` (created if missing) across restarts.

    Files: ``mission.json``, ``fence.json``, ``rally.json``. A damaged, foreign or no longer
    valid file is renamed ``<name>.corrupt<N>`` and reported by ``load_all``.
    """

    def __init__(self, state_dir: str | os.PathLike[str]) -> None:
        self._directory = Path(state_dir)
        self._directory.mkdir(parents=True, exist_ok=True)

    @property
    def directory(self) -> Path:
        """Where the files live."""
        return self._directory

    def path_for(self, mission_type: MissionType) -> Path:
        """The file that holds the list of ``mission_type``."""
        return self._directory / _FILE_NAMES[mission_type]

    def save(self, mission_type: MissionType, mission: Mission) -> None:
        """Persist ``mission`` as the accepted list of ``mission_type`` (atomically).

        Raises
        ------
        ValueError
            When ``mission`` is of another type.
        OSError
            When the directory cannot be written (the old file stays).
        """
        if mission.mission_type != mission_type:
            raise ValueError(f"cannot save a {mission.mission_type.name} list as {mission_type.name}")
        atomic_write_bytes(self.path_for(mission_type), encode_mission(mission))

    def load_all(self) -> StoredMissions:
        """Load every stored list; never raises for a bad file (it is moved aside and reported).

        Temporary files left by an interrupted save are removed first.
        """
        self._remove_stale_temporaries()
        loaded: dict[MissionType, Mission] = {}
        problems: list[StoreProblem] = []
        for mission_type in MissionType:
            path = self.path_for(mission_type)
            try:
                data = path.read_bytes()
            except FileNotFoundError:
                continue
            except OSError as error:
                problems.append(StoreProblem(path, f"cannot read: {error}", None))
                continue
            try:
                loaded[mission_type] = decode_mission(data, mission_type)
            except (StoreFormatError, MissionError) as error:
                problems.append(self._move_aside(path, str(error)))
        missions = MissionSet(
            loaded.get(MissionType.MISSION), loaded.get(MissionType.FENCE), loaded.get(MissionType.RALLY)
        )
        return StoredMissions(missions, tuple(problems))

    def _remove_stale_temporaries(self) -> None:
        for name in _FILE_NAMES.values():
            for stale in self._directory.glob(f"{_TEMP_PREFIX}{name}.*{_TEMP_SUFFIX}"):
                logger.info("removing %s left by an interrupted save", stale)
                with contextlib.suppress(FileNotFoundError):
                    stale.unlink()

    def _move_aside(self, path: Path, reason: str) -> StoreProblem:
        number = 1
        while (aside := path.with_name(f"{path.name}.corrupt{number}")).exists():
            number += 1
        try:
            os.replace(path, aside)
            _fsync_directory(path.parent)
        except OSError as error:
            logger.error("cannot move %s aside: %s", path, error)
            return StoreProblem(path, reason, None)
        logger.error("%s: %s; moved to %s", path, reason, aside)
        return StoreProblem(path, reason, aside)
