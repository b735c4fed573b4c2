"""What every mode is: a number, a name, entry checks, and an update that yields a Setpoint.

A mode is given a ``ModeContext`` when it is built: what it reads (the vehicle state, the
parameters) and what it may use (the helm's navigator, the mission runner, the pilot's
sticks, status text), never the vehicle itself.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import TYPE_CHECKING, ClassVar

from mission.geodesy import GeoPoint
from mavboat.mavlink import mavlink
from mavboat.params import ParamRegistry
from mavboat.state import Setpoint

if TYPE_CHECKING:
    from mavboat.helm import Helm
    from mavboat.mission_runner import MissionRunner
    from mavboat.pilot import PilotInput
    from mavboat.services.statustext import StatusText
    from mavboat.vehicle_state import VehicleState


class ModeNumber(IntEnum):
    """HEARTBEAT custom_mode values, as ArduPilot Rover numbers its modes."""

    MANUAL = 0
    HOLD = 4
    LOITER = 5
    AUTO = 10
    RTL = 11
    GUIDED = 15


@dataclass(frozen=True)
class ModeContext:
    """What the modes read and what they may use."""

    state: "VehicleState"
    params: ParamRegistry
    helm: "Helm"
    missions: "MissionRunner"
    pilot: "PilotInput"
    status: "StatusText"
    broadcast: Callable[[mavlink.MAVLink_message], None]
    outside_fence: Callable[[GeoPoint], bool]


class Mode(ABC):
    """One vehicle mode. ``enter`` returns None when the mode may start, else the reason it may not."""

    number: ClassVar[ModeNumber]
    needs_position: ClassVar[bool] = False
    uses_pilot_input: ClassVar[bool] = False
    autonomous: ClassVar[bool] = False
    can_arm_in: ClassVar[bool] = True

    def __init__(self, ctx: ModeContext) -> None:
        self.ctx = ctx

    @property
    def name(self) -> str:
        return self.number.name

    def enter(self, now_s: float) -> str | None:
        """Prepare to run; None when ready, else why the mode cannot be entered."""
        if self.needs_position and not self.ctx.state.position_ok:
            return f"{self.name} needs a position estimate"
        return None

    def exit(self, now_s: float) -> None:
        """Clean up when another mode takes over."""

    @abstractmethod
    def update(self, now_s: float) -> Setpoint:
        """What control should do now."""
