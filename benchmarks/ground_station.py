"""A ground station's side of the MAVLink transfers, with the retries QGC, MAVSDK and MAVProxy make.

Every operation is a generator: each ``yield`` lets the link rig move on one step, and the
operation reads what arrived (``GroundStation.inbox``) and re-sends what went unanswered:

* mission upload: MISSION_COUNT again until the first request, the last item again when
  nothing follows it (as MAVSDK does; it also recovers a lost final ACK);
* mission download: MISSION_REQUEST_LIST, then each MISSION_REQUEST_INT, again on silence;
* parameter list: PARAM_REQUEST_LIST, then the missing indices one PARAM_REQUEST_READ each
  (as QGC does); parameter set: PARAM_SET again until the echo; commands: COMMAND_LONG again
  with ``confirmation`` counting up (as MAVSDK does), until the COMMAND_ACK; a mode change until
  the HEARTBEAT shows it (as QGC does).

``RetryPolicy`` says when: after ``timeout_s`` without an answer (the mission protocol's 250 ms
per item), giving up after ``give_up_s`` without progress (in an upload, without a request
from the vehicle, which decides when to give up), or, like QGC and MAVSDK, after
``max_tries`` sends of one message.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

from mavboat.mavlink import mavlink
from mission.items import MissionItem

Operation = Generator[None, None, object]
T = TypeVar("T")
VEHICLE = (1, 1)


class TransferFailed(Exception):
    """A transfer the ground station gave up, or that the vehicle refused; the message says which."""


@dataclass(frozen=True)
class RetryPolicy:
    """When a ground station sends again and when it gives up."""

    timeout_s: float = 0.25
    give_up_s: float = 5.0
    max_tries: int | None = None


@dataclass
class GroundStation:
    """One ground station on one link (a pymavlink connection), at 1 Hz HEARTBEAT."""

    conn: object
    clock: Callable[[], float]
    retry: RetryPolicy = RetryPolicy()
    inbox: list = field(default_factory=list)
    """What arrived from the vehicle in the last step."""
    latest: dict = field(default_factory=dict)
    """The newest message of each type from the vehicle."""
    sends: int = 0
    resends: int = 0
    _next_heartbeat_s: float = 0.0

    @property
    def ids(self) -> tuple[int, int]:
        """This ground station's system and component id."""
        return self.conn.mav.srcSystem, self.conn.mav.srcComponent

    def step(self) -> None:
        """Read what arrived; send the HEARTBEAT when due."""
        self.inbox = []
        while (msg := self.conn.recv_msg()) is not None:
            if msg.get_type() == "BAD_DATA" or (msg.get_srcSystem(), msg.get_srcComponent()) != VEHICLE:
                continue
            self.inbox.append(msg)
            self.latest[msg.get_type()] = msg
        if self.clock() >= self._next_heartbeat_s:
            self._next_heartbeat_s = self.clock() + 1.0
            self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def send(self, msg) -> None:
        """Send ``msg`` to the vehicle."""
        self.sends += 1
        self.conn.mav.send(msg)

    def addressed(self, msg) -> bool:
        """True when ``msg`` is addressed to this ground station."""
        return (msg.target_system, msg.target_component) == self.ids

    # ------------------------------------------------------------------ one exchange
    def exchange(self, make: Callable[[int], object], answer: Callable[[object], T | None], what: str) -> Generator[None, None, T]:
        """Send ``make(try_number)`` until ``answer(msg)`` gives a value for a message received; return it."""
        start = last = self.clock()
        tries = 1
        self.send(make(0))
        while True:
            yield
            for msg in self.inbox:
                value = answer(msg)
                if value is not None:
                    return value
            now = self.clock()
            if now - start >= self.retry.give_up_s or (self.retry.max_tries and tries >= self.retry.max_tries
                                                       and now - last >= self.retry.timeout_s):
                raise TransferFailed(f"{what}: no answer after {tries} tries")
            if now - last >= self.retry.timeout_s:
                tries, last = tries + 1, now
                self.resends += 1
                self.send(make(tries - 1))

    # ------------------------------------------------------------------ missions
    def upload_mission(self, items: Sequence[MissionItem], mission_type: int = 0) -> Operation:
        """Upload ``items`` (seq 0 = home); return when the vehicle ACCEPTs, TransferFailed otherwise."""
        count = mavlink.MAVLink_mission_count_message(*VEHICLE, len(items), mission_type)
        last_sent, sent_last_item = count, False
        last_send_s = last_progress_s = self.clock()
        tries, highest = 1, -1
        self.send(count)
        while True:
            yield
            now = self.clock()
            for msg in self.inbox:
                kind = msg.get_type()
                if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and self.addressed(msg) \
                        and msg.mission_type == mission_type and 0 <= msg.seq < len(items):
                    last_progress_s = now  # the vehicle drives the upload: while it asks, it is alive
                    if msg.seq > highest:
                        highest, tries = msg.seq, 0
                    last_sent = _item_message(items[msg.seq], mission_type)
                    sent_last_item = sent_last_item or msg.seq == len(items) - 1
                    self.send(last_sent)
                    last_send_s, tries = now, tries + 1
                elif kind == "MISSION_ACK" and self.addressed(msg) and msg.mission_type == mission_type:
                    if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                        raise TransferFailed(f"upload refused: MAV_MISSION_RESULT {msg.type}")
                    if sent_last_item or not items:
                        return msg.type
            if now - last_progress_s >= self.retry.give_up_s or (
                    self.retry.max_tries and tries >= self.retry.max_tries and now - last_send_s >= self.retry.timeout_s):
                raise TransferFailed(f"upload: no progress after item {highest}")
            if now - last_send_s >= self.retry.timeout_s:
                self.resends += 1
                self.send(last_sent)
                last_send_s, tries = now, tries + 1

    def download_mission(self, mission_type: int = 0) -> Operation:
        """The vehicle's list of ``mission_type`` (seq 0 = home for a mission), item by item."""
        count = yield from self.exchange(
            lambda _: mavlink.MAVLink_mission_request_list_message(*VEHICLE, mission_type),
            lambda m: m.count if m.get_type() == "MISSION_COUNT" and self.addressed(m)
            and m.mission_type == mission_type else None, "MISSION_COUNT")
        items = []
        for seq in range(count):
            item = yield from self.exchange(
                lambda _, seq=seq: mavlink.MAVLink_mission_request_int_message(*VEHICLE, seq, mission_type),
                lambda m, seq=seq: m if m.get_type() == "MISSION_ITEM_INT" and self.addressed(m)
                and m.seq == seq and m.mission_type == mission_type else None, f"MISSION_ITEM_INT {seq}")
            items.append(item)
        self.send(mavlink.MAVLink_mission_ack_message(*VEHICLE, mavlink.MAV_MISSION_ACCEPTED, mission_type))
        return items

    # ------------------------------------------------------------------ parameters, commands
    def fetch_parameters(self) -> Operation:
        """Every parameter, name -> value: the list, then each missing index read on its own."""
        values: dict[int, tuple[str, float]] = {}
        total: int | None = None
        self.send(mavlink.MAVLink_param_request_list_message(*VEHICLE))
        last_value_s = last_ask_s = start_s = self.clock()
        while True:
            yield
            now = self.clock()
            for msg in self.inbox:
                if msg.get_type() == "PARAM_VALUE" and 0 <= msg.param_index < 65535:
                    total = msg.param_count
                    if msg.param_index not in values:
                        last_value_s = now
                    values[msg.param_index] = (msg.param_id, msg.param_value)
            if total is not None and len(values) >= total:
                return {name: value for name, value in values.values()}
            if now - last_value_s >= self.retry.give_up_s:
                raise TransferFailed(f"parameters: {len(values)} of {total} after {now - start_s:.1f} s")
            if min(now - last_value_s, now - last_ask_s) >= self.retry.timeout_s:
                self.resends += 1
                last_ask_s = now
                if total is None:
                    self.send(mavlink.MAVLink_param_request_list_message(*VEHICLE))
                else:
                    for index in [i for i in range(total) if i not in values][:10]:
                        self.send(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"", index))

    def set_parameter(self, name: str, value: float, param_type: int = mavlink.MAV_PARAM_TYPE_REAL32) -> Operation:
        """PARAM_SET until the vehicle echoes ``name``; return the value it echoed."""
        return (yield from self.exchange(
            lambda _: mavlink.MAVLink_param_set_message(*VEHICLE, name.encode(), value, param_type),
            lambda m: m.param_value if m.get_type() == "PARAM_VALUE" and m.param_id == name
            and math.isclose(m.param_value, value, rel_tol=1e-6, abs_tol=1e-6) else None, f"PARAM_SET {name}"))

    def command(self, command: int, *params: float) -> Operation:
        """COMMAND_LONG until its COMMAND_ACK; return the MAV_RESULT."""
        values = list(params) + [0.0] * (7 - len(params))
        return (yield from self.exchange(
            lambda tries: mavlink.MAVLink_command_long_message(*VEHICLE, command, min(tries, 255), *values),
            lambda m: m.result if m.get_type() == "COMMAND_ACK" and m.command == command and self.addressed(m)
            else None, f"command {command}"))


    def set_mode(self, number: int) -> Operation:
        """DO_SET_MODE until a HEARTBEAT shows the mode, as QGC checks it (a COMMAND_ACK names no request:
        a late copy of the last one's would pass for this one's)."""
        return (yield from self.exchange(
            lambda tries: mavlink.MAVLink_command_long_message(
                *VEHICLE, mavlink.MAV_CMD_DO_SET_MODE, min(tries, 255), mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                number, 0, 0, 0, 0, 0),
            lambda m: m.custom_mode if m.get_type() == "HEARTBEAT" and m.custom_mode == number else None,
            f"mode {number}"))


def _item_message(item: MissionItem, mission_type: int):
    return mavlink.MAVLink_mission_item_int_message(
        *VEHICLE, item.seq, item.frame, item.command, int(item.seq == 0), int(item.autocontinue),
        item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z, mission_type)


def drive(step: Callable[[], None], stations: Sequence[GroundStation], operations: Sequence[Operation],
          limit_s: float, clock: Callable[[], float]) -> list[object]:
    """Step until every operation has ended; their results in order (a TransferFailed as its value).

    ``step`` moves the rig on; every station reads each step. Past ``limit_s`` the ones still
    running end as TransferFailed.
    """
    results: list[object] = [None] * len(operations)
    running = dict(enumerate(operations))
    deadline = clock() + limit_s
    while running:
        if clock() > deadline:
            for index in running:
                results[index] = TransferFailed(f"not finished within {limit_s:g} s")
            break
        step()
        for station in stations:
            station.step()
        for index, operation in list(running.items()):
            try:
                next(operation)
            except StopIteration as done:
                results[index] = done.value
                del running[index]
            except TransferFailed as failed:
                results[index] = failed
                del running[index]
    return results
