"""The generated parameter reference, docs/parameters.md."""

from pathlib import Path

from mavboat.cli import main
from mavboat.param_docs import COMMAND, OTHER, parameter_reference, section_of
from mavboat.parameters import declared_params
from mavboat.params import ParamRegistry, ParamSpec, ParamType

REFERENCE = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"


def test_docs_parameters_md_is_what_the_registry_gives():
    written = REFERENCE.read_text(encoding="utf-8") if REFERENCE.is_file() else ""
    assert written == parameter_reference(declared_params()), f"docs/parameters.md is stale: run `{COMMAND}`"


def test_every_declared_parameter_has_exactly_one_row():
    registry = declared_params()
    text = parameter_reference(registry)
    for name in registry.names():
        assert text.count(f"| `{name}` |") == 1, name


def test_a_row_holds_units_range_default_and_description():
    text = parameter_reference(declared_params())
    assert "| `WP_RADIUS` | m | 0.1 .. 100 | 2 | Waypoint acceptance radius when an item gives none |" in text
    assert "| `FS_ACTION` |  | 0 .. 2 | 1 | Link and RC failsafe action: 0 = none, 1 = RTL, 2 = HOLD |" in text


def test_sections_follow_the_longest_prefix_and_unknown_names_go_last():
    assert section_of("NAV_TYPE") == section_of("NAV_LOS_DIST") == "Navigation"
    assert section_of("SAVE_WP_HOLD") == section_of("WP_RADIUS") == "Missions and waypoints"
    assert section_of("ZZ_NEW") == OTHER
    registry = ParamRegistry([
        ParamSpec("ZZ_NEW", ParamType.INT8, 0, 0, 1, "", "a parameter of no known group"),
        ParamSpec("FENCE_X", ParamType.REAL32, 0.5, -1.25, 1e6, "m", "fence thing"),
        ParamSpec("WP_X", ParamType.INT16, 3, 0, 10, "", "waypoint thing"),
    ])
    text = parameter_reference(registry)
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings == ["## Missions and waypoints", "## Geofence", f"## {OTHER}"]
    assert "| `FENCE_X` | m | -1.25 .. 1000000 | 0.5 | fence thing |" in text


def test_table_breaking_characters_are_escaped_and_a_reboot_is_said():
    registry = ParamRegistry([
        ParamSpec("SEED_Q", ParamType.REAL32, 0, 0, 1, "unit*h/km", "a | b", reboot_required=True),
    ])
    row = next(line for line in parameter_reference(registry).splitlines() if "SEED_Q" in line)
    assert row == "| `SEED_Q` | unit\\*h/km | 0 .. 1 | 0 | a \\| b (takes effect after a reboot) |"


def test_params_doc_writes_the_reference_to_a_file_or_stdout(tmp_path, capsys):
    target = tmp_path / "parameters.md"
    assert main(["params", "doc", str(target)]) == 0
    assert target.read_text(encoding="utf-8") == parameter_reference(declared_params())
    capsys.readouterr()
    assert main(["params", "doc"]) == 0
    assert capsys.readouterr().out == target.read_text(encoding="utf-8")
