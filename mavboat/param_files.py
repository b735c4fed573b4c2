"""``mavboat params``: show, load and save the persisted parameter set, offline.

Works on ``--state-dir`` while the boat is not running (a running boat takes parameter
changes from its ground station: MAVProxy ``param load``, QGC "Load from file").
Unknown names and refused values in a file are reported and the command exits 1; the
accepted values are saved atomically all the same.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mavboat.params import ParamStore, ensure_dir, format_parm, format_qgc, parse_param_text
from mavboat.parameters import declared_params
from mission.store import atomic_write_bytes


def _load_registry(state_dir: Path):
    registry = declared_params()
    store = ParamStore(ensure_dir(state_dir), atomic_write_bytes)
    problems = store.load_into(registry)
    registry.store = store
    return registry, problems


def show(state_dir: Path) -> int:
    """Print every parameter: name, value, units, range, description."""
    registry, problems = _load_registry(state_dir)
    for name in registry.names():
        spec = registry.spec(name)
        value = registry[name]
        shown = f"{int(value)}" if spec.ptype.name != "REAL32" else f"{value:.6g}"
        marker = "*" if value != spec.coerce(spec.default) else " "
        print(f"{marker}{name:<16} {shown:>10} {spec.units:<8} [{spec.minimum:g}..{spec.maximum:g}]  {spec.description}")
    for problem in problems:
        print(f"warning: {problem}", file=sys.stderr)
    return 0


def load(state_dir: Path, path: Path) -> int:
    """Apply a .parm / .param / QGC file to the persisted set."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        print(f"mavboat: error: {path}: cannot read: {exc}", file=sys.stderr)
        return 2
    registry, _ = _load_registry(state_dir)
    values, problems = parse_param_text(text, str(path))
    known = {}
    for name, value in values.items():
        if name in registry:
            known[name] = value
        else:
            problems.append(f"{path}: unknown parameter {name}")
    refused = registry.set_many(known)
    problems += [f"{path}: {problem}" for problem in refused]
    print(f"{len(known) - len(refused)} parameters loaded into {registry.store.path}")
    for problem in problems:
        print(f"problem: {problem}", file=sys.stderr)
    return 1 if problems else 0


def save(state_dir: Path, path: Path, fmt: str, sysid: int) -> int:
    """Write the persisted set as a MAVProxy .parm or a QGroundControl file."""
    registry, problems = _load_registry(state_dir)
    specs = {name: registry.spec(name) for name in registry.names()}
    text = format_qgc(registry.values(), specs, sysid, 1) if fmt == "qgc" else format_parm(registry.values(), specs)
    atomic_write_bytes(path, text.encode())
    print(f"{len(specs)} parameters saved to {path}")
    for problem in problems:
        print(f"warning: {problem}", file=sys.stderr)
    return 0
