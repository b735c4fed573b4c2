"""What every mode is: a number, a name, entry checks, and an update that yields a Setpoint."""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum
from typing import TYPE_CHECKING, ClassVar

from mavboat.state import Setpoint

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle


class ModeNumber(IntEnum):
    """HEARTBEAT custom_mode values, as ArduPilot Rover numbers its modes."""

    MANUAL = 0
    HOLD = 4
    LOITER = 5
    AUTO = 10
    RTL = 11
    GUIDED = 15


class Mode(ABC):
    """One vehicle mode. ``enter`` returns None when the mode may start, else the reason it may not."""

    number: ClassVar[ModeNumber]
    needs_position: ClassVar[bool] = False
    uses_pilot_input: ClassVar[bool] = False
    autonomous: ClassVar[bool] = False
    can_arm_in: ClassVar[bool] = True

    @property
    def name(self) -> str:
        return self.number.name

    def enter(self, vehicle: "Vehicle", now_s: float) -> str | None:
        """Prepare to run; None when ready, else why the mode cannot be entered."""
        if self.needs_position and not vehicle.position_ok:
            return f"{self.name} needs a position estimate"
        return None

    def exit(self, vehicle: "Vehicle", now_s: float) -> None:
        """Clean up when another mode takes over."""

    @abstractmethod
    def update(self, vehicle: "Vehicle", now_s: float) -> Setpoint:
        """What control should do now."""
