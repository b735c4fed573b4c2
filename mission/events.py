"""What the sequencer reports, in order, from one ``update``: the vehicle turns each into
MAVLink (MISSION_ITEM_REACHED, STATUSTEXT, HOME_POSITION) or into an action (servo, speed).
"""

from dataclasses import dataclass
from enum import IntEnum


class DoneBehaviour(IntEnum):
    """What the boat does when the mission is complete (ArduPilot MIS_DONE_BEHAVE values)."""

    HOLD = 0
    """Stop: throttle off, rudder centred (Rover HOLD; a boat drifts)."""
    LOITER = 1
    """Station-keep at the current position."""
    MANUAL = 3
    """Hand control back to the pilot, as the seed did on reaching Home."""


@dataclass(frozen=True)
class ItemReached:
    """NAV item ``seq`` is complete (arrived and, if any, its hold time served)."""

    seq: int


@dataclass(frozen=True)
class HoldStarted:
    """The boat arrived at NAV item ``seq`` and now waits ``hold_time_s`` seconds (inf: forever)."""

    seq: int
    hold_time_s: float


@dataclass(frozen=True)
class JumpTaken:
    """DO_JUMP ``from_seq`` sent the mission to ``to_seq``; ``remaining`` jumps left (-1: forever)."""

    from_seq: int
    to_seq: int
    remaining: int


@dataclass(frozen=True)
class ServoSet:
    """DO_SET_SERVO: drive servo output ``channel`` (1-based) at ``pwm_us`` microseconds."""

    channel: int
    pwm_us: int


@dataclass(frozen=True)
class HomeSet:
    """DO_SET_HOME: home is now ``lat_deg``, ``lon_deg`` (degrees), ``alt_m`` (metres).

    ``from_current_position`` is True for DO_SET_HOME param1 = 1: the position is the one fed
    to that ``update`` and ``alt_m`` is NaN (unknown here); the vehicle may replace both with
    its own estimate (and then calls ``Sequencer.set_home``).
    """

    lat_deg: float
    lon_deg: float
    alt_m: float
    from_current_position: bool


@dataclass(frozen=True)
class SpeedChanged:
    """DO_CHANGE_SPEED: the desired speed is now ``speed_m_s`` (m/s over ground)."""

    speed_m_s: float


@dataclass(frozen=True)
class ReturnHome:
    """NAV_RETURN_TO_LAUNCH started: the current leg now leads home."""


@dataclass(frozen=True)
class MissionDone:
    """The last item is done; the boat should now do ``behaviour``."""

    behaviour: DoneBehaviour


SequencerEvent = (
    ItemReached | HoldStarted | JumpTaken | ServoSet | HomeSet | SpeedChanged | ReturnHome | MissionDone
)
"""Any event the sequencer emits."""
