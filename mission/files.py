"""Load a mission file of either supported format, chosen by its content or its extension."""

import os
from pathlib import Path

from mission.errors import MissionFileError
from mission.items import MissionSet
from mission.plan import parse_plan
from mission.wpl import WPL_HEADER, parse_wpl

PLAN_SUFFIXES: frozenset[str] = frozenset({".plan"})
"""Extensions read as QGroundControl ``.plan`` when the content does not tell."""
WPL_SUFFIXES: frozenset[str] = frozenset({".waypoints", ".txt", ".mission"})
"""Extensions read as QGC WPL 110 when the content does not tell."""


def load_mission_file(path: str | os.PathLike[str], validate: bool = True) -> MissionSet:
    """Read a QGC WPL 110 or ``.plan`` file into a ``MissionSet``.

    The content decides (a JSON object is a plan, a ``QGC WPL`` header is WPL); otherwise
    the extension does (``.plan``; ``.waypoints``, ``.txt``, ``.mission``).

    Raises
    ------
    MissionFileError
        When the file cannot be read, its format cannot be told, or its reader refuses it.
    """
    file_path = Path(path)
    try:
        text = file_path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise MissionFileError(f"cannot read: {error}", source=str(file_path)) from error
    start = text.lstrip()
    suffix = file_path.suffix.lower()
    if start.startswith("{") or (not start.startswith("QGC WPL") and suffix in PLAN_SUFFIXES):
        return parse_plan(text, str(file_path), validate)
    if start.startswith("QGC WPL") or suffix in WPL_SUFFIXES:
        return parse_wpl(text, str(file_path), validate=validate)
    raise MissionFileError(
        f"unknown mission format (expected a {WPL_HEADER!r} header or a .plan JSON object)",
        source=str(file_path),
    )
