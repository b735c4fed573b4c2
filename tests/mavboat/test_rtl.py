"""RTL: the boat goes home, and without a position it drifts rather than steer on nothing."""

from mavboat.closed_loop import ClosedLoop
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from sitl.scenario import parse_scenario


def test_rtl_without_a_position_drifts_even_with_the_gps_failsafe_off(tmp_path):
    loop = ClosedLoop(tmp_path, scenario=parse_scenario({"gps": {"lost_from_s": 25.0}}), params={"FS_GPS_ENABLE": 0})
    try:
        loop.wait_ready()
        loop.arm()
        for _ in range(20):  # 10 s ahead at 80 % throttle on the ground station's sticks
            loop.gcs_send(mavlink.MAVLink_manual_control_message(1, 0, 0, 800, 0, 0))
            loop.run(0.5)
        assert loop.vehicle.modes.set_mode(ModeNumber.RTL, "test") is None
        loop.run(25.0 - loop.sim.time_s + 3.0)
        assert loop.vehicle.state.mode.number == ModeNumber.RTL  # no failsafe took it out
        assert loop.vehicle.state.actuators.throttle == 0.0 and loop.vehicle.state.actuators.rudder == 0.0
    finally:
        loop.close()
