"""``mavboat signing``: set, clear or show the boat's signing key in its state directory (boat not running).

``set`` takes a passphrase, or makes a random one and prints it: the key is SHA-256 of the
passphrase, as MAVProxy derives it, so ``signing key PASSPHRASE`` in MAVProxy (or the same
passphrase in QGroundControl) matches. ``show`` says whether a key is set, never the key.
"""

from __future__ import annotations

from pathlib import Path

from mavboat.link.signature import timestamp_now
from mavboat.params import ensure_dir
from mavboat.signing_key import KeyFileError, key_from_passphrase, load_key, random_passphrase, remove_key, save_key


class SigningCommandError(Exception):
    """A request the command cannot do; the message is what the user sees."""


def set_key(state_dir: Path, passphrase: str | None) -> str:
    """Store the key of ``passphrase`` (a random one when None); return what to tell the user."""
    made_up = passphrase is None
    phrase = random_passphrase() if made_up else passphrase
    try:
        key = key_from_passphrase(phrase)
    except ValueError as exc:
        raise SigningCommandError(f"signing set: {exc}") from None
    previous = _stored_timestamp(state_dir)
    path = save_key(ensure_dir(state_dir), key, max(previous, timestamp_now()))
    told = f"signing key stored in {path} (owner-only)"
    if made_up:
        told += f"\npassphrase (give it to the ground station, e.g. MAVProxy 'signing key ...'): {phrase}"
    return told


def clear_key(state_dir: Path) -> str:
    """Remove the stored key; return what to tell the user."""
    return "signing key removed" if remove_key(state_dir) else "no signing key was set"


def show_key(state_dir: Path) -> str:
    """Whether a key is set (and its file readable); never the key itself."""
    try:
        stored = load_key(state_dir)
    except KeyFileError as exc:
        raise SigningCommandError(str(exc)) from None
    return "signing key set" if stored is not None else "no signing key (the boat accepts unsigned messages)"


def _stored_timestamp(state_dir: Path) -> int:
    try:
        stored = load_key(state_dir)
    except KeyFileError:
        return 0
    return 0 if stored is None else stored.timestamp
