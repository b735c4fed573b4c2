"""Run folders: named by UTC start, newest found, and every way of naming a log."""

import json
from datetime import datetime, timedelta, timezone

import pytest

from mavboat.logs.run_folder import (
    LogNotFoundError, create_run_folder, find_run_files, latest_run_folder, run_folder_name, run_folders,
)

START = datetime(2025, 6, 1, 16, 3, 22, tzinfo=timezone(timedelta(hours=2)))


def test_a_run_folder_is_named_by_its_utc_start_and_keeps_what_was_run(tmp_path):
    folder = create_run_folder(tmp_path / "logs", START, {"program": "test"})
    assert folder.name == "2025-06-01_14-03-22Z" == run_folder_name(START)
    assert json.loads((folder / "run.json").read_text()) == {"program": "test"}


def test_runs_in_the_same_second_get_suffixes_and_the_newest_is_found(tmp_path):
    names = [create_run_folder(tmp_path, START, {}).name for _ in range(11)]
    assert names[:3] == ["2025-06-01_14-03-22Z", "2025-06-01_14-03-22Z_2", "2025-06-01_14-03-22Z_3"]
    later = create_run_folder(tmp_path, START + timedelta(seconds=1), {})
    (tmp_path / "not-a-run").mkdir()
    assert run_folders(tmp_path)[-2].name == "2025-06-01_14-03-22Z_11"  # _11 after _2, not before it
    assert latest_run_folder(tmp_path) == later


def test_a_log_is_found_from_a_file_a_run_folder_a_folder_of_runs_or_the_state_dir(tmp_path):
    older = create_run_folder(tmp_path / "state" / "logs", START, {})
    newer = create_run_folder(tmp_path / "state" / "logs", START + timedelta(minutes=5), {})
    for folder in (older, newer):
        (folder / "telemetry-001.tlog").write_bytes(b"")
        (folder / "state-001.statelog").write_bytes(b"MAVBOAT-STATELOG\n")
    assert find_run_files(tmp_path / "state").folder == newer
    assert find_run_files(tmp_path / "state" / "logs").folder == newer
    files = find_run_files(older)
    assert [p.name for p in files.tlogs] == ["telemetry-001.tlog"]
    assert [p.name for p in files.state_logs] == ["state-001.statelog"]
    assert find_run_files(older / "telemetry-001.tlog").state_logs == ()
    assert find_run_files(older / "state-001.statelog").tlogs == ()
    foreign = tmp_path / "flight.tlog"
    foreign.write_bytes(b"")
    assert find_run_files(foreign).tlogs == (foreign,)


def test_nothing_to_read_is_a_clear_error(tmp_path):
    with pytest.raises(LogNotFoundError, match="no such file or folder"):
        find_run_files(tmp_path / "missing")
    with pytest.raises(LogNotFoundError, match="no .tlog or .statelog here"):
        find_run_files(tmp_path)
