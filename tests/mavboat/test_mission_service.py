"""The mission protocol, in process: upload, download, clear, set current, and its torture."""

import os

import pytest

from mission.files import load_mission_file
from mission.items import MissionType
from mavboat.mavlink import mavlink
from mavboat.services import mission_service
from tests.mavboat.harness import Bench

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "mission", "examples", "lake_vicchio.waypoints")


class FakeLinkClock:
    """Wall time for the retry timers, moved by hand."""

    def __init__(self):
        self.t = 0.0

    def now_s(self):
        return self.t


@pytest.fixture
def bench(tmp_path):
    b = Bench(tmp_path, link_clock=FakeLinkClock())
    b.run(1.0)
    b.drain()
    yield b
    b.close()


def lake_items():
    return load_mission_file(EXAMPLE).mission.items


def item_int(item, seq=None, mission_type=0):
    return mavlink.MAVLink_mission_item_int_message(
        1, 1, item.seq if seq is None else seq, item.frame, item.command, int(item.current), int(item.autocontinue),
        item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z, mission_type)


def upload(bench, items, mission_type=0, legacy=False):
    """Answer the vehicle's requests like a ground station; return the final MISSION_ACK."""
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, len(items), mission_type))
    for _ in range(len(items) + 2):
        request = bench.receive(("MISSION_REQUEST_INT", "MISSION_REQUEST"), timeout_s=0.3)
        if request is None:
            break
        assert (request.target_system, request.target_component) == (255, 190)
        assert request.mission_type == mission_type
        item = items[request.seq]
        if legacy:
            bench.send(mavlink.MAVLink_mission_item_message(
                1, 1, item.seq, item.frame, item.command, 0, 1, item.param1, item.param2, item.param3,
                item.param4, item.x * 1e-7, item.y * 1e-7, item.z, mission_type))
        else:
            bench.send(item_int(item, mission_type=mission_type))
        if request.seq == len(items) - 1:
            break
    return bench.receive("MISSION_ACK")


def download(bench, mission_type=0):
    bench.send(mavlink.MAVLink_mission_request_list_message(1, 1, mission_type))
    count = bench.receive("MISSION_COUNT")
    items = []
    for seq in range(count.count):
        bench.send(mavlink.MAVLink_mission_request_int_message(1, 1, seq, mission_type))
        items.append(bench.receive("MISSION_ITEM_INT", condition=lambda m, s=seq: m.seq == s))
    bench.send(mavlink.MAVLink_mission_ack_message(1, 1, 0, mission_type))
    return items


def test_upload_then_download_gives_the_same_items_and_home_at_zero(bench):
    items = lake_items()
    ack = upload(bench, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED and ack.mission_type == 0
    back = download(bench)
    assert len(back) == len(items)
    for sent, got in zip(items[1:], back[1:]):
        assert (got.command, got.x, got.y, got.param1, got.param2) == (sent.command, sent.x, sent.y, sent.param1, sent.param2)
    home = bench.vehicle.state.home
    assert back[0].x == round(home.lat_deg * 1e7)


def test_legacy_float_items_are_accepted_and_served(bench):
    items = lake_items()
    assert upload(bench, items, legacy=True).type == mavlink.MAV_MISSION_ACCEPTED
    stored = bench.vehicle.mission_service.missions[MissionType.MISSION]
    assert abs(stored.items[1].x - items[1].x) <= 20  # float32 keeps about 1e-6 deg
    bench.send(mavlink.MAVLink_mission_request_message(1, 1, 1, 0))
    legacy = bench.receive("MISSION_ITEM")
    assert abs(legacy.x - items[1].x * 1e-7) < 1e-5


def test_a_second_uploader_is_denied_and_the_first_goes_on(bench):
    items = lake_items()
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    first_request = bench.receive("MISSION_REQUEST_INT")
    other = bench.gcs.mav.srcSystem
    bench.gcs.mav.srcSystem = 250
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, 3, 0))
    denied = bench.receive("MISSION_ACK")
    assert denied.type == mavlink.MAV_MISSION_DENIED and denied.target_system == 250
    bench.gcs.mav.srcSystem = other
    assert first_request.seq == 0
    for item in items:
        bench.send(item_int(item))
    assert bench.receive("MISSION_ACK", condition=lambda m: m.target_system == 255).type == mavlink.MAV_MISSION_ACCEPTED


def test_lost_duplicated_and_reordered_items(bench):
    items = lake_items()
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    assert bench.receive("MISSION_REQUEST_INT").seq == 0
    bench.send(item_int(items[0]))
    assert bench.receive("MISSION_REQUEST_INT").seq == 1
    bench.send(item_int(items[2]))  # out of order: the vehicle asks for 1 again
    assert bench.receive("MISSION_REQUEST_INT").seq == 1
    bench.send(item_int(items[1]))
    bench.send(item_int(items[1]))  # duplicate: ignored
    assert bench.receive("MISSION_REQUEST_INT").seq == 2
    # the item is lost: after 1 s of wall time the request is repeated
    bench.link_clock.t += 1.1
    bench.run(0.2)
    assert bench.receive("MISSION_REQUEST_INT").seq == 2
    for item in items[2:]:
        bench.send(item_int(item))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED


def test_a_timed_out_upload_leaves_the_previous_mission(bench):
    items = lake_items()
    assert upload(bench, items).type == mavlink.MAV_MISSION_ACCEPTED
    before = bench.vehicle.mission_service.missions[MissionType.MISSION]
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, 4, 0))
    bench.receive("MISSION_REQUEST_INT")
    bench.send(item_int(items[0]))
    for _ in range(mission_service.MIN_REQUESTS + 1):  # 5 s and 10 requests without an item
        bench.link_clock.t += 1.1
        bench.run(0.2)
    ack = bench.receive("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    assert bench.vehicle.mission_service.missions[MissionType.MISSION] == before
    assert not bench.vehicle.mission_service.uploading


@pytest.mark.parametrize("mutate, result", [
    (dict(x=95 * 10**7), mavlink.MAV_MISSION_INVALID_PARAM5_X),
    (dict(command=mavlink.MAV_CMD_NAV_TAKEOFF), mavlink.MAV_MISSION_UNSUPPORTED),
    (dict(param1=float("nan")), None),
])
def test_out_of_range_items_are_refused_with_a_reason_and_nothing_is_replaced(bench, mutate, result):
    import dataclasses

    items = list(lake_items())
    assert upload(bench, items).type == mavlink.MAV_MISSION_ACCEPTED
    before = bench.vehicle.mission_service.missions[MissionType.MISSION]
    items[2] = dataclasses.replace(items[2], **mutate)
    ack = upload(bench, items)
    assert ack.type != mavlink.MAV_MISSION_ACCEPTED
    if result is not None:
        assert ack.type == result
    assert bench.receive("STATUSTEXT").text
    assert bench.vehicle.mission_service.missions[MissionType.MISSION] == before


def test_a_jump_to_a_missing_item_is_refused_at_the_end(bench):
    import dataclasses

    items = list(lake_items())
    jump = next(i for i, item in enumerate(items) if item.command == mavlink.MAV_CMD_DO_JUMP)
    items[jump] = dataclasses.replace(items[jump], param1=40.0)
    ack = upload(bench, items)
    assert ack.type != mavlink.MAV_MISSION_ACCEPTED
    assert "DO_JUMP" in bench.receive("STATUSTEXT").text


def test_clear_all_and_count_zero_clear(bench):
    upload(bench, lake_items())
    bench.send(mavlink.MAVLink_mission_clear_all_message(1, 1, 0))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert len(download(bench)) == 1  # home only
    upload(bench, lake_items())
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, 0, 0))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert not bench.vehicle.missions.has_mission


def test_fence_and_rally_lists_are_kept_apart(bench):
    from mission.items import MissionItem

    corners = [(43.9370, 11.4650), (43.9370, 11.4665), (43.9358, 11.4665), (43.9358, 11.4650)]
    fence = [MissionItem(seq=i, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                         param1=4, x=round(lat * 1e7), y=round(lon * 1e7), mission_type=MissionType.FENCE)
             for i, (lat, lon) in enumerate(corners)]
    rally = [MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=mavlink.MAV_CMD_NAV_RALLY_POINT,
                         x=round(43.9364 * 1e7), y=round(11.4655 * 1e7), mission_type=MissionType.RALLY)]
    upload(bench, lake_items())
    assert upload(bench, fence, mission_type=1).type == mavlink.MAV_MISSION_ACCEPTED
    assert upload(bench, rally, mission_type=2).type == mavlink.MAV_MISSION_ACCEPTED
    assert [m.x for m in download(bench, 1)] == [item.x for item in fence]
    assert len(download(bench, 2)) == 1
    assert len(download(bench, 0)) == len(lake_items())
    bench.send(mavlink.MAVLink_mission_clear_all_message(1, 1, 1))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert download(bench, 1) == [] and len(download(bench, 2)) == 1


def test_mission_persists_across_a_restart(tmp_path):
    bench = Bench(tmp_path)
    bench.run(1.0)
    upload(bench, lake_items())
    bench.close()
    again = Bench(tmp_path)
    try:
        assert again.vehicle.missions.has_mission
        assert len(again.vehicle.mission_service.missions[MissionType.MISSION]) == len(lake_items())
    finally:
        again.close()


def test_auto_without_mission_is_denied_with_a_statustext(bench):
    bench.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 10)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED
    assert "No Mission" in bench.receive("STATUSTEXT").text


def test_set_current_and_mission_current_stream(bench):
    upload(bench, lake_items())
    bench.send(mavlink.MAVLink_mission_set_current_message(1, 1, 3))
    current = bench.receive("MISSION_CURRENT", condition=lambda m: m.seq == 3)
    assert current is not None and current.total == len(lake_items()) - 1
    bench.command(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 2)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    bench.command(mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, 99)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_DENIED


def test_unsupported_mission_type_is_refused(bench):
    bench.send(mavlink.MAVLink_mission_request_list_message(1, 1, 7))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_UNSUPPORTED


def test_too_many_items_is_no_space(bench):
    bench.send(mavlink.MAVLink_mission_count_message(1, 1, mission_service.MAX_ITEMS + 1, 0))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_NO_SPACE


def test_save_waypoint_by_aux_function_appends_the_boat_position(bench):
    bench.command(mavlink.MAV_CMD_DO_AUX_FUNCTION, 7, 2)
    assert bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    bench.command(mavlink.MAV_CMD_DO_AUX_FUNCTION, 7, 2)
    bench.receive("COMMAND_ACK")
    mission = bench.vehicle.mission_service.missions[MissionType.MISSION]
    assert len(mission) == 3 and mission.items[2].command == mavlink.MAV_CMD_NAV_WAYPOINT
    assert mission.items[2].x == round(43.936445 * 1e7)
    assert "Saved waypoint #2" in [m.text for m in bench.drain() if m.get_type() == "STATUSTEXT"]
