"""The tlog: written as pymavlink reads it, read back by mavboat up to where it breaks."""

import logging
import os
import struct

import pytest

from mavboat.logs.segments import SegmentedFile
from mavboat.logs.tlog import LINK_GROUND_STATION, LINK_SENT, TlogWriter
from sitl.tlog import LINK_HIL, LINK_TRUTH
from mavboat.logs.tlog_reader import iter_tlog
from mavboat.mavlink import DIALECT, mavlink, mavutil

ANCHOR_UNIX_S = 1_750_000_000.0


class Clock:
    def __init__(self) -> None:
        self.now_s = 0.0


def messages():
    """A heartbeat, an attitude, a HIL sensor frame and a truth message, each with its link bits."""
    return [
        (mavlink.MAVLink_heartbeat_message(11, 3, 81, 10, 4, 3), LINK_SENT),
        (mavlink.MAVLink_attitude_message(1234, 0.1, -0.2, 2.5, 0.01, 0.02, 0.03), LINK_SENT),
        (mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), LINK_GROUND_STATION),
        (mavlink.MAVLink_hil_sensor_message(10_000, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.01, 0.4, 1013.0, 0.0,
                                            0.0, 20.0, 0x1FFF, 0), LINK_HIL),
        (mavlink.MAVLink_hil_state_quaternion_message(10_000, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.1, 439364450,
                                                      114654000, 0, 100, -50, 0, 150, 150, 0, 0, -1000), LINK_TRUTH),
    ]


def packed_length(msg) -> int:
    """Bytes of ``msg`` as a MAVLink 2 packet."""
    return len(msg.pack(mavlink.MAVLink(None, 1, 1)))


def write(path_dir, clock=None, items=None, **writer_args):
    clock = clock or Clock()
    files = SegmentedFile(path_dir, "telemetry", ".tlog")
    writer = TlogWriter(files, lambda: ANCHOR_UNIX_S + clock.now_s, **writer_args)
    for index, (msg, link) in enumerate(items or messages()):
        clock.now_s = 0.02 * index
        writer.record(msg, link)
    writer.close()
    return files.path


def test_pymavlinks_reader_gets_every_message_with_its_time_and_link(tmp_path):
    path = write(tmp_path)
    log = mavutil.mavlink_connection(str(path), dialect=DIALECT)
    read = []
    while (msg := log.recv_msg()) is not None:
        read.append(msg)
    expected = messages()
    assert [m.get_type() for m in read] == [m.get_type() for m, _ in expected]
    assert [m._link for m in read] == [link for _, link in expected]
    for index, msg in enumerate(read):
        # microseconds with the two link bits: within 4 us of anchor + vehicle time
        assert msg._timestamp == pytest.approx(ANCHOR_UNIX_S + 0.02 * index, abs=4e-6)
    assert read[1].yaw == pytest.approx(2.5)
    assert read[4].lat == 439364450


def test_mavboat_reader_agrees_with_pymavlink_and_filters_by_type(tmp_path):
    path = write(tmp_path)
    records = list(iter_tlog(path))
    assert [(r.msg.get_type(), r.link) for r in records] == [(m.get_type(), link) for m, link in messages()]
    only = list(iter_tlog(path, types=("ATTITUDE", "HIL_STATE_QUATERNION")))
    assert [r.msg.get_type() for r in only] == ["ATTITUDE", "HIL_STATE_QUATERNION"]
    assert only[0].unix_time_s == pytest.approx(ANCHOR_UNIX_S + 0.02, abs=4e-6)


def test_a_truncated_tlog_is_read_up_to_where_it_breaks_with_a_warning(tmp_path, caplog):
    path = write(tmp_path)
    data = path.read_bytes()
    record_starts = [r.unix_time_s for r in iter_tlog(path)]
    assert len(record_starts) == 5
    cut = len(data) - 7  # inside the last record's frame
    path.write_bytes(data[:cut])
    problems: list[str] = []
    with caplog.at_level(logging.WARNING):
        read = list(iter_tlog(path, problems=problems))
    assert [r.msg.get_type() for r in read] == [m.get_type() for m, _ in messages()[:4]]
    last_start = len(data) - (8 + packed_length(messages()[4][0]))
    assert problems == [f"{path.name}: truncated at byte {last_start} of {cut}: the last record is incomplete; "
                        f"read 4 messages up to there"]
    assert problems[0] in caplog.text


def test_damaged_bytes_in_the_middle_are_skipped_and_reading_goes_on(tmp_path):
    path = write(tmp_path)
    data = bytearray(path.read_bytes())
    first = 8 + packed_length(messages()[0][0])
    second_end = first + 8 + packed_length(messages()[1][0])
    data[first + 8:first + 12] = b"\x00\x13\x37\x00"  # the second record's frame start destroyed
    path.write_bytes(bytes(data))
    problems: list[str] = []
    read = [r.msg.get_type() for r in iter_tlog(path, problems=problems)]
    assert read == ["HEARTBEAT", "HEARTBEAT", "HIL_SENSOR", "HIL_STATE_QUATERNION"]
    assert problems == [f"{path.name}: {second_end - first} bytes of damaged data skipped at byte {first}"]


def test_the_signing_key_never_reaches_the_log(tmp_path):
    secret = list(range(1, 33))
    path = write(tmp_path, items=[(mavlink.MAVLink_setup_signing_message(1, 1, secret, 123456), LINK_GROUND_STATION)])
    (record,) = list(iter_tlog(path))
    assert list(record.msg.secret_key) == [0xFF] * 32
    assert record.msg.initial_timestamp == 123456
    assert bytes(secret) not in path.read_bytes()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (a device that is always full)")
def test_a_write_error_stops_the_log_without_stopping_the_caller(tmp_path, caplog):
    # The first segment is /dev/full: every write to it fails with ENOSPC, as on a full card.
    (tmp_path / "telemetry-001.tlog").symlink_to("/dev/full")
    files = SegmentedFile(tmp_path, "telemetry", ".tlog")
    writer = TlogWriter(files, lambda: ANCHOR_UNIX_S, flush_bytes=1)
    with caplog.at_level(logging.ERROR):
        writer.record(messages()[0][0], LINK_SENT)
        writer.record(messages()[1][0], LINK_SENT)
    assert files.failed
    assert caplog.text.count("write failed (No space left on device)") == 1


def test_record_layout_is_a_big_endian_microsecond_stamp_then_the_packet(tmp_path):
    msg, link = messages()[0]
    path = write(tmp_path, items=[(msg, link)])
    data = path.read_bytes()
    (usec,) = struct.unpack(">Q", data[:8])
    assert usec == (int(ANCHOR_UNIX_S * 1e6) & ~3) | LINK_SENT
    assert data[8:] == bytes(msg.get_msgbuf())
    assert len(data) == 8 + packed_length(msg)
