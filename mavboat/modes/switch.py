"""The modes of one vehicle, and the one way to change from one to another."""

from __future__ import annotations

import logging
from collections.abc import Callable

from mavboat.modes.auto import AutoMode
from mavboat.modes.base import Mode, ModeContext, ModeNumber
from mavboat.modes.guided import GuidedMode
from mavboat.modes.hold import HoldMode
from mavboat.modes.loiter import LoiterMode
from mavboat.modes.manual import ManualMode
from mavboat.modes.rtl import RtlMode

logger = logging.getLogger(__name__)

MODE_CLASSES = (ManualMode, HoldMode, LoiterMode, AutoMode, RtlMode, GuidedMode)


class ModeSwitch:
    """Builds every mode on ``ctx`` and switches between them (the state's ``mode`` is written here).

    ``on_switch`` runs after every change (the helm's controllers reset, a HEARTBEAT at once).
    """

    def __init__(self, ctx: ModeContext, initial: int, clock_now_s: Callable[[], float],
                 on_switch: Callable[[], None]) -> None:
        self._ctx = ctx
        self._now_s = clock_now_s
        self._on_switch = on_switch
        self.modes: dict[int, Mode] = {cls.number: cls(ctx) for cls in MODE_CLASSES}
        ctx.state.mode = self.modes.get(initial, self.modes[ModeNumber.MANUAL])

    def get(self, number: int) -> Mode:
        """The mode numbered ``number`` (KeyError when there is none)."""
        return self.modes[number]

    def set_mode(self, number: int, reason: str) -> str | None:
        """Switch to mode ``number``; None on success, else why not (and announced)."""
        mode = self.modes.get(number)
        if mode is None:
            return f"mode {number} not available"
        state = self._ctx.state
        if mode is state.mode:
            return None
        now = self._now_s()
        refusal = mode.enter(now)
        if refusal:
            self._ctx.status.warning(refusal)
            return refusal
        state.mode.exit(now)
        state.mode = mode
        logger.info("mode %s (%s)", mode.name, reason)
        self._on_switch()
        return None
