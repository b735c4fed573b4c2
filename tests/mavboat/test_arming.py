"""Arming and disarming: what the arm command accepts and refuses."""

import math

from mavboat.mavlink import mavlink
from tests.mavboat.harness import Bench


def test_arm_without_param1_is_denied_not_a_disarm(tmp_path):
    bench = Bench(tmp_path)
    try:
        bench.run(2.0)
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
        bench.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, math.nan)
        assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED
        assert bench.vehicle.state.armed
    finally:
        bench.close()
