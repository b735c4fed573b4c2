"""The recording of one ``mavboat sitl`` run: its folder, the simulator's truth, the taps.

The launcher asks for it before starting the simulator (which must be told where to send
the truth), wraps the HIL link with it, and attaches every vehicle it builds (one per
reboot) to it; the run folder and both logs last for the whole run. A launch that fails
before the vehicle starts (a bad scenario, a simulator that does not answer) leaves no run
folder behind, so the newest folder is always a run.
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
from mavboat.logs.run_folder import create_run_folder
from mavboat.logs.tlog import LINK_SIMULATOR, TappedLink
from mavboat.logs.truth import TruthReceiver

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle

logger = logging.getLogger(__name__)


def default_log_root(state_dir: Path) -> Path:
    """Where run folders go without ``--log-dir``: ``<state-dir>/logs``."""
    return state_dir / "logs"


class SitlRecording:
    """Run folder, tlog, state log and truth receiver of one SITL run.

    Parameters
    ----------
    log_root : Path
        The run folder is made inside it.
    clock : Clock
        The vehicle clock (simulated time); tlog stamps are the start instant plus its time.
    sysid : int
        The vehicle's system id.
    truth_url : str or None
        The user's ``--truth``: the truth stream is relayed there.
    options : dict
        What was asked of ``mavboat sitl``, kept in ``run.json`` and the state log.

    Raises
    ------
    OSError
        When the run folder or a log cannot be created.
    LinkError
        When the user's truth URL cannot be opened.
    """

    def __init__(self, log_root: Path, clock: Clock, sysid: int, truth_url: str | None, options: dict[str, Any],
                 limits: LogLimits = LogLimits()) -> None:
        started = datetime.now(timezone.utc)
        anchor_unix_s = time.time() - clock.now_s()
        meta = {"program": "mavboat sitl", "version": __version__, "started_utc": started.isoformat(),
                "tlog_anchor_unix_s": anchor_unix_s, "options": options}
        # first: a bad --truth leaves no run folder behind
        self.truth = TruthReceiver(None, truth_url, sysid, clock.now_s)
        try:
            self.folder = create_run_folder(log_root, started, meta)
            self.recorder = RunRecorder(self.folder, lambda: anchor_unix_s + clock.now_s(), self._latest_truth, meta,
                                        limits, sysid)
        except Exception:
            self.truth.close()
            raise
        self.truth.attach_tlog(self.recorder.tlog)
        self._vehicles = 0

    @property
    def simulator_truth_url(self) -> str:
        """The ``--truth`` argument for the simulator: this recording's loopback socket."""
        return self.truth.url

    def tap(self, hil_link) -> TappedLink:
        """The HIL link, with every packet in and out logged and the truth drained at each frame."""
        return TappedLink(hil_link, self.recorder.tlog, LINK_SIMULATOR, on_frames=self.truth.poll)

    def _latest_truth(self):
        return self.truth.latest

    def attach_router(self, router: Router) -> None:
        """Log the ground-station traffic of ``router`` (before the vehicle is built on it)."""
        self.recorder.attach_router(router)

    def attach(self, vehicle: "Vehicle") -> None:
        """Record ``vehicle`` (every vehicle of the run: a reboot builds a new one)."""
        self.recorder.attach(vehicle)
        self._vehicles += 1

    def close(self) -> None:
        """Close the logs and the truth socket; a launch that never got a vehicle leaves no folder."""
        self.recorder.close()
        self.truth.close()
        if not self._vehicles:
            shutil.rmtree(self.folder, ignore_errors=True)
