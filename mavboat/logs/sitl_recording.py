"""The recording of one ``mavboat sitl`` run: its folder, the vehicle's logs, the simulator's log.

The launcher asks for it before starting the simulator (which must be told where to write
its own log and from which instant to stamp it), and attaches every vehicle it builds (one
per reboot) to it; the run folder and the logs last for the whole run. The vehicle records
what a boat on the water records: its ground-station tlog and its state log. The simulator
records the world: every HIL frame and the ground truth, in ``simulator.tlog`` beside them
(``sitl.tlog``), stamped from the same instant, so readers put the two side by side and the
vehicle's loop never handles truth. A launch that fails before the vehicle starts (a bad
scenario, a simulator that does not answer) leaves no run folder behind, so the newest
folder is always a run.
"""

from __future__ import annotations

import logging
import shutil
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavboat import __version__
from mavboat.clock import Clock
from mavboat.link.router import Router
from mavboat.logs.recorder import LogLimits, RunRecorder
from mavboat.logs.run_folder import SIMULATOR_LOG_NAME, create_run_folder

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle

logger = logging.getLogger(__name__)


def default_log_root(state_dir: Path) -> Path:
    """Where run folders go without ``--log-dir``: ``<state-dir>/logs``."""
    return state_dir / "logs"


class SitlRecording:
    """Run folder, tlog and state log of one SITL run, and where the simulator's log goes.

    Parameters
    ----------
    log_root : Path
        The run folder is made inside it.
    clock : Clock
        The vehicle clock (simulated time); tlog stamps are the start instant plus its time.
    sysid : int
        The vehicle's system id.
    options : dict
        What was asked of ``mavboat sitl``, kept in ``run.json`` and the state log.

    Raises
    ------
    OSError
        When the run folder or a log cannot be created.
    """

    def __init__(self, log_root: Path, clock: Clock, sysid: int, options: dict[str, Any],
                 limits: LogLimits = LogLimits()) -> None:
        started = datetime.now(timezone.utc)
        self.anchor_unix_s = time.time() - clock.now_s()
        """UNIX time of vehicle (and simulation) time 0: the stamp origin of both tlogs."""
        anchor_unix_s = self.anchor_unix_s
        meta = {"program": "mavboat sitl", "version": __version__, "started_utc": started.isoformat(),
                "tlog_anchor_unix_s": anchor_unix_s, "options": options}
        self.folder = create_run_folder(log_root, started, meta)
        self.recorder = RunRecorder(self.folder, lambda: anchor_unix_s + clock.now_s(), meta, limits, sysid)
        self.simulator_log_path = self.folder / SIMULATOR_LOG_NAME
        """Where the simulator writes its log (``python -m sitl --log``)."""
        self.simulator_log_max_bytes = limits.tlog_total_bytes
        self._vehicles = 0

    def attach_router(self, router: Router) -> None:
        """Log the ground-station traffic of ``router`` (before the vehicle is built on it)."""
        self.recorder.attach_router(router)

    def attach(self, vehicle: "Vehicle") -> None:
        """Record ``vehicle`` (every vehicle of the run: a reboot builds a new one)."""
        self.recorder.attach(vehicle)
        self._vehicles += 1

    def close(self) -> None:
        """Close the logs; a launch that never got a vehicle leaves no folder."""
        self.recorder.close()
        if not self._vehicles:
            shutil.rmtree(self.folder, ignore_errors=True)
