"""A home anywhere on the command line: negative coordinates in both spellings, in ``mavboat sitl``'s
parser and the simulator's, and through the launcher's command line to the simulator's start pose."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mavboat.cli import attach_negative_values, build_parser, sitl_options
from mavboat.launcher import SitlOptions, sitl_command
from sitl.__main__ import _parser as simulator_parser
from sitl.__main__ import _scenario as simulator_scenario
from sitl.__main__ import _values_attached

SYDNEY_HOME = "-33.7952,150.9983,0,0"
SPELLINGS = (["--home", SYDNEY_HOME], [f"--home={SYDNEY_HOME}"])
SOUTH_WEST_HOME = (-15.8, -69.4, 3812.0, 270.0)


@pytest.mark.parametrize("spelling", SPELLINGS, ids=("space", "equals"))
def test_mavboat_sitl_takes_a_southern_home(spelling):
    args = build_parser().parse_args(attach_negative_values(["sitl", *spelling, "--speedup", "0"]))
    assert sitl_options(args).home == (-33.7952, 150.9983, 0.0, 0.0)
    assert args.speedup == 0.0


@pytest.mark.parametrize("spelling", SPELLINGS, ids=("space", "equals"))
def test_the_simulator_starts_at_a_southern_home(spelling):
    args = simulator_parser().parse_args(_values_attached(["--connect", "udpout:127.0.0.1:5760", *spelling]))
    start = simulator_scenario(args).start
    assert (start.lat_deg, start.lon_deg, start.alt_m, start.heading_rad) == (-33.7952, 150.9983, 0.0, 0.0)


def test_a_value_like_minus_point_five_is_a_value_and_options_stay_options():
    assert attach_negative_values(["sitl", "--home", "-.5,-78.5,2800,-90", "--seed", "3"]) == \
        ["sitl", "--home=-.5,-78.5,2800,-90", "--seed", "3"]
    assert _values_attached(["--home", "-.5,-78.5,2800,-90", "--speedup", "0"]) == \
        ["--home=-.5,-78.5,2800,-90", "--speedup", "0"]
    assert attach_negative_values(["plot", "-o", "out", "run"]) == ["plot", "-o", "out", "run"]


def test_the_launcher_s_command_line_puts_the_simulator_at_the_home_it_was_given(tmp_path: Path):
    options = SitlOptions(home=SOUTH_WEST_HOME, speedup=0.0, scenario=None, outputs=(), truth=None,
                          state_dir=tmp_path, sysid=1, seed=4)
    command = sitl_command(options, 14600)
    assert command[1:3] == ["-m", "sitl"]
    args = simulator_parser().parse_args(command[3:])  # as the child reads it: no re-joining needed
    start = simulator_scenario(args).start
    assert (start.lat_deg, start.lon_deg, start.alt_m) == SOUTH_WEST_HOME[:3]
    assert start.heading_rad == pytest.approx(-math.pi / 2)
    assert args.connect == "udpout:127.0.0.1:14600" and args.seed == 4 and args.speedup == 0.0
