"""The seed thesis's test mission on Lake Vicchio (Italy), shipped in ``mission/examples``.

Points from the thesis: Home 43.936445, 11.465400; A 43.936445, 11.465644; B 43.936275,
11.465941; C 43.936105, 11.465644; D 43.936275, 11.465347 (a diamond of about 30 m sides).
As the seed ran it: A -> B -> C -> D five times, then Home. mavboat's choices for what the
thesis left to the operator: a 5 s hold at each point and a 2 m acceptance radius.

Regenerate the shipped files with ``python -m mission.lake_vicchio [DIRECTORY]``.
"""

import logging
import sys
from pathlib import Path

from mission.builders import cycle_mission
from mission.geodesy import GeoPoint
from mission.items import Mission, MissionSet, MissionType
from mission.plan import write_plan
from mission.store import atomic_write_bytes
from mission.wpl import write_wpl

logger = logging.getLogger(__name__)

HOME: GeoPoint = GeoPoint(43.936445, 11.465400)
POINT_A: GeoPoint = GeoPoint(43.936445, 11.465644)
POINT_B: GeoPoint = GeoPoint(43.936275, 11.465941)
POINT_C: GeoPoint = GeoPoint(43.936105, 11.465644)
POINT_D: GeoPoint = GeoPoint(43.936275, 11.465347)
CYCLES: int = 5
HOLD_TIME_S: float = 5.0
ACCEPTANCE_RADIUS_M: float = 2.0

EXAMPLES_DIRECTORY: Path = Path(__file__).with_name("examples")
WPL_FILE_NAME: str = "lake_vicchio.waypoints"
PLAN_FILE_NAME: str = "lake_vicchio.plan"


def lake_vicchio_mission() -> Mission:
    """0 home, 1-4 A-D (hold 5 s, radius 2 m), 5 DO_JUMP(1, repeat 4), 6 NAV_RETURN_TO_LAUNCH."""
    return cycle_mission(HOME, (POINT_A, POINT_B, POINT_C, POINT_D), CYCLES, HOLD_TIME_S, ACCEPTANCE_RADIUS_M)


def lake_vicchio_wpl() -> str:
    """The QGC WPL 110 text of the example."""
    return write_wpl(lake_vicchio_mission())


def lake_vicchio_plan() -> str:
    """The ``.plan`` text of the example (with an empty geofence and no rally points)."""
    missions = MissionSet(
        lake_vicchio_mission(), Mission.empty(MissionType.FENCE), Mission.empty(MissionType.RALLY)
    )
    return write_plan(missions)


def write_examples(directory: Path = EXAMPLES_DIRECTORY) -> tuple[Path, Path]:
    """Write both example files into ``directory``; return their paths."""
    directory.mkdir(parents=True, exist_ok=True)
    wpl_path = directory / WPL_FILE_NAME
    plan_path = directory / PLAN_FILE_NAME
    atomic_write_bytes(wpl_path, lake_vicchio_wpl().encode("utf-8"))
    atomic_write_bytes(plan_path, lake_vicchio_plan().encode("utf-8"))
    return wpl_path, plan_path


def main(argv: list[str]) -> int:
    """Command line: write the examples into ``argv[0]`` (default: ``mission/examples``)."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    directory = Path(argv[0]) if argv else EXAMPLES_DIRECTORY
    for path in write_examples(directory):
        logger.info("wrote %s", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
