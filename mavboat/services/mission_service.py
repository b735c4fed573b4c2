"""The mission microservice: upload, download, clear and set-current for mission, fence and rally.

Follows the MAVLink mission protocol: an upload is driven by the vehicle (MISSION_COUNT in,
MISSION_REQUEST_INT out per item, MISSION_ACK at the end). A missing item is asked for again
after the link's measured round trip and four times its variation (TCP's retransmission timer,
RFC 6298), within 0.1-1 s (0.5 s before the first measure); a round trip more than twice the
shortest seen is left out (the ground station's own retry answered it), and the upload is
given up after 5 s and 10 requests without an item: on a lossy radio a fixed count of tries
alone would fail most long uploads (at 30 % loss each way, 5 tries lose one of 30 items). A
repeated last item (its ACK was lost) is answered with the same ACK again; any other item
outside an upload is left unanswered while no upload is under way (a late copy from an upload
given up must not read as a refusal of the next one), DENIED while another ground station's
is. The legacy float MISSION_ITEM and
MISSION_REQUEST are accepted and answered in kind. One upload at a time: a second uploader (or
its MISSION_CLEAR_ALL) is DENIED, the transfer in progress goes on. Every item is validated
as it arrives and the whole list at the end; only a complete, valid list replaces the
accepted one, and it is persisted atomically before it is acknowledged. Item 0 of a MISSION
is home (ArduPilot convention): an uploaded item 0 is stored but home does not move, and a
download returns the vehicle's home at 0.

Retry timers run on the link clock (wall time): the peer is a ground station on the wire,
whose pace does not follow a simulation speed-up.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Callable

from mission.errors import MissionError
from mission.items import Mission, MissionItem, MissionType
from mission.store import MissionStore
from mission.validation import validate_item, validate_mission
from mavboat.clock import Clock
from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.state import Home

logger = logging.getLogger(__name__)

MAX_ITEMS = 700
FIRST_RETRY_S = 0.5
RETRY_MIN_S, RETRY_MAX_S = 0.1, 1.0
MAX_SILENCE_S = 5.0
MIN_REQUESTS = 10
"""An upload with no item for MAX_SILENCE_S and MIN_REQUESTS requests is given up."""
REPEAT_ACK_S = 5.0
"""For this long after an upload ends, its last item sent again is answered with the same ACK."""
_FLOAT_FRAMES = {  # MISSION_ITEM (float) frames and their _INT twins are the same frames here
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}
_GLOBAL_FRAMES = set(_FLOAT_FRAMES) | set(_FLOAT_FRAMES.values())


@dataclass
class _Upload:
    """An upload in progress."""

    endpoint: Endpoint
    partner: tuple[int, int]
    mission_type: MissionType
    count: int
    items: list[MissionItem]
    legacy: bool
    last_request_s: float
    last_item_s: float
    retry_s: float = FIRST_RETRY_S
    requests_unanswered: int = 0
    smoothed_rtt_s: float | None = None
    rtt_variation_s: float = 0.0
    shortest_rtt_s: float = math.inf
    repeated: bool = False

    def took_item(self, now_s: float) -> None:
        """An item arrived: measure the round trip (only of a request sent once) and set the retry time."""
        sample = now_s - self.last_request_s
        self.shortest_rtt_s = min(self.shortest_rtt_s, sample)
        if not self.repeated and sample <= 2.0 * self.shortest_rtt_s:
            if self.smoothed_rtt_s is None or self.smoothed_rtt_s > 2.0 * self.shortest_rtt_s:
                self.smoothed_rtt_s, self.rtt_variation_s = sample, sample / 4.0
            else:
                self.rtt_variation_s = 0.75 * self.rtt_variation_s + 0.25 * abs(self.smoothed_rtt_s - sample)
                self.smoothed_rtt_s = 0.875 * self.smoothed_rtt_s + 0.125 * sample
            retry_s = self.smoothed_rtt_s + 4.0 * self.rtt_variation_s
            self.retry_s = min(max(retry_s, RETRY_MIN_S), RETRY_MAX_S)
        self.last_item_s = now_s
        self.requests_unanswered = 0


@dataclass(frozen=True)
class _Finished:
    """The end of the last upload: its last item sent again gets this ACK again."""

    endpoint: Endpoint
    partner: tuple[int, int]
    mission_type: MissionType
    last_seq: int
    result: int
    at_s: float


def item_from_message(msg: mavlink.MAVLink_message, mission_type: MissionType) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT, or from the legacy float MISSION_ITEM."""
    if msg.get_type() == "MISSION_ITEM_INT":
        x, y = int(msg.x), int(msg.y)
    elif msg.frame in _GLOBAL_FRAMES:
        x, y = _float_deg_to_e7(msg.x), _float_deg_to_e7(msg.y)
    else:
        x, y = int(msg.x) if math.isfinite(msg.x) else 0, int(msg.y) if math.isfinite(msg.y) else 0
    return MissionItem(
        seq=msg.seq, frame=msg.frame, command=msg.command, current=bool(msg.current),
        autocontinue=bool(msg.autocontinue), param1=msg.param1, param2=msg.param2, param3=msg.param3,
        param4=msg.param4, x=x, y=y, z=msg.z, mission_type=mission_type,
    )


_INFINITE_RESULTS = (mavlink.MAV_MISSION_INVALID_PARAM1, mavlink.MAV_MISSION_INVALID_PARAM2,
                     mavlink.MAV_MISSION_INVALID_PARAM3, mavlink.MAV_MISSION_INVALID_PARAM4,
                     mavlink.MAV_MISSION_INVALID_PARAM7)


def refuse_infinities(item: MissionItem) -> None:
    """MissionError for an infinite param1-4 or z: NaN means "not given", an infinity means nothing."""
    for result, name, value in zip(_INFINITE_RESULTS, ("param1", "param2", "param3", "param4", "z"),
                                   (*item.params[:4], item.z)):
        if math.isinf(value):
            raise MissionError(result, item.seq, f"item {item.seq}: {name} is infinite",
                               f"item {item.seq}: {name} must be a number or NaN (not given), got {value!r}")


def _float_deg_to_e7(value: float) -> int:
    """Degrees in a float32 field as degE7; non-finite values become an out-of-range marker."""
    if not math.isfinite(value) or abs(value) > 1000:
        return 2**31 - 1
    return int(round(value * 1e7))


class MissionService:
    """Holds the accepted lists and serves them over MAVLink."""

    def __init__(self, router: Router, store: MissionStore, link_clock: Clock, home: Callable[[], Home | None],
                 on_change: Callable[[MissionType, Mission], None], warn: Callable[[str], None]) -> None:
        self._router = router
        self._store = store
        self._link_clock = link_clock
        self._home = home
        self._on_change = on_change
        self._warn = warn
        self._upload: _Upload | None = None
        self._finished: _Finished | None = None
        self.missions: dict[MissionType, Mission] = {t: Mission.empty(t) for t in MissionType}
        stored = store.load_all()
        for problem in stored.problems:
            self._warn(f"mission store: {problem.reason}"[:50])
            logger.warning("mission store %s: %s (moved to %s)", problem.path, problem.reason, problem.moved_to)
        for loaded in stored.missions.present():
            self.missions[loaded.mission_type] = loaded
        for kind, handler in (
            ("MISSION_COUNT", self._on_count),
            ("MISSION_ITEM_INT", self._on_item),
            ("MISSION_ITEM", self._on_item),
            ("MISSION_REQUEST_LIST", self._on_request_list),
            ("MISSION_REQUEST_INT", self._on_request),
            ("MISSION_REQUEST", self._on_request),
            ("MISSION_CLEAR_ALL", self._on_clear_all),
            ("MISSION_ACK", self._on_ack),
        ):
            router.subscribe(kind, handler)

    @property
    def uploading(self) -> bool:
        """True while an upload is in progress."""
        return self._upload is not None

    def replace(self, mission: Mission) -> None:
        """Validate, persist and install ``mission`` (for files loaded by the vehicle itself)."""
        validate_mission(mission)
        self._accept(mission)

    def download_item(self, mission_type: MissionType, seq: int) -> MissionItem:
        """Item ``seq`` as served to ground stations (home at 0 for a MISSION)."""
        mission = self.missions[mission_type]
        if mission_type == MissionType.MISSION and seq == 0:
            return self._home_item(mission)
        return mission.items[seq]

    def download_count(self, mission_type: MissionType) -> int:
        """How many items a download of ``mission_type`` has (a MISSION always has home)."""
        count = len(self.missions[mission_type])
        return max(count, 1) if mission_type == MissionType.MISSION else count

    # -------------------------------------------------------------- periodic
    def update(self, now_s: float) -> None:
        """Re-request a missing upload item, or give the upload up (MAX_SILENCE_S and MIN_REQUESTS)."""
        upload = self._upload
        if upload is None:
            return
        wall = self._link_clock.now_s()
        if wall - upload.last_item_s >= MAX_SILENCE_S and upload.requests_unanswered >= MIN_REQUESTS:
            self._upload = None
            self._warn(f"mission upload timed out at item {len(upload.items)}")
            self._send_ack(upload.endpoint, upload.partner, upload.mission_type, mavlink.MAV_MISSION_OPERATION_CANCELLED)
            return
        if wall - upload.last_request_s >= upload.retry_s:
            self._request_next(upload, repeat=True)

    # -------------------------------------------------------------- upload
    def _on_count(self, ep: Endpoint, msg) -> None:
        mission_type = self._addressed(ep, msg)
        if mission_type is None:
            return
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if self._upload is not None and (self._upload.partner != partner or self._upload.endpoint is not ep):
            self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_DENIED)
            self._warn("mission upload refused: another one is in progress")
            return
        if msg.count == 0:
            self._upload = None
            self._accept(Mission.empty(mission_type))
            self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_ACCEPTED)
            return
        upload = self._upload
        if upload is not None and not upload.items and (upload.count, upload.mission_type) == (msg.count, mission_type):
            self._request_next(upload, repeat=True)  # the same count again: our first request was lost
            return
        if msg.count > MAX_ITEMS:
            self._upload = None
            self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_NO_SPACE)
            self._warn(f"mission refused: {msg.count} items, at most {MAX_ITEMS}")
            return
        now = self._link_clock.now_s()
        self._upload = _Upload(ep, partner, mission_type, msg.count, [], legacy=False, last_request_s=now,
                               last_item_s=now)
        self._request_next(self._upload)

    def _on_item(self, ep: Endpoint, msg) -> None:
        if not self._router.is_for_us(msg) or getattr(msg, "current", 0) == 2:
            return  # current = 2 is a guided "go here" item, for GUIDED, not for the lists
        upload = self._upload
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = MissionType(msg.mission_type) if msg.mission_type in (0, 1, 2) else None
        if upload is None or upload.partner != partner or upload.endpoint is not ep:
            finished = self._finished
            if (upload is None and finished is not None and (finished.endpoint, finished.partner) == (ep, partner)
                    and msg.seq == finished.last_seq and mission_type == finished.mission_type
                    and self._link_clock.now_s() - finished.at_s < REPEAT_ACK_S):
                self._send_ack(ep, partner, mission_type, finished.result)  # our ACK was lost
            elif upload is not None and mission_type is not None:
                self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_DENIED)
            return
        if mission_type != upload.mission_type:
            self._fail(upload, mavlink.MAV_MISSION_INVALID_SEQUENCE, "mission item of another type")
            return
        expected = len(upload.items)
        if msg.seq != expected:
            if msg.seq > expected:
                self._request_next(upload, repeat=True)  # out of order: ask again for the one we need
            return  # a duplicate of an item already taken
        upload.legacy = msg.get_type() == "MISSION_ITEM"
        try:
            item = item_from_message(msg, upload.mission_type)
            refuse_infinities(item)
            if not (upload.mission_type == MissionType.MISSION and item.seq == 0):
                validate_item(item)
        except MissionError as error:
            self._fail(upload, error.result, error.message)
            return
        upload.items.append(item)
        upload.took_item(self._link_clock.now_s())
        if len(upload.items) < upload.count:
            self._request_next(upload)
            return
        self._upload = None
        result = self._complete(Mission(tuple(upload.items), upload.mission_type))
        self._finished = _Finished(ep, partner, upload.mission_type, upload.count - 1, result, self._link_clock.now_s())
        self._send_ack(ep, partner, upload.mission_type, result)

    def _complete(self, mission: Mission) -> int:
        """Validate and install a whole uploaded list; the MAV_MISSION_RESULT to answer."""
        try:
            validate_mission(mission)
        except MissionError as error:
            self._warn(error.message)
            return error.result
        try:
            self._accept(mission)
        except (OSError, ValueError) as error:  # ValueError: a value the store cannot write
            logger.error("cannot persist the mission: %s", error)
            self._warn("mission not saved: storage error")
            return mavlink.MAV_MISSION_ERROR
        return mavlink.MAV_MISSION_ACCEPTED

    def _request_next(self, upload: _Upload, repeat: bool = False) -> None:
        upload.repeated = repeat
        upload.requests_unanswered += 1
        seq = len(upload.items)
        target_system, target_component = upload.partner
        if upload.legacy:
            msg = mavlink.MAVLink_mission_request_message(target_system, target_component, seq, upload.mission_type)
        else:
            msg = mavlink.MAVLink_mission_request_int_message(target_system, target_component, seq, upload.mission_type)
        upload.last_request_s = self._link_clock.now_s()
        self._router.send(upload.endpoint, msg)

    def _fail(self, upload: _Upload, result: int, reason: str) -> None:
        self._upload = None
        self._warn(reason)
        self._send_ack(upload.endpoint, upload.partner, upload.mission_type, result)

    def _accept(self, mission: Mission) -> None:
        self._store.save(mission.mission_type, mission)
        self.missions[mission.mission_type] = mission
        self._on_change(mission.mission_type, mission)

    # -------------------------------------------------------------- download, clear, ack
    def _on_request_list(self, ep: Endpoint, msg) -> None:
        mission_type = self._addressed(ep, msg)
        if mission_type is None:
            return
        self._router.send(ep, mavlink.MAVLink_mission_count_message(
            msg.get_srcSystem(), msg.get_srcComponent(), self.download_count(mission_type), mission_type))

    def _on_request(self, ep: Endpoint, msg) -> None:
        mission_type = self._addressed(ep, msg)
        if mission_type is None:
            return
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if not 0 <= msg.seq < self.download_count(mission_type):
            self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_INVALID_SEQUENCE)
            return
        item = self.download_item(mission_type, msg.seq)
        self._router.send(ep, self._item_message(item, partner, legacy=msg.get_type() == "MISSION_REQUEST"))

    def _on_clear_all(self, ep: Endpoint, msg) -> None:
        mission_type = self._addressed(ep, msg)
        if mission_type is None:
            return
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        upload = self._upload
        if upload is not None and (upload.partner != partner or upload.endpoint is not ep):
            self._send_ack(ep, partner, mission_type, mavlink.MAV_MISSION_DENIED)
            self._warn("mission clear refused: another ground station is uploading")
            return
        if upload is not None and upload.mission_type == mission_type:
            self._upload = None
        self._accept(Mission.empty(mission_type))
        self._send_ack(ep, (msg.get_srcSystem(), msg.get_srcComponent()), mission_type, mavlink.MAV_MISSION_ACCEPTED)

    def _on_ack(self, ep: Endpoint, msg) -> None:
        upload = self._upload
        if upload is None or not self._router.is_for_us(msg):
            return
        if (msg.get_srcSystem(), msg.get_srcComponent()) == upload.partner and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None  # the ground station cancelled its own upload
            self._warn("mission upload cancelled by the ground station")

    # -------------------------------------------------------------- helpers
    def _addressed(self, ep: Endpoint, msg) -> MissionType | None:
        """The list a message addressed to us is about; None (answered UNSUPPORTED) for an unknown one."""
        if not self._router.is_for_us(msg):
            return None
        value = getattr(msg, "mission_type", 0)
        if value in (0, 1, 2):
            return MissionType(value)
        self._send_ack(ep, (msg.get_srcSystem(), msg.get_srcComponent()), value, mavlink.MAV_MISSION_UNSUPPORTED)
        return None

    def _send_ack(self, ep: Endpoint, partner: tuple[int, int], mission_type: int, result: int) -> None:
        self._router.send(ep, mavlink.MAVLink_mission_ack_message(partner[0], partner[1], result, int(mission_type)))

    def _home_item(self, mission: Mission) -> MissionItem:
        home = self._home()
        if home is None:
            stored = mission.home
            if stored is not None:
                return stored
            return MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_WAYPOINT)
        return MissionItem(
            seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_WAYPOINT,
            x=int(round(home.lat_deg * 1e7)), y=int(round(home.lon_deg * 1e7)), z=home.alt_m,
        )

    def _item_message(self, item: MissionItem, partner: tuple[int, int], legacy: bool):
        common = (partner[0], partner[1], item.seq)
        if legacy:
            is_global = item.frame in _GLOBAL_FRAMES
            frame = _FLOAT_FRAMES.get(item.frame, item.frame)
            x = item.x / 1e7 if is_global else float(item.x)
            y = item.y / 1e7 if is_global else float(item.y)
            return mavlink.MAVLink_mission_item_message(
                *common, frame, item.command, int(item.current), int(item.autocontinue),
                item.param1, item.param2, item.param3, item.param4, x, y, item.z, item.mission_type)
        return mavlink.MAVLink_mission_item_int_message(
            *common, item.frame, item.command, int(item.current), int(item.autocontinue),
            item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z, item.mission_type)
