"""The state log: round trip, numpy-only reading, damaged ends, rotation and the size bound."""

import json
import logging
import math

import numpy as np
import pytest

from mavboat.logs.segments import segment_paths
from mavboat.logs.state_log import ColumnSpec, StateLogError, StateLogWriter, read_state_log

COLUMNS = (
    ColumnSpec("time_s", "<f8", "s", "time"),
    ColumnSpec("flag", "|u1", "", "a flag"),
    ColumnSpec("yaw_rad", "<f4", "rad", "a heading"),
    ColumnSpec("seq", "<i2", "", "an item"),
    ColumnSpec("lat_deg", "<f8", "deg", "a latitude"),
)


def row(index: int) -> tuple:
    return (0.02 * index, index % 2, math.remainder(0.1 * index, 2 * math.pi), index - 3, 43.9 + 1e-7 * index)


def write_rows(directory, count, block_rows=4, **bounds):
    writer = StateLogWriter(directory, COLUMNS, {"run": "test"}, block_rows=block_rows, **bounds)
    for index in range(count):
        writer.append(row(index))
    writer.close()
    return writer


def test_rows_come_back_by_column_name_with_units_and_precision(tmp_path):
    write_rows(tmp_path, 10)
    log = read_state_log(segment_paths(tmp_path, "state", ".statelog"))
    assert len(log.rows) == 10 and log.problems == ()
    expected = np.array([row(i) for i in range(10)])
    assert np.array_equal(log.column("time_s"), expected[:, 0])
    assert np.array_equal(log.rows["flag"], expected[:, 1].astype(np.uint8))
    assert np.allclose(log.column("yaw_rad"), expected[:, 2], atol=3e-7)  # float32
    assert np.array_equal(log.rows["seq"], expected[:, 3].astype(np.int16))
    assert np.array_equal(log.column("lat_deg"), expected[:, 4])  # float64 keeps 1e-7 deg steps exactly
    assert log.unit("yaw_rad") == "rad" and log.meta == {"run": "test"}


def test_a_segment_reads_with_numpy_alone_as_its_docstring_says(tmp_path):
    write_rows(tmp_path, 9)
    (path,) = segment_paths(tmp_path, "state", ".statelog")
    with open(path, "rb") as f:
        assert f.read(17) == b"MAVBOAT-STATELOG\n"
        n = int.from_bytes(f.read(4), "little")
        schema = json.loads(f.read(n))
        dtype = np.dtype([(c["name"], c["dtype"]) for c in schema["columns"]])
        blocks = []
        while header := f.read(12):
            rows = int.from_bytes(header[4:8], "little")
            blocks.append(np.frombuffer(f.read(rows * dtype.itemsize), dtype))
    rows = np.concatenate(blocks)
    assert [len(b) for b in blocks] == [4, 4, 1]
    assert np.array_equal(rows["seq"], np.arange(9) - 3)
    assert {c["name"]: c["unit"] for c in schema["columns"]}["lat_deg"] == "deg"


def test_a_log_cut_inside_a_block_keeps_every_whole_block_and_warns(tmp_path, caplog):
    write_rows(tmp_path, 12)
    (path,) = segment_paths(tmp_path, "state", ".statelog")
    data = path.read_bytes()
    block_bytes = 12 + 4 * np.dtype([(c.name, c.dtype) for c in COLUMNS]).itemsize
    path.write_bytes(data[:-block_bytes // 2])
    with caplog.at_level(logging.WARNING):
        log = read_state_log(path)
    assert np.array_equal(log.column("time_s"), [row(i)[0] for i in range(8)])
    broken_at = len(data) - block_bytes
    assert log.problems == (f"{path.name}: truncated block ({block_bytes // 2 - 12} of {block_bytes - 12} bytes) "
                            f"at byte {broken_at}; read 8 rows up to there",)
    assert log.problems[0] in caplog.text


@pytest.mark.parametrize("damage, problem", [
    (lambda data, at: data[:at] + bytes(len(data) - at), "no block marker (damaged or zero-filled)"),
    (lambda data, at: data[:at + 20] + bytes([data[at + 20] ^ 0xFF]) + data[at + 21:], "block fails its CRC"),
])
def test_zero_filled_or_corrupted_blocks_end_the_reading_there(tmp_path, damage, problem):
    write_rows(tmp_path, 12)
    (path,) = segment_paths(tmp_path, "state", ".statelog")
    data = path.read_bytes()
    block_bytes = 12 + 4 * np.dtype([(c.name, c.dtype) for c in COLUMNS]).itemsize
    second_block = len(data) - 2 * block_bytes
    path.write_bytes(damage(data, second_block))
    log = read_state_log(path)
    assert len(log.rows) == 4
    assert log.problems == (f"{path.name}: {problem} at byte {second_block}; read 4 rows up to there",)


def test_segments_rotate_and_the_oldest_go_beyond_the_total_bound(tmp_path, caplog):
    with caplog.at_level(logging.WARNING):
        write_rows(tmp_path, 1000, max_segment_bytes=4096, max_total_bytes=3 * 4096)
    paths = segment_paths(tmp_path, "state", ".statelog")
    assert all(p.stat().st_size <= 4096 for p in paths)
    assert sum(p.stat().st_size for p in paths) <= 3 * 4096
    assert paths[0].name != "state-001.statelog" and "deleted to keep the log under" in caplog.text
    log = read_state_log(paths)
    times = log.column("time_s")
    assert np.array_equal(times, [row(i)[0] for i in range(1000 - len(times), 1000)])  # the newest rows, in order
    # each segment has the schema: the last one reads alone and carries on where the one before stopped
    before, last = read_state_log(paths[-2]), read_state_log(paths[-1])
    assert last.problems == () and last.column("time_s")[0] == pytest.approx(before.column("time_s")[-1] + 0.02)


def test_a_row_of_the_wrong_width_is_refused_with_the_counts(tmp_path):
    writer = StateLogWriter(tmp_path, COLUMNS, {})
    with pytest.raises(ValueError, match="row of 4 values does not fit the schema's 5 numbers"):
        writer.append((1.0, 2.0, 3.0, 4.0))


def test_a_file_that_is_not_a_state_log_is_named_in_the_error(tmp_path):
    path = tmp_path / "state-001.statelog"
    path.write_bytes(b"hello")
    with pytest.raises(StateLogError, match="state-001.statelog: not a mavboat state log"):
        read_state_log(path)
