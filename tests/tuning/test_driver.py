"""The tuning run's plan and the MAVLink messages that drive it."""

import math

import pytest

from mavboat.modes.base import ModeNumber
from mavboat.mavlink import mavlink
from mavboat.tuning.driver import REFRESH_S, TuningAborted, TuningDriver, fly, stick_pwm
from mavboat.tuning.plan import TuningPlan, command_at, duration_s, schedule


def test_the_schedule_holds_each_throttle_and_doublets_return_the_heading():
    plan = TuningPlan()
    holds = schedule(plan)
    assert [h.throttle for h in holds if h.rudder == 0.0 and h.duration_s == plan.settle_s] == [*plan.throttles, 0.0]
    for first, second in zip(holds, holds[1:]):
        assert math.isclose(first.start_s + first.duration_s, second.start_s)
    # The heading change of all the rudder held (yaw rate ~ K delta): zero at every level.
    for level in plan.yaw_test_throttles:
        assert abs(sum(h.rudder * h.duration_s for h in holds if h.throttle == level)) < 1e-9
    assert command_at(holds, duration_s(plan)) is None
    assert command_at(holds, 0.0) == holds[0]


def test_sticks_as_pwm():
    assert stick_pwm(0.0, 0.0) == (1500, 1500)
    assert stick_pwm(-1.0, 1.0) == (1000, 2000)
    assert stick_pwm(0.1111, 0.6) == (1556, 1800)
    assert stick_pwm(2.0, -1.0) == (2000, 1500)


def test_overrides_are_sent_on_a_change_and_refreshed():
    driver = TuningDriver(TuningPlan(), target_system=7)
    start = driver.start_messages()
    assert start[-1].command == mavlink.MAV_CMD_DO_SET_MODE and start[-1].param2 == ModeNumber.MANUAL
    first = driver.messages(0.0)
    assert len(first) == 1 and (first[0].chan1_raw, first[0].chan3_raw, first[0].target_system) == (1500, 1600, 7)
    assert first[0].chan2_raw == 65535  # other channels left to the receiver
    assert driver.messages(0.5) == []
    assert len(driver.messages(REFRESH_S + 0.01)) == 1
    stop = driver.stop_messages()
    assert (stop[1].chan1_raw, stop[1].chan3_raw) == (0, 0)  # released
    assert stop[-1].param2 == ModeNumber.HOLD
    assert not driver.finished(driver.duration_s - 0.1) and driver.finished(driver.duration_s)


class FakeLink:
    """A pymavlink connection that hears the given heartbeats and keeps what is sent."""

    def __init__(self, heartbeats):
        self.target_system = 1
        self.heartbeats = list(heartbeats)
        self.sent = []
        self.mav = self

    def send(self, message):
        self.sent.append(message)

    def recv_match(self, type, blocking, timeout):
        return self.heartbeats.pop(0) if self.heartbeats else None


def heartbeat(mode: ModeNumber, armed: bool):
    message = mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0),
        int(mode), mavlink.MAV_STATE_ACTIVE, 3)
    message._header = mavlink.MAVLink_header(0, srcSystem=1)
    return message


def test_the_pilot_taking_the_boat_back_stops_the_run_and_releases_the_sticks():
    link = FakeLink([heartbeat(ModeNumber.MANUAL, True), heartbeat(ModeNumber.HOLD, True)])
    with pytest.raises(TuningAborted, match="left MANUAL"):
        fly(link, TuningDriver(TuningPlan()), say=lambda text: None)
    assert [m.get_type() for m in link.sent][-3:] == ["RC_CHANNELS_OVERRIDE", "RC_CHANNELS_OVERRIDE", "COMMAND_LONG"]
    assert (link.sent[-2].chan1_raw, link.sent[-2].chan3_raw) == (0, 0)
    assert link.sent[-1].param2 == ModeNumber.HOLD
