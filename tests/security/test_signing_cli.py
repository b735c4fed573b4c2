"""``mavboat signing``: the key set, shown and cleared in the state directory, owner-only."""

import os
import stat

from mavboat.cli import main
from mavboat.signing_key import key_from_passphrase, key_path, load_key


def test_signing_set_with_a_passphrase_stores_the_mavproxy_key_owner_only(tmp_path, capsys):
    assert main(["signing", "set", "lake-vicchio-2026", "--state-dir", str(tmp_path)]) == 0
    assert load_key(tmp_path).key == key_from_passphrase("lake-vicchio-2026")
    assert stat.S_IMODE(os.stat(key_path(tmp_path)).st_mode) == 0o600
    assert "lake-vicchio-2026" not in capsys.readouterr().out


def test_signing_set_without_a_passphrase_prints_a_random_one_that_gives_the_key(tmp_path, capsys):
    assert main(["signing", "set", "--state-dir", str(tmp_path)]) == 0
    phrase = capsys.readouterr().out.rsplit(": ", 1)[1].strip()
    assert len(phrase) >= 40 and load_key(tmp_path).key == key_from_passphrase(phrase)


def test_signing_clear_removes_the_key_and_show_says_so(tmp_path, capsys):
    main(["signing", "set", "abc", "--state-dir", str(tmp_path)])
    assert main(["signing", "clear", "--state-dir", str(tmp_path)]) == 0
    assert main(["signing", "show", "--state-dir", str(tmp_path)]) == 0
    assert load_key(tmp_path) is None and "no signing key" in capsys.readouterr().out


def test_passphrase_with_a_space_is_a_usage_error_and_keeps_the_old_key(tmp_path, capsys):
    main(["signing", "set", "first", "--state-dir", str(tmp_path)])
    assert main(["signing", "set", "two words", "--state-dir", str(tmp_path)]) == 2
    assert load_key(tmp_path).key == key_from_passphrase("first")
    assert "passphrase" in capsys.readouterr().err


def test_show_names_a_key_file_readable_by_others(tmp_path, capsys):
    main(["signing", "set", "abc", "--state-dir", str(tmp_path)])
    os.chmod(key_path(tmp_path), 0o644)
    assert main(["signing", "show", "--state-dir", str(tmp_path)]) == 2
    assert "readable by others" in capsys.readouterr().err
