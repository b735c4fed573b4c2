"""The fuzzing target: a real vehicle on an in-memory link, fed hostile datagrams, its invariants checked.

``FuzzTarget.feed(datagrams)`` hands datagrams to the vehicle's ground-station link and lets
it handle them (its sensors keep coming, 10 ms per ``step``); after each step ``check()``
lists in ``violations`` (and ``crashes``) every promise the boat broke:

* no crash: nothing raised out of the loop, no handler, task or command failed inside it
  (the router, the scheduler and the command service log those as errors);
* a list (mission, fence, rally) changed only when the vehicle sent MISSION_ACK ACCEPTED for
  it (or, for the mission, announced "Saved waypoint": DO_AUX_FUNCTION or the RC switch recorded
  the boat's position), and every list held validates;
* every parameter finite and within its declared range;
* outputs safe (rudder centred, motor stopped) whenever the boat is disarmed.

Used by the property tests, the coverage-guided fuzzer and ``benchmarks/fuzz.py``.
"""

from __future__ import annotations

import logging
import math
import struct
from collections.abc import Iterable
from pathlib import Path

from benchmarks.link_rig import LinkRig
from mavboat.link.emulator import Impairments
from mavboat.mavlink import mavlink
from mavboat.state import SAFE_OUTPUTS
from mission.errors import MissionError
from mission.items import MissionType
from mission.validation import validate_mission

FUZZ_SYSID, FUZZ_COMPID = 250, 200
_WATCHED_LOGGERS = ("mavboat.link.router", "mavboat.services.commands", "mavboat.scheduler")


class _FailureLog(logging.Handler):
    """Keeps the errors the vehicle logs when a handler, a command or a task fails."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.records: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.exc_info:
            text += f": {record.exc_info[0].__name__}: {record.exc_info[1]}"
        self.records.append(text)


def crc16(data: bytes, crc_extra: int) -> int:
    """CRC-16/MCRF4XX of ``data`` and the CRC_EXTRA byte, as MAVLink checks it."""
    crc = mavlink.x25crc(data)
    crc.accumulate(bytes([crc_extra]))
    return crc.crc


def frame_v2(msg_id: int, payload: bytes, seq: int, crc_extra: int, incompat: int = 0,
             sysid: int = FUZZ_SYSID, compid: int = FUZZ_COMPID) -> bytes:
    """A MAVLink 2 frame with a correct checksum around any payload of up to 255 bytes."""
    header = struct.pack("<BBBBBBHB", len(payload), incompat, 0, seq & 0xFF, sysid, compid,
                         msg_id & 0xFFFF, (msg_id >> 16) & 0xFF)
    return b"\xfd" + header + payload + struct.pack("<H", crc16(header + payload, crc_extra))


class FuzzTarget:
    """A vehicle, its ground-station link in memory, and the invariant checks."""

    def __init__(self, state_dir: Path) -> None:
        self.rig = LinkRig(state_dir, [(Impairments(), Impairments())], ground_ids=[FUZZ_SYSID])
        self.vehicle = self.rig.vehicle
        self._up = self.rig.links[0].up
        self.failures = _FailureLog()
        for name in _WATCHED_LOGGERS:
            watched = logging.getLogger(name)
            watched.addHandler(self.failures)
            if not watched.isEnabledFor(logging.ERROR):
                watched.setLevel(logging.ERROR)
        self._accepted: set[int] = set()
        self.vehicle.router.taps.append(self._on_message)
        self._lists = self._snapshot()
        self.datagrams = 0
        self.crashes: list[str] = []
        """Exceptions out of the loop, and failures logged inside it."""
        self.violations: list[str] = []
        """Broken invariants."""

    def _on_message(self, direction: str, ep, msg, frame) -> None:
        if direction != "out":
            return
        kind = msg.get_type()
        if kind == "MISSION_ACK" and msg.type == mavlink.MAV_MISSION_ACCEPTED:
            self._accepted.add(msg.mission_type)
        elif kind == "STATUSTEXT" and msg.text.startswith("Saved waypoint"):
            self._accepted.add(MissionType.MISSION)

    def _snapshot(self) -> dict[MissionType, object]:
        return dict(self.vehicle.mission_service.missions)

    def feed(self, datagrams: Iterable[bytes], per_step: int = 64) -> None:
        """Hand ``datagrams`` to the vehicle, ``per_step`` of them per 10 ms step; check after each step."""
        pending = 0
        for datagram in datagrams:
            self._up.put(datagram)
            self.datagrams += 1
            pending += 1
            if pending >= per_step:
                self.step()
                pending = 0
        if pending:
            self.step()

    def step(self) -> None:
        """One 10 ms step (sensors, tasks, the link drained to its limit), then the checks."""
        router = self.vehicle.router
        try:
            self.rig.step()
            while router.backlogged or self._up.in_flight:  # as select says: the link is readable
                router.poll()
        except Exception as exc:  # anything escaping the loop is the crash this looks for
            self.crashes.append(f"{type(exc).__name__}: {exc}")
        self.check()

    def check(self) -> None:
        """Add to ``crashes`` and ``violations`` what went wrong since the last check."""
        self.crashes += self.failures.records
        self.failures.records = []
        lists = self._snapshot()
        for mission_type, mission in lists.items():
            if mission is self._lists[mission_type]:
                continue
            if mission_type not in self._accepted:
                self.violations.append(f"{mission_type.name} replaced without MISSION_ACK ACCEPTED")
            if len(mission):
                try:
                    validate_mission(mission)
                except MissionError as error:
                    self.violations.append(f"{mission_type.name} held does not validate: {error.message}")
        self._lists, self._accepted = lists, set()
        params = self.vehicle.params
        for name in params.names():
            value, spec = params[name], params.spec(name)
            if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
                self.violations.append(f"parameter {name} = {value} outside [{spec.minimum}, {spec.maximum}]")
        last = getattr(self.rig.backend, "last", None)
        if last is not None and not last[1] and last[0] != SAFE_OUTPUTS:
            self.violations.append(f"outputs {last[0]} while disarmed")

    def close(self) -> None:
        """Stop watching the logs; outputs safe, links closed."""
        for name in _WATCHED_LOGGERS:
            logging.getLogger(name).removeHandler(self.failures)
        self.rig.close()
