"""Parameters with the real clients: MAVProxy show/set/save/load, persistence over a restart,
MAVSDK's Param plugin, and the offline ``mavboat params`` command on the same state dir."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
from mavsdk.plugins.param import Param

from tests.e2e.boat import Boat, MavProxy, run_mavboat

pytestmark = pytest.mark.e2e

SPEEDUP = 2.0
WP_RADIUS_DEFAULT_M = 2.0
_NUMBER = r"-?\d+(?:\.\d+)?"


def show_value(proxy: MavProxy, name: str) -> float:
    """``param show NAME``: MAVProxy's table value."""
    proxy.send(f"param show {name}")
    return float(proxy.expect(rf"\b{name}\s+({_NUMBER})$").group(1))


def cli_value(state_dir: Path, name: str) -> float:
    """The value ``mavboat params show`` prints for ``name``."""
    result = run_mavboat(["params", "show", "--state-dir", str(state_dir)], cwd=state_dir.parent)
    assert result.returncode == 0, result.stderr
    return float(re.search(rf"^[* ]{name}\s+({_NUMBER})", result.stdout, re.MULTILINE).group(1))


def test_mavproxy_then_restart_then_mavsdk_then_offline_cli(tmp_path: Path) -> None:
    state_dir = tmp_path / "state"
    parm_file = tmp_path / "boat.parm"
    boat = Boat(tmp_path, speedup=SPEEDUP)
    proxy = MavProxy(boat.gcs_port, tmp_path)
    try:
        proxy.expect(r"Detected vehicle 1:1", timeout_s=20.0)
        count = int(proxy.expect(r"Received (\d+) parameters", timeout_s=20.0).group(1))
        assert show_value(proxy, "WP_RADIUS") == pytest.approx(WP_RADIUS_DEFAULT_M)
        proxy.send("param set WP_RADIUS 3.5")
        assert proxy.wait_param("WP_RADIUS", 3.5) == pytest.approx(3.5)

        proxy.send("param set WP_RADIUS 1000")  # above its 100 m maximum
        proxy.expect(r"WP_RADIUS.*(range|100|refus|reject)", timeout_s=5.0)  # the boat's STATUSTEXT, as printed
        proxy.expect(r"Failed to set WP_RADIUS to 1000 \(invalid returned value 3\.5", timeout_s=15.0)
        assert proxy.fetched_param("WP_RADIUS") == pytest.approx(3.5)

        proxy.send(f"param save {parm_file}")
        proxy.expect(rf"Saved {count} parameters to {parm_file}")
        text = parm_file.read_text()
        assert re.search(r"^WP_RADIUS\s+3\.5", text, re.MULTILINE), text
        parm_file.write_text(re.sub(r"^WP_RADIUS\s+\S+", "WP_RADIUS 4.25", text, flags=re.MULTILINE))
        proxy.send(f"param load {parm_file}")
        proxy.expect(rf"Loaded {count} parameters from {parm_file} \(changed 1\)")
        assert proxy.wait_param("WP_RADIUS", 4.25) == pytest.approx(4.25)
    finally:
        proxy.close()
        assert boat.stop() == 0

    boat = Boat(tmp_path, speedup=SPEEDUP)  # same --state-dir
    configuration = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    sdk = Mavsdk(configuration)
    try:
        assert sdk.add_any_connection(f"udpin://127.0.0.1:{boat.sdk_port}") == ConnectionResult.SUCCESS
        system = sdk.first_autopilot(15.0)
        assert system is not None, "MAVSDK found no autopilot"
        param = Param(system)
        assert param.get_param_float("WP_RADIUS") == pytest.approx(4.25)  # survived the restart
        param.set_param_float("WP_RADIUS", 2.75)
        assert param.get_param_float("WP_RADIUS") == pytest.approx(2.75)
        assert param.get_param_int("FS_ACTION") == 1  # RTL by default
        param.set_param_int("FS_ACTION", 2)
        assert param.get_param_int("FS_ACTION") == 2
        every = param.get_all_params()
        assert len(every.int_params) + len(every.float_params) + len(every.custom_params) == count
        assert "FS_ACTION" in {p.name for p in every.int_params}
        assert "WP_RADIUS" in {p.name for p in every.float_params}
    finally:
        sdk.destroy()
        configuration.destroy()
        assert boat.stop() == 0

    assert cli_value(state_dir, "WP_RADIUS") == pytest.approx(2.75)
    assert cli_value(state_dir, "FS_ACTION") == 2
    saved = tmp_path / "offline.parm"
    result = run_mavboat(["params", "save", str(saved), "--state-dir", str(state_dir)], cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"{count} parameters saved" in result.stdout
    edited = re.sub(r"^(WP_RADIUS)\s+\S+", r"\1 6.5", saved.read_text(), flags=re.MULTILINE)
    (tmp_path / "edited.parm").write_text(edited)
    result = run_mavboat(["params", "load", str(tmp_path / "edited.parm"), "--state-dir", str(state_dir)],
                         cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert cli_value(state_dir, "WP_RADIUS") == pytest.approx(6.5)
    (tmp_path / "bad.parm").write_text("WP_RADIUS 1000\n")
    result = run_mavboat(["params", "load", str(tmp_path / "bad.parm"), "--state-dir", str(state_dir)], cwd=tmp_path)
    assert result.returncode == 1 and "WP_RADIUS" in result.stderr
    assert cli_value(state_dir, "WP_RADIUS") == pytest.approx(6.5)
