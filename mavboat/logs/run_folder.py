"""Run folders: one per run, named by its UTC start time, so the newest sorts last.

``<root>/2025-06-01_14-03-22Z/`` holds ``telemetry-001.tlog``, ``state-001.statelog`` (and
further segments if a log rotated), ``run.json`` (what was run, when, with which
options) and, for a SITL run, ``simulator.tlog``: the simulator's HIL traffic and ground
truth (``sitl.tlog``). The root is ``--log-dir``, or ``<state-dir>/logs`` by default. Two runs started
in the same second get ``..._2``, ``..._3`` suffixes.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from mavboat.logs.segments import segment_paths
from mavboat.logs.state_log import MAGIC, STATE_LOG_STEM, STATE_LOG_SUFFIX
from mavboat.logs.tlog import TLOG_STEM, TLOG_SUFFIX

RUN_META_NAME = "run.json"
SIMULATOR_LOG_NAME = "simulator.tlog"
"""The simulator's own log in a SITL run's folder."""
_STAMP_FORMAT = "%Y-%m-%d_%H-%M-%SZ"
_RUN_NAME = re.compile(r"^(\d{4}-\d{2}-\d{2}_\d{2}-\d{2}-\d{2}Z)(?:_(\d+))?$")


class LogNotFoundError(FileNotFoundError):
    """A path that holds no log mavboat can read; the message says what was looked for."""


def run_folder_name(started: datetime) -> str:
    """The folder name of a run started at ``started`` (converted to UTC)."""
    return started.astimezone(timezone.utc).strftime(_STAMP_FORMAT)


def create_run_folder(root: Path, started: datetime, meta: dict[str, Any]) -> Path:
    """Make ``root/<UTC start>`` (suffixed if taken) with ``run.json``; return it."""
    root.mkdir(parents=True, exist_ok=True)
    base = run_folder_name(started)
    for attempt in range(1, 1000):
        folder = root / (base if attempt == 1 else f"{base}_{attempt}")
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        text = json.dumps(meta, indent=2, sort_keys=True) + "\n"
        temporary = folder / (RUN_META_NAME + ".tmp")
        temporary.write_text(text)
        os.replace(temporary, folder / RUN_META_NAME)
        return folder
    raise FileExistsError(f"{root}: 999 runs already started at {base}")


def _run_sort_key(path: Path) -> tuple[str, int]:
    match = _RUN_NAME.match(path.name)
    return (match.group(1), int(match.group(2) or 1)) if match else ("", 0)


def run_folders(root: Path) -> list[Path]:
    """The run folders under ``root``, oldest first."""
    if not root.is_dir():
        return []
    return sorted((p for p in root.iterdir() if p.is_dir() and _RUN_NAME.match(p.name)), key=_run_sort_key)


def latest_run_folder(root: Path) -> Path | None:
    """The newest run folder under ``root`` (None when there is none)."""
    folders = run_folders(root)
    return folders[-1] if folders else None


@dataclass(frozen=True)
class RunFiles:
    """The log files of one run, each log as its segments in order."""

    folder: Path
    tlogs: tuple[Path, ...]
    state_logs: tuple[Path, ...]
    simulator_logs: tuple[Path, ...] = ()
    """The simulator's log (HIL traffic and truth) when the run was in SITL."""

    @property
    def name(self) -> str:
        """A short name for titles: the run folder's, or the file's stem."""
        return self.folder.name


def find_run_files(path: Path) -> RunFiles:
    """The logs that ``path`` names: a ``.tlog``, a ``.statelog``, a run folder, or a folder of runs
    (its newest run; ``<state-dir>`` itself leads to ``<state-dir>/logs``).

    Raises
    ------
    LogNotFoundError
        When there is nothing readable there.
    """
    if path.is_file():
        if path.name == SIMULATOR_LOG_NAME:
            return find_run_files(path.parent)
        simulator = _simulator_logs(path.parent)
        if path.suffix == STATE_LOG_SUFFIX or _starts_with(path, MAGIC):
            return RunFiles(path.parent, (), (path,), simulator)
        return RunFiles(path.parent, (path,), (), simulator)
    if not path.is_dir():
        raise LogNotFoundError(f"{path}: no such file or folder")
    for folder in (path, latest_run_folder(path), latest_run_folder(path / "logs")):
        if folder is None:
            continue
        tlogs = tuple(segment_paths(folder, TLOG_STEM, TLOG_SUFFIX)) or tuple(
            p for p in sorted(folder.glob("*.tlog")) if p.name != SIMULATOR_LOG_NAME)
        states = tuple(segment_paths(folder, STATE_LOG_STEM, STATE_LOG_SUFFIX))
        if tlogs or states:
            return RunFiles(folder, tlogs, states, _simulator_logs(folder))
    raise LogNotFoundError(f"{path}: no .tlog or .statelog here, nor a run folder with one")


def _simulator_logs(folder: Path) -> tuple[Path, ...]:
    path = folder / SIMULATOR_LOG_NAME
    return (path,) if path.is_file() else ()


def _starts_with(path: Path, magic: bytes) -> bool:
    with open(path, "rb") as handle:
        return handle.read(len(magic)) == magic
