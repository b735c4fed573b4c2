"""Mission persistence: atomic replacement, crashes and kills mid-save, damaged files."""

import json
import math
import os
import random
import signal
import stat
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from mission import store as store_module
from mission.builders import do_jump_item, home_item, rally_item, waypoint_item
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionType
from mission.lake_vicchio import HOME, lake_vicchio_mission
from mission.store import MissionStore, atomic_write_bytes, encode_mission

KILL_ROUNDS = 50


def big_mission(hold_time_s: float, count: int = 600) -> Mission:
    points = [
        waypoint_item(GeoPoint(43.93 + k * 1e-6, 11.46 - k * 1e-6), hold_time_s=hold_time_s)
        for k in range(count)
    ]
    return Mission.numbered([home_item(HOME), *points])


def temporaries(directory: Path) -> list[Path]:
    return sorted(path for path in directory.iterdir() if path.name.endswith(".tmp"))


def test_each_list_round_trips_with_nan_parameters(tmp_path: Path) -> None:
    store = MissionStore(tmp_path / "state")
    mission = Mission.numbered(
        [home_item(HOME), waypoint_item(HOME, acceptance_radius_m=math.nan), do_jump_item(1, 2)]
    )
    rally = Mission.numbered([rally_item(HOME, 3.0)], MissionType.RALLY)
    store.save(MissionType.MISSION, mission)
    store.save(MissionType.RALLY, rally)
    loaded = MissionStore(tmp_path / "state").load_all()
    assert loaded.problems == ()
    assert loaded.missions.mission == mission
    assert loaded.missions.rally == rally
    assert loaded.missions.fence is None


def test_an_empty_list_is_stored_as_empty_not_missing(tmp_path: Path) -> None:
    store = MissionStore(tmp_path)
    store.save(MissionType.FENCE, Mission.empty(MissionType.FENCE))
    assert store.load_all().missions.fence == Mission.empty(MissionType.FENCE)


def test_saving_a_list_under_another_type_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cannot save a MISSION list as FENCE"):
        MissionStore(tmp_path).save(MissionType.FENCE, lake_vicchio_mission())


def test_atomic_write_keeps_or_sets_permissions(tmp_path: Path) -> None:
    target = tmp_path / "file"
    atomic_write_bytes(target, b"one")
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    target.chmod(0o600)
    atomic_write_bytes(target, b"two")
    assert target.read_bytes() == b"two"
    assert stat.S_IMODE(target.stat().st_mode) == 0o600


def test_a_failed_rename_leaves_the_old_file_and_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    store = MissionStore(tmp_path)
    store.save(MissionType.MISSION, lake_vicchio_mission())

    def failing_replace(source: object, destination: object) -> None:
        raise OSError("disk went away")

    monkeypatch.setattr(store_module.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk went away"):
        store.save(MissionType.MISSION, big_mission(1.0))
    monkeypatch.undo()
    assert temporaries(tmp_path) == []
    assert store.load_all().missions.mission == lake_vicchio_mission()


def run_in_child(body: Callable[[int], None]) -> tuple[int, int]:
    """Fork; the child runs ``body(ready_fd)`` and never returns to pytest. (pid, read fd)."""
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            os.close(read_fd)
            body(write_fd)
        finally:
            os._exit(0)
    os.close(write_fd)
    return pid, read_fd


def kill_when_ready(pid: int, read_fd: int, delay_s: float = 0.0) -> None:
    assert os.read(read_fd, 1) == b"r"
    os.close(read_fd)
    if delay_s:
        time.sleep(delay_s)
    os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL


@pytest.mark.parametrize("stage", ["fsync", "replace"])
def test_a_crash_between_write_and_rename_leaves_the_old_file(tmp_path: Path, stage: str) -> None:
    old, new = lake_vicchio_mission(), big_mission(7.0)
    store = MissionStore(tmp_path)
    store.save(MissionType.MISSION, old)

    def child(ready_fd: int) -> None:
        real = getattr(os, stage)

        def stall(*args: object) -> None:
            if stage == "replace" or os.fstat(args[0]).st_size > 0:  # type: ignore[arg-type]
                os.write(ready_fd, b"r")
                time.sleep(60.0)
            real(*args)

        setattr(os, stage, stall)
        store.save(MissionType.MISSION, new)

    pid, read_fd = run_in_child(child)
    kill_when_ready(pid, read_fd)
    assert len(temporaries(tmp_path)) == 1  # the crash left the new data beside the old file
    loaded = MissionStore(tmp_path).load_all()
    assert loaded.problems == ()
    assert loaded.missions.mission == old
    assert temporaries(tmp_path) == []


def test_processes_killed_at_random_moments_mid_save_leave_old_or_new(tmp_path: Path) -> None:
    missions = (big_mission(1.0), big_mission(2.0, count=650))
    payloads = tuple(encode_mission(mission) for mission in missions)
    store = MissionStore(tmp_path)
    store.save(MissionType.MISSION, missions[0])
    path = store.path_for(MissionType.MISSION)
    generator = random.Random(1234)
    outcomes = {0: 0, 1: 0}
    for _ in range(KILL_ROUNDS):

        def child(ready_fd: int) -> None:
            os.write(ready_fd, b"r")
            turn = 1
            while True:
                atomic_write_bytes(path, payloads[turn])
                turn = 1 - turn

        pid, read_fd = run_in_child(child)
        kill_when_ready(pid, read_fd, generator.uniform(0.0, 0.004))
        loaded = MissionStore(tmp_path).load_all()
        assert loaded.problems == ()
        assert loaded.missions.mission in missions
        outcomes[missions.index(loaded.missions.mission)] += 1
        assert temporaries(tmp_path) == []
    assert sum(outcomes.values()) == KILL_ROUNDS


def corrupt_and_load(tmp_path: Path, damage: Callable[[Path], None]) -> tuple[object, Path]:
    store = MissionStore(tmp_path)
    store.save(MissionType.MISSION, lake_vicchio_mission())
    store.save(MissionType.RALLY, Mission.numbered([rally_item(HOME)], MissionType.RALLY))
    path = store.path_for(MissionType.MISSION)
    damage(path)
    return store.load_all(), path


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def edit_a_value(path: Path) -> None:
    document = json.loads(path.read_text())
    document["items"][1]["param1"] = 9.0
    path.write_text(json.dumps(document))


def replace_with_a_plan(path: Path) -> None:
    path.write_text('{"fileType": "Plan", "version": 1}')


def drop_an_item(path: Path) -> None:
    document = json.loads(path.read_text())
    document["items"].pop()
    path.write_text(json.dumps(document))


def store_an_invalid_mission(path: Path) -> None:
    invalid = Mission.numbered([home_item(HOME), waypoint_item(HOME), do_jump_item(9, 1)])
    path.write_bytes(encode_mission(invalid))


def store_binary_garbage(path: Path) -> None:
    path.write_bytes(b"\xff\xfe\x00garbage")


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (truncate, "not a JSON document"),
        (edit_a_value, "checksum mismatch"),
        (replace_with_a_plan, "not a mavboat-mission file"),
        (drop_an_item, "count 7 does not match"),
        (store_an_invalid_mission, "DO_JUMP to missing item 9"),
        (store_binary_garbage, "not a JSON document"),
    ],
    ids=["truncated", "edited", "foreign", "item-missing", "no-longer-valid", "binary"],
)
def test_a_damaged_file_is_moved_aside_and_reported(
    tmp_path: Path, damage: Callable[[Path], None], reason: str
) -> None:
    loaded, path = corrupt_and_load(tmp_path, damage)
    assert loaded.missions.mission is None  # never half-loaded
    assert loaded.missions.rally is not None  # the other lists still load
    (problem,) = loaded.problems
    assert problem.path == path and reason in problem.reason
    assert problem.moved_to == path.with_name("mission.json.corrupt1")
    assert problem.moved_to.exists() and not path.exists()


def test_a_second_damaged_file_gets_its_own_name(tmp_path: Path) -> None:
    corrupt_and_load(tmp_path, truncate)
    loaded, path = corrupt_and_load(tmp_path, edit_a_value)
    assert loaded.problems[0].moved_to == path.with_name("mission.json.corrupt2")
    assert path.with_name("mission.json.corrupt1").exists()


def test_an_empty_directory_loads_nothing(tmp_path: Path) -> None:
    loaded = MissionStore(tmp_path / "new" / "state").load_all()
    assert loaded.problems == ()
    assert loaded.missions.present() == ()
