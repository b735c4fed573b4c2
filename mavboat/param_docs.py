"""The parameter reference, ``docs/parameters.md``, written from the registry.

One table per group of parameters (grouped by name prefix, as ArduPilot groups its own),
each row the name, units, inclusive range, default and description as declared.
``mavboat params doc docs/parameters.md`` writes it; a test fails when the file is stale.
"""

from __future__ import annotations

from mavboat.params import ParamRegistry, ParamSpec, ParamType

COMMAND = "mavboat params doc docs/parameters.md"
"""The command that regenerates the reference in the repository."""

SECTIONS = (
    ("Vehicle and arming", ("SYSID_", "INITIAL_", "ARMING_")),
    ("Manual driving and RC", ("RC_",)),
    ("Estimation and sensors", ("EST_", "COMPASS_", "GPS_")),
    ("Missions and waypoints", ("WP_", "MIS_", "RTL_", "SAVE_WP_")),
    ("Navigation", ("NAV_",)),
    ("Station keeping", ("LOIT_",)),
    ("Steering and speed control", ("STR_", "SPEED_", "CRUISE_")),
    ("The thesis' baseline (NAV_TYPE 1)", ("SEED_",)),
    ("Failsafes", ("FS_",)),
    ("Battery", ("BATT_",)),
    ("Geofence", ("FENCE_",)),
)
"""Section titles in page order, each with the name prefixes it holds; the longest matching prefix wins."""

OTHER = "Other"
"""The last section: parameters whose name matches no prefix above."""

_HEADER = f"""# Parameters

Every parameter of mavboat with its units, its range (both ends included) and its default.
Names follow ArduPilot Rover's where the meaning is the same. Ground stations list, read and
set them over MAVLink; a change applies at once and is saved atomically under `--state-dir`.
Offline, with the boat stopped, `mavboat params show` lists every parameter with its saved
value, `mavboat params load FILE` applies a MAVProxy `.parm`, Mission Planner `.param` or
QGroundControl file to the saved set and `mavboat params save FILE` writes it out
(QGroundControl's format for `*.params`, else `.parm`).

This page is generated from the registry (`mavboat/parameters.py`); after changing a
parameter, regenerate it with `{COMMAND}`.
"""


def section_of(name: str) -> str:
    """The title of the section that holds parameter ``name``."""
    best, best_length = OTHER, 0
    for title, prefixes in SECTIONS:
        for prefix in prefixes:
            if name.startswith(prefix) and len(prefix) > best_length:
                best, best_length = title, len(prefix)
    return best


def parameter_reference(registry: ParamRegistry) -> str:
    """The whole reference page for every parameter in ``registry``, as markdown text."""
    grouped: dict[str, list[ParamSpec]] = {}
    for name in registry.names():
        grouped.setdefault(section_of(name), []).append(registry.spec(name))
    parts = [_HEADER]
    for title in [t for t, _ in SECTIONS] + [OTHER]:
        if title in grouped:
            parts.append(_table(title, grouped[title]))
    return "\n".join(parts)


def _table(title: str, specs: list[ParamSpec]) -> str:
    rows = [f"## {title}", "", "| Name | Units | Range | Default | Description |", "| --- | --- | --- | --- | --- |"]
    for spec in specs:
        description = spec.description + (" (takes effect after a reboot)" if spec.reboot_required else "")
        cells = (f"`{spec.name}`", _cell(spec.units), f"{_number(spec, spec.minimum)} .. {_number(spec, spec.maximum)}",
                 _number(spec, spec.default), _cell(description))
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"


def _number(spec: ParamSpec, value: float) -> str:
    if spec.ptype != ParamType.REAL32 or float(value).is_integer():
        return str(int(value))
    return f"{value:.7g}"


def _cell(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")
