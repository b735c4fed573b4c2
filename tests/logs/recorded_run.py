"""A closed-loop mission recorded as ``mavboat sitl`` records one: router traffic in the tlog, a
state row after every control step, HIL traffic and truth in the simulator's log beside them;
plus what the test keeps itself, independently of the logs (truth at every physics step, the
sim battery's energy)."""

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
from mavboat.logs.run_folder import SIMULATOR_LOG_NAME
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from sitl.hil import SITL_COMPONENT_ID, TRUTH_PERIOD_STEPS, truth_messages
from sitl.tlog import LINK_HIL, LINK_TRUTH, LINK_VEHICLE, SimulatorLog
from mavboat.closed_loop import ClosedLoop

GCS_HEARTBEAT_STEPS = 100
"""A ground-station HEARTBEAT every second of simulated time, as a ground station sends them."""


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
    loop = ClosedLoop(tmp_path / "state", frame_steps=1)  # a state row at every 10 ms step
    folder = tmp_path / "run"
    folder.mkdir()
    vehicle = loop.vehicle
    # The anchor is now, as in ``mavboat sitl``: the vehicle's magnetic model takes today's date too.
    anchor_unix_s = time.time()
    recorder = RunRecorder(folder, lambda: anchor_unix_s + vehicle.clock.now_s(), {"test": "recorded_run"})
    recorder.attach(vehicle)
    simulator_log = SimulatorLog(folder / SIMULATOR_LOG_NAME, anchor_unix_s, 1 << 30)
    simulator = mavlink.MAVLink(None, srcSystem=1, srcComponent=SITL_COMPONENT_ID)
    observed = Observed()

    true_states = {0: loop.sim.truth()}  # by time_usec: a frame's steps all reach the vehicle after the last

    def keep_truth(l: ClosedLoop) -> None:
        true_states[round(l.sim.time_s * 1e6)] = l.sim.truth()

    def observe(v, now_s: float) -> None:
        truth = true_states[round(now_s * 1e6)]
        observed.time_s.append(now_s)
        observed.position.append(GeoPoint(truth.lat_deg, truth.lon_deg))
        observed.yaw_rad.append(truth.yaw_rad)
        observed.estimated_yaw_rad.append(v.state.nav.yaw_rad if v.state.nav is not None else float("nan"))
        if v.state.mode.number == ModeNumber.AUTO:
            leg = v.missions.last.leg if v.missions.last else None
        else:
            leg = getattr(v.state.mode, "leg", None)
        observed.leg.append(leg)
        observed.following.append(v.helm.guidance is not None)
        observed.energy_j.append(loop.sim.battery().energy_consumed_j)

    vehicle.recorders.append(observe)
    convert = loop.backend.convert

    def convert_and_log(msgid, msg):
        simulator_log.record(loop.sim.time_s, LINK_HIL, (bytes(msg.pack(simulator)),))
        return convert(msgid, msg)

    loop.backend.convert = convert_and_log
    send = loop.wire.send

    def send_and_log(packet):
        send(packet)
        simulator_log.record(vehicle.clock.now_s(), LINK_VEHICLE, (packet,))

    loop.wire.send = send_and_log

    def publish_truth(l: ClosedLoop) -> None:
        if l.sim.step_index % TRUTH_PERIOD_STEPS == 0:
            simulator_log.record(l.sim.time_s, LINK_TRUTH, [bytes(m.pack(simulator)) for m in truth_messages(l.sim)])

    def ground_station(l: ClosedLoop) -> None:
        if l.sim.step_index % GCS_HEARTBEAT_STEPS == 0:
            l.gcs_heartbeat()

    loop.observers.append(keep_truth)
    loop.observers.append(publish_truth)
    loop.observers.append(ground_station)
    try:
        mission = cycle_mission(lake_vicchio.HOME, (lake_vicchio.POINT_A, lake_vicchio.POINT_B, lake_vicchio.POINT_C,
                                                    lake_vicchio.POINT_D), cycles, 5.0, 2.0)
        upload_mission(loop, mission)
        loop.wait_ready()
        loop.run(2.0)
        loop.arm()
        assert vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        loop.run(limit_s, until=lambda l: l.vehicle.state.mode.number != ModeNumber.AUTO)
        loop.run(3.0)
    finally:
        recorder.close()
        simulator_log.close()
        loop.close()
    return RecordedRun(folder, observed)
