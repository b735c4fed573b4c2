"""SIGKILL at random moments while parameters and missions are being saved: nothing torn, nothing lost.

The child process saves, in a loop, one of two complete parameter sets (through the
registry, as PARAM_SET does) and one of two missions (through the store, as an accepted
upload does); the parent kills it at a random moment and loads what is on disk, which must
be exactly one of the two sets and one of the two missions. The default run kills 60 times;
MAVBOAT_KILL_ROUNDS=200 runs the issue's 200 (marked slow).
"""

import os
import random
import signal
import time

import pytest

from mission.files import load_mission_file
from mission.items import MissionType
from mission.store import MissionStore, atomic_write_bytes
from mavboat.params import ParamStore
from mavboat.parameters import declared_params
from tests.mavboat.test_mission_sail import EXAMPLE

SETS = (
    {"WP_RADIUS": 2.5, "WP_SPEED": 1.2, "FS_ACTION": 1, "LOIT_RADIUS": 3.0, "SEED_STR_P": 2.0},
    {"WP_RADIUS": 4.0, "WP_SPEED": 0.8, "FS_ACTION": 2, "LOIT_RADIUS": 1.5, "SEED_STR_P": 3.5},
)


def missions():
    base = load_mission_file(EXAMPLE).mission
    from dataclasses import replace

    items = list(base.items)
    items[1] = replace(items[1], param1=9.0)
    return base, type(base)(tuple(items), MissionType.MISSION)


def saver(state_dir, ready_fd):
    registry = declared_params()
    registry.store = ParamStore(state_dir, atomic_write_bytes)
    store = MissionStore(state_dir)
    mission_pair = missions()
    turn = 0
    while True:
        turn = 1 - turn
        problems = registry.set_many(SETS[turn])
        assert not problems
        store.save(MissionType.MISSION, mission_pair[turn])
        os.write(ready_fd, b"s")  # one whole turn saved


def kill_rounds(state_dir, rounds: int, seed: int) -> dict[str, int]:
    generator = random.Random(seed)
    seen = {"params_a": 0, "params_b": 0, "mission_a": 0, "mission_b": 0}
    pair = missions()
    for _ in range(rounds):
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:
            try:
                os.close(read_fd)
                saver(state_dir, write_fd)
            finally:
                os._exit(0)
        os.close(write_fd)
        # Kill after a random number of whole turns (so either set may be the last complete one,
        # however slow the disk), at a random moment of the turn after.
        for _ in range(generator.randint(1, 4)):
            assert os.read(read_fd, 1) == b"s"
        time.sleep(generator.uniform(0.0, 0.01))
        os.kill(pid, signal.SIGKILL)
        os.close(read_fd)
        os.waitpid(pid, 0)
        registry = declared_params()
        problems = ParamStore(state_dir, atomic_write_bytes).load_into(registry)
        assert problems == []
        values = {name: registry[name] for name in SETS[0]}
        matches = [i for i, expected in enumerate(SETS) if all(abs(values[n] - v) < 1e-6 for n, v in expected.items())]
        assert len(matches) == 1, values  # exactly one complete set: never a mix, never a default
        seen["params_a" if matches[0] == 0 else "params_b"] += 1
        stored = MissionStore(state_dir).load_all()
        assert stored.problems == ()
        assert stored.missions.mission in pair
        seen["mission_a" if stored.missions.mission == pair[0] else "mission_b"] += 1
    return seen


def prepare(state_dir):
    registry = declared_params()
    registry.store = ParamStore(state_dir, atomic_write_bytes)
    registry.set_many(SETS[1])
    MissionStore(state_dir).save(MissionType.MISSION, missions()[1])


def test_random_kills_leave_old_or_new_parameters_and_mission(tmp_path):
    prepare(tmp_path)
    seen = kill_rounds(tmp_path, 60, seed=7)
    assert sum(seen.values()) == 120
    assert seen["params_a"] and seen["params_b"]  # the kills landed at different points of the loop


@pytest.mark.slow
def test_two_hundred_kills(tmp_path):
    rounds = int(os.environ.get("MAVBOAT_KILL_ROUNDS", "200"))
    prepare(tmp_path)
    seen = kill_rounds(tmp_path, rounds, seed=11)
    print(f"\n{rounds} SIGKILLs: parameters {seen['params_a']} old / {seen['params_b']} new, "
          f"missions {seen['mission_a']} / {seen['mission_b']}, 0 torn or lost")
