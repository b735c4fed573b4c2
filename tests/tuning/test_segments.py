"""Finding the tuning run's holds in a record."""

import dataclasses
import math

import numpy as np

from mavboat.modes.base import ModeNumber
from mavboat.tuning.plan import TuningPlan
from mavboat.tuning.segments import find_segments, throttle_holds
from tests.tuning.synthetic import STEP_S, synthetic_record

TRAVEL = math.radians(45.0)


def test_every_hold_of_the_plan_is_found_and_split():
    plan = TuningPlan()
    record = synthetic_record(plan)
    segments = find_segments(record, TRAVEL)
    assert segments.holds == len(plan.throttles)  # the motor-off hold at the end is left out
    assert [s.throttle for s in segments.straight] == list(plan.throttles)
    assert [s.throttle for s in segments.yaw] == list(plan.yaw_test_throttles)
    for straight in segments.straight:
        span = record.time_s[straight.stop - 1] - record.time_s[straight.start]
        assert abs(span - (plan.settle_s - STEP_S)) < 1e-6
        assert np.all(record.rudder[straight.start:straight.stop] == 0.0)
    for yaw in segments.yaw:
        rows = slice(yaw.start, yaw.stop)
        assert np.all(record.throttle[rows] == yaw.throttle)
        first_move = yaw.start + int(np.flatnonzero(record.rudder[rows])[0])
        assert abs(record.time_s[first_move] - record.time_s[yaw.start] - 1.0) < STEP_S


def test_disarmed_other_modes_and_gaps_end_a_hold():
    record = synthetic_record()
    count = len(record.time_s)
    mode = record.mode.copy()
    time_s = record.time_s.copy()
    at_12_s, at_30_s = round(12.0 / STEP_S), round(30.0 / STEP_S)
    mode[at_12_s:at_12_s + 20] = int(ModeNumber.AUTO)  # 1 s of AUTO inside the 20 % hold
    time_s[at_30_s:] += 2.0  # a 2 s gap in the log inside the 30 % hold
    holds = throttle_holds(dataclasses.replace(record, mode=mode, time_s=time_s))
    plain = throttle_holds(record)
    assert len(holds) == len(plain) + 2
    assert all(np.all(mode[h.start:h.stop] == int(ModeNumber.MANUAL)) for h in holds)
    assert sum(h.stop - h.start for h in holds) == sum(h.stop - h.start for h in plain) - 20
    assert count == len(time_s)


def test_a_record_without_manual_driving_has_no_segments():
    record = synthetic_record()
    auto = dataclasses.replace(record, mode=np.full(len(record.time_s), float(ModeNumber.AUTO)))
    segments = find_segments(auto, TRAVEL)
    assert (segments.holds, segments.straight, segments.yaw) == (0, (), ())


def test_short_holds_and_tiny_rudder_moves_are_not_used():
    plan = TuningPlan(settle_s=3.0, rudder_rad=math.radians(0.6))
    segments = find_segments(synthetic_record(plan), TRAVEL)
    assert segments.holds == len(plan.throttles)
    assert segments.straight == ()  # 3 s straight: less than MIN_STRAIGHT_S
    assert segments.yaw == ()  # a 1.2 deg span (+-0.6 deg): less than MIN_RUDDER_SPAN_RAD
