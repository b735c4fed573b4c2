"""A closed-loop mission recorded as ``mavboat sitl`` records one: router traffic, HIL traffic and
the truth stream in the tlog, a state row after every control step; plus what the test keeps
itself, independently of the logs (truth at every physics step, the sim battery's energy)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from mission import lake_vicchio
from mission.builders import cycle_mission
from mission.geodesy import GeoPoint
from mission.items import Mission
from mission.legs import Leg
from mavboat.logs.recorder import RunRecorder
from mavboat.logs.tlog import LINK_SENT, LINK_SIMULATOR, LINK_TRUTH
from mavboat.logs.truth import TruthSample
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from sitl.hil import TRUTH_PERIOD_STEPS, truth_messages
from tests.closed_loop import ClosedLoop

GCS_HEARTBEAT_STEPS = 100
"""A ground-station HEARTBEAT every second of simulated time, as a ground station sends them."""


def truth_sample(loop: ClosedLoop) -> TruthSample:
    """The simulator's truth now, as the recorder takes it."""
    t = loop.sim.truth()
    return TruthSample(t.time_s, t.lat_deg, t.lon_deg, t.roll_rad, t.pitch_rad, t.yaw_rad, t.vel_ned_m_s[0],
                       t.vel_ned_m_s[1], t.body_rates_rad_s[2], t.speed_through_water_m_s)


@dataclass
class Observed:
    """What the test saw with its own eyes: per control step, the truth and the leg being followed."""

    time_s: list[float] = field(default_factory=list)
    position: list[GeoPoint] = field(default_factory=list)
    yaw_rad: list[float] = field(default_factory=list)
    estimated_yaw_rad: list[float] = field(default_factory=list)
    leg: list[Leg | None] = field(default_factory=list)
    following: list[bool] = field(default_factory=list)
    energy_j: list[float] = field(default_factory=list)


@dataclass
class RecordedRun:
    folder: Path
    observed: Observed


def upload_mission(loop: ClosedLoop, mission: Mission) -> None:
    """Upload ``mission`` from the ground station over MAVLink, so the tlog holds its items."""

    def send(msg) -> None:
        loop.gcs.mav.send(msg)
        time.sleep(0.002)
        loop.vehicle.router.poll()

    send(mavlink.MAVLink_mission_count_message(1, 1, len(mission.items), 0))
    while True:
        request = loop.gcs.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                                      blocking=True, timeout=2.0)
        assert request is not None, "the vehicle stopped asking for mission items"
        if request.get_type() == "MISSION_ACK":
            assert request.type == mavlink.MAV_MISSION_ACCEPTED, request
            return
        item = mission.items[request.seq]
        send(mavlink.MAVLink_mission_item_int_message(
            1, 1, item.seq, item.frame, item.command, 0, 1, item.param1, item.param2, item.param3, item.param4,
            item.x, item.y, item.z, 0))


def sail_recorded(tmp_path: Path, cycles: int = 1, limit_s: float = 400.0) -> RecordedRun:
    """Sail the Lake Vicchio diamond ``cycles`` times (then home), recording into ``tmp_path/run``."""
    loop = ClosedLoop(tmp_path / "state")
    folder = tmp_path / "run"
    folder.mkdir()
    vehicle = loop.vehicle
    # The anchor is now, as in ``mavboat sitl``: the vehicle's magnetic model takes today's date too.
    anchor_unix_s = time.time()
    recorder = RunRecorder(folder, lambda: anchor_unix_s + vehicle.clock.now_s(), lambda: truth_sample(loop),
                           {"test": "recorded_run"})
    recorder.attach(vehicle)
    observed = Observed()

    def observe(v, now_s: float) -> None:
        truth = loop.sim.truth()
        observed.time_s.append(now_s)
        observed.position.append(GeoPoint(truth.lat_deg, truth.lon_deg))
        observed.yaw_rad.append(truth.yaw_rad)
        observed.estimated_yaw_rad.append(v.nav.yaw_rad if v.nav is not None else float("nan"))
        if v.mode.number == ModeNumber.AUTO:
            leg = v.missions.last.leg if v.missions.last else None
        else:
            leg = getattr(v.mode, "leg", None)
        observed.leg.append(leg)
        observed.following.append(v.guidance is not None)
        observed.energy_j.append(loop.sim.battery().energy_consumed_j)

    vehicle.recorders.append(observe)
    convert = loop.backend.convert

    def convert_and_log(msgid, msg):
        recorder.tlog.record(msg, LINK_SIMULATOR)
        return convert(msgid, msg)

    loop.backend.convert = convert_and_log
    send = loop.wire.send

    def send_and_log(packet):
        send(packet)
        recorder.tlog.record_frames((packet,), LINK_SENT)

    loop.wire.send = send_and_log

    def publish_truth(l: ClosedLoop) -> None:
        if l.sim.step_index % TRUTH_PERIOD_STEPS == 0:
            for msg in truth_messages(l.sim):
                recorder.tlog.record(msg, LINK_TRUTH)

    def ground_station(l: ClosedLoop) -> None:
        if l.sim.step_index % GCS_HEARTBEAT_STEPS == 0:
            l.gcs_heartbeat()

    loop.observers.append(publish_truth)
    loop.observers.append(ground_station)
    try:
        mission = cycle_mission(lake_vicchio.HOME, (lake_vicchio.POINT_A, lake_vicchio.POINT_B, lake_vicchio.POINT_C,
                                                    lake_vicchio.POINT_D), cycles, 5.0, 2.0)
        upload_mission(loop, mission)
        loop.wait_ready()
        loop.run(2.0)
        loop.arm()
        assert vehicle.set_mode(ModeNumber.AUTO, "test") is None
        loop.run(limit_s, until=lambda l: l.vehicle.mode.number != ModeNumber.AUTO)
        loop.run(3.0)
    finally:
        recorder.close()
        loop.close()
    return RecordedRun(folder, observed)
