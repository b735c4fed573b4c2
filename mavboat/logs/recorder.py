"""Everything the vehicle records of a run: the tlog and the state log at the control rate.

``RunRecorder.attach`` hooks a vehicle (again after a reboot: the vehicle is rebuilt, the
recording goes on). The recorder is called after every control step; it must cost little
and must never raise into the loop: a failure is logged once and recording stops.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from mavboat.link.router import Router
from mavboat.logs.segments import SegmentedFile
from mavboat.logs.state_columns import STATE_COLUMNS, state_row
from mavboat.logs.state_log import StateLogWriter
from mavboat.logs.tlog import TLOG_STEM, TLOG_SUFFIX, TlogWriter

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle

logger = logging.getLogger(__name__)

MIB = 1024 * 1024


@dataclass(frozen=True)
class LogLimits:
    """Size bounds: segment size before rotation and total size per log, in bytes."""

    state_segment_bytes: int = 64 * MIB
    state_total_bytes: int = 1024 * MIB
    tlog_segment_bytes: int = 256 * MIB
    tlog_total_bytes: int = 2048 * MIB


class RunRecorder:
    """The tlog and state log of one run in ``folder``.

    Parameters
    ----------
    folder : Path
        The run folder (``mavboat.logs.run_folder.create_run_folder``).
    unix_time_s : callable
        Time stamp of the tlog: anchor + vehicle time, seconds since the UNIX epoch.
    meta : dict
        Written into the state log's schema (what was run, with which options).
    """

    def __init__(self, folder: Path, unix_time_s: Callable[[], float], meta: dict[str, Any],
                 limits: LogLimits = LogLimits(), sysid: int = 1) -> None:
        self.folder = folder
        tlog_files = SegmentedFile(folder, TLOG_STEM, TLOG_SUFFIX, b"",
                                   limits.tlog_segment_bytes, limits.tlog_total_bytes)
        self.tlog = TlogWriter(tlog_files, unix_time_s, sysid=sysid)
        self.state_log = StateLogWriter(folder, STATE_COLUMNS, meta, max_segment_bytes=limits.state_segment_bytes,
                                        max_total_bytes=limits.state_total_bytes)
        self._failed = False

    def attach_router(self, router: Router) -> None:
        """Log every message in and out of ``router``'s links."""
        if self.tlog.tap not in router.taps:
            router.taps.append(self.tlog.tap)

    def attach(self, vehicle: "Vehicle") -> None:
        """Record ``vehicle``: its router's traffic and a state row after each control step."""
        self.attach_router(vehicle.router)
        if self.record not in vehicle.recorders:
            vehicle.recorders.append(self.record)

    def record(self, vehicle: "Vehicle", now_s: float) -> None:
        """``Vehicle.recorders`` hook: one state row."""
        if self._failed:
            return
        try:
            self.state_log.append(state_row(vehicle, now_s))
        except Exception:
            self._failed = True
            logger.exception("state log: recording failed; it stops here (the boat goes on)")

    def close(self) -> None:
        """Write what is buffered and close both logs."""
        for writer in (self.state_log, self.tlog):
            try:
                writer.close()
            except OSError as exc:
                logger.error("closing a log in %s: %s", self.folder, exc)
