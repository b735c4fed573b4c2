"""The parameter registry, its files and its persistence."""

import math
import struct

import pytest

from mavboat.params import (
    ParamError, ParamRegistry, ParamSpec, ParamStore, ParamType, format_parm, format_qgc, parse_param_text,
)
from mission.store import atomic_write_bytes


def registry() -> ParamRegistry:
    return ParamRegistry([
        ParamSpec("WP_RADIUS", ParamType.REAL32, 2.0, 0.1, 100.0, "m", "arrival radius"),
        ParamSpec("FS_ACTION", ParamType.INT8, 2, 0, 2, "", "failsafe action"),
        ParamSpec("SYSID_MYGCS", ParamType.INT16, 255, 1, 255, "", "gcs id"),
    ])


def test_names_are_sorted_and_indexed():
    reg = registry()
    assert reg.names() == ["FS_ACTION", "SYSID_MYGCS", "WP_RADIUS"]
    assert reg.name_at(reg.index_of("WP_RADIUS")) == "WP_RADIUS"
    with pytest.raises(ParamError):
        reg.name_at(3)


def test_set_validates_range_type_and_finiteness_and_keeps_value_on_refusal():
    reg = registry()
    for name, bad in (("WP_RADIUS", 0.0), ("WP_RADIUS", math.nan), ("FS_ACTION", 1.5), ("FS_ACTION", 3)):
        with pytest.raises(ParamError):
            reg.set(name, bad)
    assert reg["WP_RADIUS"] == 2.0 and reg["FS_ACTION"] == 2
    with pytest.raises(ParamError, match="unknown"):
        reg.set("NOPE", 1)


def test_real32_values_are_rounded_to_float32_like_the_wire():
    reg = registry()
    stored = reg.set("WP_RADIUS", 2.3)
    assert stored == struct.unpack("<f", struct.pack("<f", 2.3))[0]


def test_listeners_hear_accepted_changes_only():
    reg = registry()
    heard = []
    reg.on_change(lambda name, value: heard.append((name, value)))
    reg.set("FS_ACTION", 1)
    with pytest.raises(ParamError):
        reg.set("FS_ACTION", 9)
    assert heard == [("FS_ACTION", 1.0)]


def test_spec_rejects_long_names_and_bad_defaults():
    with pytest.raises(ValueError):
        ParamSpec("A_NAME_TOO_LONG_17", ParamType.REAL32, 0, 0, 1, "", "x")
    with pytest.raises(ValueError):
        ParamSpec("X", ParamType.REAL32, 5, 0, 1, "", "x")


def test_parse_reads_mavproxy_mission_planner_and_qgc_rows_and_names_bad_lines():
    text = "# comment\nWP_RADIUS 3.5\nFS_ACTION,1\n1\t1\tSYSID_MYGCS\t250\t4\nBROKEN\nX abc\n"
    values, problems = parse_param_text(text, "f.parm")
    assert values == {"WP_RADIUS": 3.5, "FS_ACTION": 1.0, "SYSID_MYGCS": 250.0}
    assert problems[0].startswith("f.parm:5") and problems[1].startswith("f.parm:6")


def test_parm_and_qgc_files_round_trip():
    reg = registry()
    reg.set("WP_RADIUS", 4.25)
    specs = {n: reg.spec(n) for n in reg.names()}
    for text in (format_parm(reg.values(), specs), format_qgc(reg.values(), specs, 1, 1)):
        values, problems = parse_param_text(text, "x")
        assert problems == [] and values == reg.values()


def test_store_persists_and_reports_unknown_and_bad_values(tmp_path):
    reg = registry()
    reg.store = ParamStore(tmp_path, atomic_write_bytes)
    reg.set("WP_RADIUS", 7.0)
    again = registry()
    store = ParamStore(tmp_path, atomic_write_bytes)
    assert store.load_into(again) == [] and again["WP_RADIUS"] == 7.0
    (tmp_path / "params.parm").write_text("WP_RADIUS 9\nGONE 1\nFS_ACTION 7\n")
    third = registry()
    problems = store.load_into(third)
    assert third["WP_RADIUS"] == 9.0 and third["FS_ACTION"] == 2
    assert any("GONE" in p for p in problems) and any("FS_ACTION" in p for p in problems)
    # the file as it was is kept beside, so the next save loses nothing of it
    assert (tmp_path / "params.parm.bad1").read_text() == "WP_RADIUS 9\nGONE 1\nFS_ACTION 7\n"


def test_a_garbage_parameter_file_is_kept_aside_and_defaults_used(tmp_path):
    (tmp_path / "params.parm").write_bytes(b"\xff\xfe\x00garbage\x80")
    reg = registry()
    problems = ParamStore(tmp_path, atomic_write_bytes).load_into(reg)
    assert problems and "not a text file" in problems[0]
    assert reg["WP_RADIUS"] == 2.0
    assert (tmp_path / "params.parm.bad1").read_bytes() == b"\xff\xfe\x00garbage\x80"
