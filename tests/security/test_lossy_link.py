"""Missions, parameters and commands over a radio that loses 30 %, repeats and reorders.

The vehicle is the real one on emulated links (benchmarks.link_rig); the ground station
retries as the protocols say (benchmarks.ground_station). Times are link time, bounded.
"""

from __future__ import annotations

import random

import pytest

from benchmarks.ground_station import GroundStation, RetryPolicy, TransferFailed, drive
from benchmarks.link_rig import LinkRig
from benchmarks.radio import LOSSLESS, LOSSY, survey_mission
from mavboat.link.emulator import Channel, Impairments
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mission.items import MissionType

TRANSFER_LIMIT_S = 90.0
"""Link time a 50-item transfer may take at 30 % loss (about 17 s on average, 6 s lossless)."""


@pytest.fixture
def lossy_rig(tmp_path):
    rig = LinkRig(tmp_path, [(LOSSY, LOSSY)], seed=16)
    yield rig, GroundStation(rig.ground[0], rig.clock.now_s)
    rig.close()


def run(rig: LinkRig, station: GroundStation, operation, limit_s: float = TRANSFER_LIMIT_S):
    (result,) = drive(rig.step, [station], [operation], limit_s, rig.clock.now_s)
    if isinstance(result, TransferFailed):
        raise result
    return result


def test_mission_uploads_and_downloads_complete_at_30_percent_loss(lossy_rig):
    rig, station = lossy_rig
    for round_number in range(2):
        items = survey_mission(50, offset=round_number)
        assert run(rig, station, station.upload_mission(items)) == mavlink.MAV_MISSION_ACCEPTED
        stored = rig.vehicle.mission_service.missions[MissionType.MISSION].items
        assert [(i.x, i.y) for i in stored[1:]] == [(i.x, i.y) for i in items[1:]]
        downloaded = run(rig, station, station.download_mission())
        assert [(m.x, m.y) for m in downloaded[1:]] == [(i.x, i.y) for i in items[1:]]
    assert rig.links[0].up.counts.lost > 30 and rig.links[0].down.counts.duplicated > 5


def test_parameter_list_and_sets_complete_at_30_percent_loss(lossy_rig):
    rig, station = lossy_rig
    values = run(rig, station, station.fetch_parameters())
    assert len(values) == len(rig.vehicle.params) and values["WP_RADIUS"] == pytest.approx(2.0)
    for value in (3.5, 4.0, 2.5):
        assert run(rig, station, station.set_parameter("WP_RADIUS", value)) == pytest.approx(value)
        assert rig.vehicle.params["WP_RADIUS"] == pytest.approx(value)


def test_commands_complete_at_30_percent_loss(lossy_rig):
    rig, station = lossy_rig
    for mode in (ModeNumber.HOLD, ModeNumber.MANUAL, ModeNumber.HOLD, ModeNumber.MANUAL):
        assert run(rig, station, station.set_mode(mode), limit_s=10.0) == mode
        assert rig.vehicle.state.mode.number == mode
    result = run(rig, station, station.command(mavlink.MAV_CMD_REQUEST_MESSAGE, 148), limit_s=10.0)
    assert result == mavlink.MAV_RESULT_ACCEPTED


def test_a_lost_final_ack_is_answered_again_when_the_last_item_is_repeated(tmp_path):
    rig = LinkRig(tmp_path, [(LOSSLESS, LOSSLESS)])
    station = GroundStation(rig.ground[0], rig.clock.now_s)
    try:
        items = survey_mission(5)
        rig.links[0].down.impairments = Impairments(loss=1.0)  # every ACK from here on is lost...
        upload = station.upload_mission(items)
        drive(rig.step, [station], [upload], 1.0, rig.clock.now_s)
        rig.links[0].down.impairments = LOSSLESS  # ...until the radio comes back
        assert run(rig, station, upload, limit_s=5.0) == mavlink.MAV_MISSION_ACCEPTED
    finally:
        rig.close()


def test_transfer_gives_up_when_the_link_is_gone(tmp_path):
    gone = Impairments(loss=1.0)
    rig = LinkRig(tmp_path, [(gone, gone)])
    station = GroundStation(rig.ground[0], rig.clock.now_s, RetryPolicy(give_up_s=2.0))
    try:
        with pytest.raises(TransferFailed):
            run(rig, station, station.download_mission(), limit_s=10.0)
    finally:
        rig.close()


def channel(impairments: Impairments, seed: int = 3):
    now = [0.0]
    return Channel(impairments, random.Random(seed), lambda: now[0]), now


def drain_until(chan: Channel, now: list[float], end_s: float, step_s: float = 0.001) -> list[bytes]:
    out = []
    while now[0] < end_s:
        now[0] += step_s
        while (datagram := chan.get()) is not None:
            out.append(datagram)
    return out


def test_emulated_channel_loses_about_the_share_it_is_told():
    chan, now = channel(Impairments(loss=0.3))
    for index in range(10_000):
        chan.put(index.to_bytes(2, "little"))
    assert len(drain_until(chan, now, 0.01)) == pytest.approx(7000, abs=200)


def test_emulated_channel_delays_repeats_and_reorders():
    chan, now = channel(Impairments(duplicate=0.2, reorder=0.2, delay_s=0.1, reorder_s=0.05))
    for index in range(1000):
        chan.put(index.to_bytes(2, "little"))
    assert chan.get() is None  # nothing before the delay
    order = [int.from_bytes(d, "little") for d in drain_until(chan, now, 1.0)]
    assert len(order) == pytest.approx(1200, abs=50) and sorted(set(order)) == list(range(1000))
    assert order != sorted(order)


def test_emulated_channel_keeps_to_its_bandwidth_and_drops_what_overflows_its_queue():
    chan, now = channel(Impairments(bytes_per_s=1000.0, queue_bytes=500))
    for _ in range(20):
        chan.put(bytes(100))
    early = drain_until(chan, now, 0.25)
    assert len(early) == 2 and chan.counts.overflowed == 15  # 100 bytes each at 1000 B/s: 0.1 s apart
    assert len(early) + len(drain_until(chan, now, 1.0)) == 5


def test_impairments_refuse_a_probability_outside_0_1():
    with pytest.raises(ValueError, match="loss"):
        Impairments(loss=1.5)
