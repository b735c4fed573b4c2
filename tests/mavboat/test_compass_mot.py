"""COMPASS_MOT measured through MAVLink: a throttle ramp held straight on a calm lake."""

import dataclasses

import pytest

from mavboat.closed_loop import ClosedLoop
from mavboat.mavlink import mavlink
from sitl.rc import RcEvent, RcParams
from sitl.scenario import Scenario

RAMP = RcParams(present=True, events=(
    RcEvent(0.0, ((1, 1500), (3, 1500))), RcEvent(4.0, ((3, 1700),)), RcEvent(8.0, ((3, 1850),)),
    RcEvent(12.0, ((3, 2000),)), RcEvent(16.0, ((3, 1500),))))
"""Rudder centred; the throttle stopped, 40 %, 70 %, full, stopped again."""


def test_a_throttle_ramp_gives_the_motors_field_per_ampere(tmp_path):
    """The default world's motor adds (1.5, -0.5, 2) mG per ampere: compassmot saves its negative
    as COMPASS_MOT and turns the compensation on; COMPASSMOT_STATUS reported the current as it rose."""
    loop = ClosedLoop(tmp_path, scenario=dataclasses.replace(Scenario.default(), rc=RAMP))
    statuses = []
    loop.vehicle.router.taps.append(
        lambda direction, ep, msg, frame: statuses.append(msg) if direction == "out" and msg.get_type() == "COMPASSMOT_STATUS" else None)
    loop.run(2.0)
    assert loop.vehicle.arming.arm() is None
    loop.gcs_send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0,
                                                       0, 0, 0, 0, 0, 1, 0))
    loop.run(20.0, until=lambda l: not l.vehicle.compass_mot.running)
    loop.close()
    params = loop.vehicle.params
    assert not loop.vehicle.compass_mot.running
    assert (params["COMPASS_MOT_X"], params["COMPASS_MOT_Y"], params["COMPASS_MOT_Z"]) == pytest.approx(
        (-1.5, 0.5, -2.0), abs=0.15)
    assert params["COMPASS_MOTCT"] == 2
    assert max(s.current for s in statuses) > 5.0 and statuses[-1].interference > 0


def test_only_compassmot_is_offered(tmp_path):
    loop = ClosedLoop(tmp_path)
    acks = []
    loop.vehicle.router.taps.append(
        lambda direction, ep, msg, frame: acks.append(msg.result) if direction == "out" and msg.get_type() == "COMMAND_ACK" else None)
    loop.gcs_send(mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0,
                                                       1, 0, 0, 0, 0, 0, 0))
    loop.close()
    assert acks == [mavlink.MAV_RESULT_UNSUPPORTED] and not loop.vehicle.compass_mot.running
