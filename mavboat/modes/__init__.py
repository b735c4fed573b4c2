"""Vehicle modes, one class each, numbered as ArduPilot Rover numbers them."""

from mavboat.modes.base import Mode, ModeNumber
from mavboat.modes.hold import HoldMode
from mavboat.modes.manual import ManualMode

__all__ = ["Mode", "ModeNumber", "HoldMode", "ManualMode"]
