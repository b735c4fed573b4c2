"""Find the tuning manoeuvres in a state log: throttle holds in MANUAL, straight or with rudder.

Any MANUAL driving with the throttle held still is used, whoever held it (the tuning script,
or a pilot with a steady hand): a hold begins where the throttle changes and ends where it
changes again, the boat is disarmed, the mode changes or the log has a gap. Its straight
part (rudder centred from the start) gives a speed step response; the part from a second
before the rudder first moves to the end gives a yaw record for the Nomoto fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavboat.modes.base import ModeNumber

THROTTLE_STEADY = 0.005
"""Throttle changes smaller than this (0.5 %) do not end a hold."""
RUDDER_CENTRED = 0.01
"""A rudder command within this (0.45 deg) counts as centred."""
MIN_STRAIGHT_S = 4.0
MIN_YAW_S = 5.0
YAW_LEAD_S = 1.0
"""A yaw record starts this long before the rudder first moves (the boat's straight-running state)."""
MIN_RUDDER_SPAN_RAD = math.radians(2.0)
GAP_FACTOR = 1.5
"""A time step longer than this many median steps is a gap in the log."""


@dataclass(frozen=True)
class TuningRecord:
    """The state log's columns the identification needs, as float arrays of one length.

    rudder and throttle are the commands (-1..1, 0..1), yaw rate in rad/s, speed the speed
    over ground along the bow in m/s, the battery's voltage in V (NaN where unknown).
    """

    time_s: np.ndarray
    mode: np.ndarray
    armed: np.ndarray
    rudder: np.ndarray
    throttle: np.ndarray
    yaw_rate_rad_s: np.ndarray
    speed_m_s: np.ndarray
    battery_voltage_v: np.ndarray


@dataclass(frozen=True)
class Segment:
    """Rows [start, stop) of a record, at one throttle."""

    start: int
    stop: int
    throttle: float


@dataclass(frozen=True)
class Segments:
    """What a record holds: straight runs after a throttle change, and yaw records."""

    straight: tuple[Segment, ...]
    yaw: tuple[Segment, ...]
    holds: int
    """MANUAL throttle holds found, used or not."""


def usable_rows(record: TuningRecord) -> np.ndarray:
    """Armed, in MANUAL, with every value the fits need."""
    finite = np.all(np.isfinite(np.column_stack([record.rudder, record.throttle, record.yaw_rate_rad_s,
                                                  record.speed_m_s])), axis=1)
    return (record.armed > 0) & (record.mode == int(ModeNumber.MANUAL)) & finite


def throttle_holds(record: TuningRecord) -> list[Segment]:
    """Runs of usable rows with a steady throttle and no gap, in order."""
    time_s = record.time_s
    if len(time_s) < 2:
        return []
    step_s = float(np.median(np.diff(time_s)))
    usable = usable_rows(record)
    holds: list[Segment] = []
    start: int | None = None
    for index in range(len(time_s) + 1):
        ends = index == len(time_s) or not usable[index] or (start is not None and (
            abs(record.throttle[index] - record.throttle[start]) > THROTTLE_STEADY
            or time_s[index] - time_s[index - 1] > GAP_FACTOR * step_s))
        if start is not None and ends:
            holds.append(Segment(start, index, float(np.median(record.throttle[start:index]))))
            start = None
        if start is None and index < len(time_s) and usable[index]:
            start = index
    return holds


def split_hold(record: TuningRecord, hold: Segment, rudder_travel_rad: float) -> tuple[Segment | None, Segment | None]:
    """(straight part from the hold's start, yaw record) of one hold; None where too short."""
    time_s = record.time_s
    moved = np.flatnonzero(np.abs(record.rudder[hold.start:hold.stop]) > RUDDER_CENTRED)
    first_move = hold.stop if len(moved) == 0 else hold.start + int(moved[0])
    straight = None
    if time_s[first_move - 1] - time_s[hold.start] >= MIN_STRAIGHT_S:
        straight = Segment(hold.start, first_move, hold.throttle)
    yaw = None
    if first_move < hold.stop:
        lead = int(np.searchsorted(time_s, time_s[first_move] - YAW_LEAD_S))
        start = max(hold.start, lead)
        span = np.ptp(record.rudder[start:hold.stop]) * rudder_travel_rad
        if time_s[hold.stop - 1] - time_s[start] >= MIN_YAW_S and span >= MIN_RUDDER_SPAN_RAD:
            yaw = Segment(start, hold.stop, hold.throttle)
    return straight, yaw


def find_segments(record: TuningRecord, rudder_travel_rad: float) -> Segments:
    """Every straight run and yaw record in ``record``; motor-off holds are left out."""
    straight: list[Segment] = []
    yaw: list[Segment] = []
    holds = [hold for hold in throttle_holds(record) if hold.throttle > THROTTLE_STEADY]
    for hold in holds:
        run, turns = split_hold(record, hold, rudder_travel_rad)
        if run is not None:
            straight.append(run)
        if turns is not None:
            yaw.append(turns)
    return Segments(tuple(straight), tuple(yaw), len(holds))
