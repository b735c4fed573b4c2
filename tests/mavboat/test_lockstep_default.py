"""`mavboat sitl` asks the simulator for the frame length the simulator itself defaults to."""

from mavboat.cli import build_parser, sitl_options
from mavboat.launcher import DEFAULT_LOCKSTEP_MS, sitl_command
from sitl.hil import DEFAULT_FRAME_STEPS
from sitl.simulation import DT_S


def test_the_default_lockstep_frame_is_the_simulators():
    assert DEFAULT_LOCKSTEP_MS == round(DEFAULT_FRAME_STEPS * DT_S * 1000)
    options = sitl_options(build_parser().parse_args(["sitl"]))
    assert options.frame_steps == DEFAULT_FRAME_STEPS
    command = sitl_command(options, 14560)
    assert f"--frame-steps={DEFAULT_FRAME_STEPS}" in command
