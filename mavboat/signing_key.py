"""The signing key at rest: one file in the state directory, owner-only, replaced atomically.

The file holds the 32-byte key in hex and the signing timestamp when it was written (so that
a boat whose clock restarts behind never signs with an older timestamp than it once did):

    key=<64 hex digits>
    timestamp=<10 us ticks since 2015-01-01>

No file (or an empty one, left by a crash before the first key was written) means no key.
"""

from __future__ import annotations

import hashlib
import os
import secrets
from pathlib import Path
from typing import NamedTuple

from mavboat.link.signature import KEY_BYTES
from mission.store import atomic_write_bytes

KEY_FILE_NAME = "signing.key"
OWNER_ONLY = 0o600


class KeyFileError(Exception):
    """A key file that cannot be read; the message names the file and what is wrong."""


class StoredKey(NamedTuple):
    """A key read from its file, with the timestamp saved beside it."""

    key: bytes
    timestamp: int


def key_path(state_dir: Path) -> Path:
    """Where the key lives in ``state_dir``."""
    return Path(state_dir) / KEY_FILE_NAME


def key_from_passphrase(passphrase: str) -> bytes:
    """The key MAVProxy's ``signing setup`` / ``signing key`` derive: SHA-256 of the passphrase."""
    if not passphrase or not passphrase.isascii() or any(c.isspace() for c in passphrase):
        raise ValueError("a passphrase is printable ASCII without spaces (MAVProxy reads one word)")
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def random_passphrase() -> str:
    """A fresh passphrase with 256 bits of randomness (a guessable one is the practical attack)."""
    return secrets.token_urlsafe(32)


def load_key(state_dir: Path) -> StoredKey | None:
    """The key stored in ``state_dir``, or None; KeyFileError when the file is damaged or readable by others."""
    path = key_path(state_dir)
    try:
        text = path.read_text(encoding="ascii")
        mode = path.stat().st_mode & 0o777
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as exc:
        raise KeyFileError(f"{path}: cannot be read ({exc})") from None
    if not text.strip():
        return None
    if mode & 0o077:
        raise KeyFileError(f"{path}: readable by others (mode {mode:o}); chmod 600 it or set the key again")
    fields = dict(line.partition("=")[::2] for line in text.splitlines() if line.strip())
    try:
        key = bytes.fromhex(fields["key"])
        timestamp = int(fields.get("timestamp", "0"))
    except (KeyError, ValueError):
        raise KeyFileError(f"{path}: not a key file (expected key=<64 hex digits>)") from None
    if len(key) != KEY_BYTES or timestamp < 0:
        raise KeyFileError(f"{path}: the key must be {KEY_BYTES} bytes and the timestamp positive")
    return StoredKey(key, timestamp)


def save_key(state_dir: Path, key: bytes, timestamp: int) -> Path:
    """Store ``key`` in ``state_dir`` (mode 0600, atomically: a crash leaves the old key or the new one)."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"a signing key is {KEY_BYTES} bytes, not {len(key)}")
    path = key_path(state_dir)
    _make_private(path)
    atomic_write_bytes(path, f"key={key.hex()}\ntimestamp={timestamp}\n".encode("ascii"))
    return path


def remove_key(state_dir: Path) -> bool:
    """Forget the stored key; True when there was one."""
    try:
        key_path(state_dir).unlink()
    except FileNotFoundError:
        return False
    return True


def _make_private(path: Path) -> None:
    """Make ``path`` owner-only before it is replaced (the replacement keeps the old file's mode)."""
    try:
        os.chmod(path, OWNER_ONLY)
    except FileNotFoundError:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, OWNER_ONLY))
