"""Navigation commands: DO_CHANGE_SPEED and the like change the run, not the saved parameters."""

from mission.files import load_mission_file
from mavboat.closed_loop import ClosedLoop
from mavboat.modes import ModeNumber
from tests.mavboat.test_mission_sail import EXAMPLE


def test_change_speed_in_auto_changes_the_leg_and_not_the_saved_parameters(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        loop.vehicle.mission_service.replace(load_mission_file(EXAMPLE).mission)
        loop.wait_ready()
        loop.arm()
        loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test")
        loop.run(2.0)
        assert loop.vehicle.nav_commands.change_speed(0.8) is None
        loop.run(1.0)
        assert loop.vehicle.missions.last.leg.speed_m_s == 0.8
        assert loop.vehicle.params["WP_SPEED"] == loop.vehicle.params.spec("WP_SPEED").coerce(1.67)
    finally:
        loop.close()
