"""The input path under load and from several ground stations: a budget per poll, one transfer at a time."""

from __future__ import annotations

from benchmarks.ground_station import GroundStation, drive
from benchmarks.link_rig import LinkRig
from benchmarks.radio import LOSSLESS, survey_mission
from mavboat.link.emulator import Impairments
from mavboat.link.endpoint import MESSAGES_PER_RECEIVE
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mission.items import MissionType

CLEAN = Impairments()


def heartbeat_frames(count: int, sysid: int = 240) -> list[bytes]:
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=190)
    frames = []
    for _ in range(count):
        frames.append(bytes(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav)))
        mav.seq = (mav.seq + 1) & 0xFF
    return frames


def test_a_flood_on_one_link_waits_its_turn_and_the_other_link_is_served(tmp_path):
    rig = LinkRig(tmp_path, [(CLEAN, CLEAN), (CLEAN, CLEAN)])
    try:
        handled = []
        rig.router.taps.append(lambda direction, ep, msg, frame: handled.append(ep.index) if direction == "in" else None)
        for frame in heartbeat_frames(500):
            rig.links[0].up.put(frame)
        rig.ground[1].mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, ModeNumber.HOLD, 0, 0, 0, 0, 0)
        rig.router.poll(budget_s=0.0)  # no time at all: one message from each link
        assert handled == [0, 1] and rig.router.backlogged
        assert rig.vehicle.state.mode.number == ModeNumber.HOLD  # the other link was not kept waiting
        assert rig.router.endpoints[0].stats.received <= MESSAGES_PER_RECEIVE  # read no further than needed
        while rig.router.backlogged:
            rig.router.poll()
        assert handled.count(0) == 500
    finally:
        rig.close()


def two_stations(tmp_path):
    rig = LinkRig(tmp_path, [(LOSSLESS, LOSSLESS), (LOSSLESS, LOSSLESS)])
    return rig, GroundStation(rig.ground[0], rig.clock.now_s), GroundStation(rig.ground[1], rig.clock.now_s)


def test_two_ground_stations_on_two_links_both_see_the_boat_each_answered_on_its_own(tmp_path):
    rig, first, second = two_stations(tmp_path)
    try:
        results = drive(rig.step, [first, second], [first.fetch_parameters(), second.download_mission()],
                        30.0, rig.clock.now_s)
        assert len(results[0]) == len(rig.vehicle.params) and isinstance(results[1], list)
        for station in (first, second):
            assert station.latest["HEARTBEAT"].type == mavlink.MAV_TYPE_SURFACE_BOAT
            assert {"SYS_STATUS", "ATTITUDE", "GPS_RAW_INT"} <= station.latest.keys()  # its telemetry too
        first.latest.clear()
        (mode,) = drive(rig.step, [first, second], [second.set_mode(ModeNumber.HOLD)], 10.0, rig.clock.now_s)
        assert mode == ModeNumber.HOLD
        for _ in range(150):
            rig.step()
            first.step()
        assert first.latest["HEARTBEAT"].custom_mode == ModeNumber.HOLD  # the other station sees the change
        assert "COMMAND_ACK" not in first.latest  # the answer went to the one who asked, on its link
    finally:
        rig.close()


def test_one_mission_upload_at_a_time_the_second_is_denied_and_the_first_completes(tmp_path):
    rig, first, second = two_stations(tmp_path)
    try:
        mine, theirs = survey_mission(20), survey_mission(5, offset=999)
        upload = first.upload_mission(mine)
        drive(rig.step, [first, second], [upload], 0.5, rig.clock.now_s)  # under way
        intruder = [second.upload_mission(theirs),
                    second.exchange(lambda _: mavlink.MAVLink_mission_clear_all_message(1, 1, 0),
                                    lambda m: m.type if m.get_type() == "MISSION_ACK" else None, "clear")]
        results = drive(rig.step, [first, second], [upload, *intruder], 60.0, rig.clock.now_s)
        assert results[0] == mavlink.MAV_MISSION_ACCEPTED
        assert "refused" in str(results[1]) and results[2] == mavlink.MAV_MISSION_DENIED
        held = rig.vehicle.mission_service.missions[MissionType.MISSION].items
        assert [(i.x, i.y) for i in held[1:]] == [(i.x, i.y) for i in mine[1:]]
    finally:
        rig.close()


def test_the_link_failsafe_counts_only_the_configured_ground_station(tmp_path):
    rig, first, second = two_stations(tmp_path)
    try:
        failsafes = rig.vehicle.failsafes
        rig.vehicle.params.set("SYSID_MYGCS", first.ids[0])
        for _ in range(300):  # 3 s: only the second station's heartbeats
            rig.step()
            second.step()
        assert failsafes.last_gcs_heartbeat_s is None
        for _ in range(120):
            rig.step()
            first.step()
        assert failsafes.last_gcs_heartbeat_s is not None
    finally:
        rig.close()


def test_a_flood_of_refused_requests_is_announced_at_a_bounded_rate_critical_ones_always(tmp_path):
    from mavboat.services.statustext import BURST, StatusText

    sent = []

    class Router:
        def broadcast(self, msg):
            sent.append(msg.text)

    now = [0.0]
    status = StatusText(Router(), clock=lambda: now[0])
    for index in range(100):
        status.warning(f"refused {index}")
    status.critical("battery critical")
    assert len(sent) == BURST + 1 and sent[-1] == "battery critical"
    now[0] += 1.0
    status.warning("refused again")
    assert sent[-1] == "refused again (80 more not shown)"


def test_an_item_with_an_infinite_parameter_is_refused_and_the_mission_kept(tmp_path):
    import dataclasses

    from benchmarks.ground_station import TransferFailed

    rig = LinkRig(tmp_path, [(LOSSLESS, LOSSLESS)])
    station = GroundStation(rig.ground[0], rig.clock.now_s)
    try:
        before = rig.vehicle.mission_service.missions[MissionType.MISSION]
        items = survey_mission(4)
        items[2] = dataclasses.replace(items[2], param3=float("inf"))  # NaN means "not given"; this means nothing
        (result,) = drive(rig.step, [station], [station.upload_mission(items)], 10.0, rig.clock.now_s)
        assert isinstance(result, TransferFailed) and f"RESULT {mavlink.MAV_MISSION_INVALID_PARAM3}" in str(result)
        assert rig.vehicle.mission_service.missions[MissionType.MISSION] is before
    finally:
        rig.close()
