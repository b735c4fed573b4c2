"""The simulator's own log: stamped frames on the simulation clock, the HIL runner's use of it, its limits."""

import sitl.hil  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
import struct

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.hil import TRUTH_PERIOD_STEPS, HilRunner
from sitl.scenario import Scenario
from sitl.simulation import Simulation
from sitl.tlog import LINK_HIL, LINK_TRUTH, LINK_VEHICLE, SimulatorLog
from tests.sitl.test_sitl_hil_runner import FakeClock, ScriptedVehicle

EPOCH_S = 1_750_000_000.0


def _records(data: bytes) -> list[tuple[int, int, mavlink.MAVLink_message]]:
    """(stamp usec without link bits, link bits, message) of every record, walked by frame length."""
    parser = mavlink.MAVLink(None)
    records, offset = [], 0
    while offset < len(data):
        (stamp,) = struct.unpack_from(">Q", data, offset)
        length = 10 + data[offset + 9] + 2
        (msg,) = parser.parse_buffer(data[offset + 8:offset + 8 + length])
        records.append((stamp & ~3, stamp & 3, msg))
        offset += 8 + length
    return records


def test_frames_are_stamped_with_epoch_plus_simulation_time_and_their_link(tmp_path) -> None:
    log = SimulatorLog(tmp_path / "simulator.tlog", EPOCH_S, 1 << 20)
    heartbeat = bytes(mavlink.MAVLink_heartbeat_message(0, 0, 0, 0, 0, 3).pack(mavlink.MAVLink(None, 1, 25)))
    log.record(0.25, LINK_TRUTH, (heartbeat, heartbeat))
    log.close()
    ((stamp, link, msg), second) = _records((tmp_path / "simulator.tlog").read_bytes())
    assert stamp == (round(EPOCH_S * 1e6) + 250_000) & ~3 and link == LINK_TRUTH and msg.get_type() == "HEARTBEAT"
    assert second[:2] == (stamp, link)


def test_a_log_never_overwrites_a_file_and_stops_at_its_size_limit(tmp_path, caplog) -> None:
    existing = tmp_path / "simulator.tlog"
    existing.write_bytes(b"another run")
    with pytest.raises(FileExistsError):
        SimulatorLog(existing, EPOCH_S, 1 << 20)
    assert existing.read_bytes() == b"another run"
    log = SimulatorLog(tmp_path / "small.tlog", EPOCH_S, 100)
    log.record(0.0, LINK_HIL, (b"x" * 60,))
    log.flush()
    log.record(0.01, LINK_HIL, (b"y" * 60,))
    log.flush()
    log.record(0.02, LINK_HIL, (b"z" * 10,))
    log.close()
    assert (tmp_path / "small.tlog").read_bytes() == struct.pack(">Q", (round(EPOCH_S * 1e6) & ~3) | 1) + b"x" * 60
    assert "size limit of 100 bytes" in caplog.text


def test_the_runner_logs_every_frame_sent_every_answer_and_the_truth_in_step_time(tmp_path) -> None:
    clock = FakeClock()
    vehicle = ScriptedVehicle(clock)
    log = SimulatorLog(tmp_path / "simulator.tlog", EPOCH_S, 1 << 24)
    HilRunner(Simulation(Scenario.default()), vehicle, None, 0.0, 1, clock=clock, frame_steps=3, log=log).run(max_steps=30)
    log.close()
    records = _records((tmp_path / "simulator.tlog").read_bytes())
    sent = [msg for _, link, msg in records if link == LINK_HIL]
    on_the_wire = [m for d in vehicle.datagrams for m in mavlink.MAVLink(None).parse_buffer(d)]
    assert [m.get_msgbuf() for m in sent] == [m.get_msgbuf() for m in on_the_wire]
    epoch_usec = round(EPOCH_S * 1e6)
    for stamp, link, msg in records:
        if msg.get_type() in ("HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_ACTUATOR_CONTROLS"):
            assert stamp == (epoch_usec + msg.time_usec) & ~3, msg
    answers = [msg for _, link, msg in records if link == LINK_VEHICLE]
    assert [m.time_usec for m in answers] == [step * 10000 for step in range(2, 30, 3)]
    truth = [msg for _, link, msg in records if link == LINK_TRUTH]
    assert [m.time_usec for m in truth if m.get_type() == "HIL_STATE_QUATERNION"] == [
        step * 10000 for step in range(TRUTH_PERIOD_STEPS, 31, TRUTH_PERIOD_STEPS)]
    assert [stamp for stamp, _, _ in records] == sorted(stamp for stamp, _, _ in records)
