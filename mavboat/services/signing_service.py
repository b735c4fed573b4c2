"""The signing microservice: the key loaded at start, SETUP_SIGNING, and the counters on request.

SETUP_SIGNING sets the key (all zeros clears it) and stores it at once. While no key is set
it is taken only from a loopback link (a ground station on this machine, as MAVProxy's
``signing setup`` is used): over a radio, anyone could otherwise lock the owner out. Once a
key is set, only a SETUP_SIGNING that the gate accepts (signed with the current key, or
from an exempt loopback link) changes it. None is taken while armed (as ArduPilot refuses
it: a key changed under way can cut the ground station off). A key file that cannot be read locks the boat:
every message but the harmless ones is refused until ``mavboat signing`` sets or clears it.
``MAV_CMD_DO_SEND_BANNER`` answers with the counters in a STATUSTEXT (and the log).
"""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Callable

from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.link.signature import KEY_BYTES
from mavboat.link.signing import SigningGate
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.services.commands import ACCEPTED, CommandRequest, CommandResult, CommandService
from mavboat.services.statustext import StatusText
from mavboat.signing_key import KeyFileError, load_key, remove_key, save_key
from mavboat.mavlink import mavlink

logger = logging.getLogger(__name__)

PARAMS = (
    ParamSpec("SIGNING_LOCAL", ParamType.INT8, 0, 0, 1, "",
              "1 = a loopback link (127.0.0.1, ::1: this machine only) may send unsigned while a signing key is set"),
)
_CLEAR_KEY = bytes(KEY_BYTES)


class SigningService:
    """Owns the signing gate of the router, the stored key and the ground stations' requests about it."""

    def __init__(self, router: Router, state_dir: Path, params: ParamRegistry, commands: CommandService,
                 status: StatusText, armed: Callable[[], bool]) -> None:
        self._router, self._state_dir, self._status, self._armed = router, Path(state_dir), status, armed
        self.locked_reason: str | None = None
        try:
            stored = load_key(self._state_dir)
        except KeyFileError as exc:
            self.locked_reason = str(exc)
            stored = None
        self.gate = SigningGate(None, 0, lambda: bool(params["SIGNING_LOCAL"]))
        if self.locked_reason is not None:
            self.gate.set_key(os.urandom(KEY_BYTES))  # a key nobody has: fail closed
            status.critical(f"signing locked: {self.locked_reason}"[:200])
        elif stored is not None:
            self.gate.set_key(stored.key, stored.timestamp)
            logger.info("signing key loaded from %s", self._state_dir)
        router.gate = self.gate.check
        self.gate.sign_links(router.endpoints)
        router.subscribe("SETUP_SIGNING", self._on_setup_signing)
        commands.register(mavlink.MAV_CMD_DO_SEND_BANNER, self._on_banner)

    def _on_setup_signing(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        if self._armed():
            self._status.warning("SETUP_SIGNING refused: disarm first")
            return
        if not self.gate.enabled and not ep.is_loopback:
            self._status.warning("SETUP_SIGNING refused: only from this machine while no key is set")
            return
        key = bytes(msg.secret_key)
        try:
            if key == _CLEAR_KEY:
                remove_key(self._state_dir)
            else:
                save_key(self._state_dir, key, max(self.gate.timestamp, int(msg.initial_timestamp)))
        except OSError as exc:
            self._status.warning(f"signing key not stored, nothing changed: {exc.strerror or exc}"[:150])
            return
        self.locked_reason = None
        self.gate.set_key(None if key == _CLEAR_KEY else key, int(msg.initial_timestamp))
        self.gate.sign_links(self._router.endpoints)
        self._status.info("signing off" if key == _CLEAR_KEY else "signing key set")

    def _on_banner(self, request: CommandRequest) -> CommandResult:
        text = self.gate.counts().text()
        if self.locked_reason is not None:
            text = "locked, " + text
        self._status.info(text)
        return ACCEPTED
