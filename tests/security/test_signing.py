"""Signing on the boat: SETUP_SIGNING, the key at rest, and what is refused once a key is set."""

from __future__ import annotations

import os
import stat

import pytest

from mavboat.link.sequence import SequenceFilter
from mavboat.link.signature import KEY_BYTES, signature_fields, tag_matches, timestamp_now
from mavboat.mavlink import mavlink
from mavboat.modes import ModeNumber
from mission.items import MissionType
from mavboat.signing_key import key_from_passphrase, key_path, load_key, save_key
from tests.mavboat.harness import Bench
from tests.security.frames import Sender, arm, mavlink1_frame, set_mode, setup_signing

KEY = key_from_passphrase("correct-horse-battery-staple")
OTHER_KEY = key_from_passphrase("not-the-key")


@pytest.fixture
def bench(tmp_path):
    b = Bench(tmp_path)
    yield b
    b.close()


@pytest.fixture
def signed_bench(tmp_path):
    """A boat with KEY set by SETUP_SIGNING from the (loopback) ground station."""
    b = Bench(tmp_path)
    b.send(setup_signing(KEY))
    yield b
    b.close()


def send_raw(bench: Bench, frame: bytes) -> None:
    bench.gcs.write(frame)
    bench.pump()


def refused(bench: Bench, reason: str) -> int:
    return bench.vehicle.signing.gate.counts().rejected.get(reason, 0)


def test_setup_signing_from_this_machine_stores_the_key_owner_only(signed_bench, tmp_path):
    stored = load_key(tmp_path)
    assert stored is not None and stored.key == KEY
    assert stat.S_IMODE(os.stat(key_path(tmp_path)).st_mode) == 0o600
    text = signed_bench.receive("STATUSTEXT", condition=lambda m: "signing key set" in m.text)
    assert text is not None


def test_every_frame_sent_is_signed_with_the_key_once_set(signed_bench):
    signed_bench.run(1.0)
    frames = [m.get_msgbuf() for m in signed_bench.drain() if m.get_type() in ("HEARTBEAT", "SYS_STATUS")]
    assert frames and all(f[2] & 1 and tag_matches(KEY, f) for f in frames)
    stamps = [signature_fields(f).timestamp for f in frames]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)


def test_unsigned_command_is_refused_counted_and_not_acted_upon(signed_bench):
    signed_bench.send(set_mode(ModeNumber.HOLD))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    assert signed_bench.receive("COMMAND_ACK", timeout_s=0.2) is None
    assert refused(signed_bench, "unsigned") == 1


def test_command_signed_with_the_key_is_obeyed(signed_bench):
    send_raw(signed_bench, Sender(KEY, follows=signed_bench.gcs.mav).frame(set_mode(ModeNumber.HOLD)))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.HOLD
    assert signed_bench.receive("COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED


def test_command_signed_with_another_key_is_refused_as_forged(signed_bench):
    send_raw(signed_bench, Sender(OTHER_KEY, follows=signed_bench.gcs.mav).frame(set_mode(ModeNumber.HOLD)))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    assert refused(signed_bench, "bad signature") == 1


def test_replayed_frame_is_refused_once_its_number_is_forgotten_too(signed_bench):
    wall = [0.0]
    signed_bench.router.sequences = SequenceFilter(clock=lambda: wall[0])
    sender = Sender(KEY, follows=signed_bench.gcs.mav)
    to_hold = sender.frame(set_mode(ModeNumber.HOLD))
    send_raw(signed_bench, to_hold)
    send_raw(signed_bench, sender.frame(set_mode(ModeNumber.MANUAL)))
    send_raw(signed_bench, to_hold)  # at once: a late copy, by its frame number
    assert signed_bench.router.sequences.counts.late == 1
    wall[0] += 60.0
    send_raw(signed_bench, to_hold)  # a minute on: a replay, by its signature's timestamp
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    assert refused(signed_bench, "replay") == 1


def test_new_stream_a_minute_behind_is_refused_as_stale(signed_bench):
    old = Sender(KEY, link_id=7, timestamp=timestamp_now() - 120 * 100_000, follows=signed_bench.gcs.mav)
    send_raw(signed_bench, old.frame(set_mode(ModeNumber.HOLD)))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    assert refused(signed_bench, "stale") == 1


def test_forged_far_future_timestamp_does_not_lock_the_stream_out(signed_bench):
    forged = Sender(OTHER_KEY, timestamp=timestamp_now() + 10**12, follows=signed_bench.gcs.mav)
    send_raw(signed_bench, forged.frame(set_mode(ModeNumber.HOLD)))
    send_raw(signed_bench, Sender(KEY, follows=signed_bench.gcs.mav).frame(set_mode(ModeNumber.HOLD)))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.HOLD


def test_mavlink1_command_is_refused(signed_bench):
    send_raw(signed_bench, mavlink1_frame(mavlink.MAV_CMD_DO_SET_MODE, 1, ModeNumber.HOLD))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    assert refused(signed_bench, "mavlink1") == 1


def test_unsigned_mission_messages_start_nothing_and_clear_nothing(signed_bench):
    signed_bench.send(mavlink.MAVLink_mission_count_message(1, 1, 3, 0))
    signed_bench.send(mavlink.MAVLink_mission_clear_all_message(1, 1, 0))
    assert signed_bench.receive(("MISSION_REQUEST_INT", "MISSION_ACK"), timeout_s=0.3) is None
    assert refused(signed_bench, "unsigned") == 2


def test_unsigned_heartbeat_is_harmless_it_does_not_keep_the_link_failsafe_fed(signed_bench):
    before = signed_bench.vehicle.failsafes.last_gcs_heartbeat_s
    signed_bench.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, 8, 0, 0, 0, 3))
    assert signed_bench.vehicle.failsafes.last_gcs_heartbeat_s == before
    assert signed_bench.vehicle.signing.gate.counts().harmless == 1


def test_loopback_link_is_exempt_only_when_the_parameter_says_so(signed_bench):
    signed_bench.send(set_mode(ModeNumber.HOLD))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.MANUAL
    signed_bench.vehicle.params.set("SIGNING_LOCAL", 1)
    signed_bench.send(set_mode(ModeNumber.HOLD))
    assert signed_bench.vehicle.state.mode.number == ModeNumber.HOLD


def test_setup_signing_is_refused_from_a_link_others_can_reach_while_no_key_is_set(tmp_path):
    from mavboat.link.endpoint import Endpoint
    from mavboat.link.router import Router
    from mavboat.vehicle import Vehicle, VehicleConfig
    from mavboat.clock import SimClock
    from mavboat.mavlink import DIALECT, mavutil
    from tests.mavboat.harness import FakeBackend

    endpoint = Endpoint.open("udpin:0.0.0.0:0", 1, 1, 0, allow_any_port=True)
    vehicle = Vehicle(VehicleConfig(state_dir=tmp_path), SimClock(), FakeBackend(), Router([endpoint], 1, 1))
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{endpoint.local_port}", source_system=255, dialect=DIALECT)
    try:
        gcs.mav.send(setup_signing(KEY))
        import time
        time.sleep(0.01)
        vehicle.router.poll()
        assert not vehicle.signing.gate.enabled and load_key(tmp_path) is None
    finally:
        vehicle.close()
        gcs.close()


def test_key_is_changed_or_cleared_only_by_a_signed_setup_signing(signed_bench, tmp_path):
    signed_bench.send(setup_signing(OTHER_KEY))
    assert load_key(tmp_path).key == KEY
    send_raw(signed_bench, Sender(KEY, follows=signed_bench.gcs.mav).frame(setup_signing(bytes(KEY_BYTES))))
    assert load_key(tmp_path) is None and not signed_bench.vehicle.signing.gate.enabled


def test_key_is_loaded_at_start(tmp_path):
    save_key(tmp_path, KEY, timestamp_now())
    bench = Bench(tmp_path)
    try:
        bench.send(set_mode(ModeNumber.HOLD))
        assert bench.vehicle.state.mode.number == ModeNumber.MANUAL
        send_raw(bench, Sender(KEY, follows=bench.gcs.mav).frame(set_mode(ModeNumber.HOLD)))
        assert bench.vehicle.state.mode.number == ModeNumber.HOLD
    finally:
        bench.close()


def test_damaged_key_file_locks_the_boat_and_is_kept(tmp_path):
    path = key_path(tmp_path)
    path.write_text("key=not-hex\n")
    os.chmod(path, 0o600)
    bench = Bench(tmp_path)
    try:
        bench.send(set_mode(ModeNumber.HOLD))
        assert bench.vehicle.state.mode.number == ModeNumber.MANUAL
        assert bench.vehicle.signing.locked_reason and path.read_text() == "key=not-hex\n"
    finally:
        bench.close()


def test_send_banner_reports_the_counters_by_reason(signed_bench):
    signed_bench.send(arm())
    send_raw(signed_bench, Sender(KEY, follows=signed_bench.gcs.mav).frame(
        mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_DO_SEND_BANNER, 0, 0, 0, 0, 0, 0, 0, 0)))
    text = signed_bench.receive("STATUSTEXT", condition=lambda m: "refused" in m.text)
    assert text is not None and "signing on" in text.text
    assert not signed_bench.vehicle.state.armed


def test_setup_signing_is_refused_while_armed(bench, tmp_path):
    bench.vehicle.state.armed = True  # as after an arm: the key must not change under way
    bench.send(setup_signing(KEY))
    assert load_key(tmp_path) is None and not bench.vehicle.signing.gate.enabled


def test_pymavlink_with_the_key_verifies_the_boat_and_is_obeyed(signed_bench):
    signed_bench.gcs.setup_signing(KEY, sign_outgoing=True)
    signed_bench.drain()
    signed_bench.run(1.0)
    assert signed_bench.receive("HEARTBEAT") is not None
    signing = signed_bench.gcs.mav.signing
    assert signing.goodsig_count > 0 and signing.badsig_count == 0  # pymavlink's own check of our tags
    signed_bench.send(set_mode(ModeNumber.HOLD))  # signed by pymavlink
    assert signed_bench.vehicle.state.mode.number == ModeNumber.HOLD


def signed_upload(bench: Bench, sender: Sender, count: int = 3) -> None:
    """A small mission uploaded with signed frames (home and two waypoints off Lake Vicchio's shore)."""
    send_raw(bench, sender.frame(mavlink.MAVLink_mission_count_message(1, 1, count, 0)))
    for _ in range(count):
        request = bench.receive("MISSION_REQUEST_INT")
        seq = request.seq
        send_raw(bench, sender.frame(mavlink.MAVLink_mission_item_int_message(
            1, 1, seq, 3 if seq else 0, 16, 0, 1, 0, 2, 0, 0, 439364450 + 100 * seq, 114654000, 0, 0)))
    assert bench.receive("MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED


@pytest.mark.parametrize("attack", ["unsigned", "forged", "replayed", "mavlink1"])
def test_a_mission_clear_that_is_not_signed_now_with_the_key_clears_nothing(signed_bench, attack):
    from pymavlink.dialects.v10 import ardupilotmega as mavlink1

    wall = [0.0]
    signed_bench.router.sequences = SequenceFilter(clock=lambda: wall[0])
    sender = Sender(KEY, follows=signed_bench.gcs.mav)
    clear = mavlink.MAVLink_mission_clear_all_message(1, 1, 0)
    captured = sender.frame(clear)
    send_raw(signed_bench, captured)  # heard by an attacker on the way
    signed_upload(signed_bench, sender)
    service = signed_bench.vehicle.mission_service
    uploaded = service.missions[MissionType.MISSION]
    wall[0] += 60.0  # the frame numbers forgotten: only the signature stands in the way
    if attack == "unsigned":
        signed_bench.send(clear)
    elif attack == "forged":
        send_raw(signed_bench, Sender(OTHER_KEY, follows=signed_bench.gcs.mav).frame(clear))
    elif attack == "replayed":
        send_raw(signed_bench, captured)
    else:
        mav1 = mavlink1.MAVLink(None, srcSystem=254, srcComponent=190)
        send_raw(signed_bench, bytes(mavlink1.MAVLink_mission_clear_all_message(1, 1).pack(mav1)))
    assert service.missions[MissionType.MISSION] is uploaded and len(uploaded) == 3
    reason = {"unsigned": "unsigned", "forged": "bad signature", "replayed": "replay", "mavlink1": "mavlink1"}[attack]
    assert refused(signed_bench, reason) == 1
