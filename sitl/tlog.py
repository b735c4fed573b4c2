"""The simulator's record of a run: what it sent and received on the HIL link, and its truth.

A ``.tlog`` as pymavlink, MAVProxy and MAVExplorer read it: each record is an 8-byte
big-endian timestamp (microseconds since the UNIX epoch) and one MAVLink frame as it went
over the wire. The timestamp is ``epoch + simulation time`` of the step the frame belongs
to, so a vehicle that stamps its own tlog as ``epoch + vehicle time`` (mavboat does, with
the same epoch) can be read beside this one, record for record in time order. The two
low bits of the timestamp say which stream a frame was on, as MAVProxy marks links:
1 the simulator's HIL frames, 2 the ground truth, 3 the vehicle's HIL_ACTUATOR_CONTROLS.

The vehicle process then handles no truth and logs no HIL traffic, as a boat on the water
has no simulator to log. Writes are buffered (32 KiB or 1 s of wall time) and appended; a
kill loses at most that and can cut only the last record short, which readers report.
Past ``max_bytes`` the log stops with one warning and the run goes on.
"""

import logging
import struct
import time
from collections.abc import Callable, Iterable
from pathlib import Path

logger = logging.getLogger("sitl")

LINK_HIL = 1
"""Low timestamp bits of a HIL frame the simulator sent."""
LINK_TRUTH = 2
"""Low timestamp bits of a ground-truth frame."""
LINK_VEHICLE = 3
"""Low timestamp bits of a frame the vehicle sent (its HIL_ACTUATOR_CONTROLS)."""
FLUSH_BYTES = 32 * 1024
FLUSH_INTERVAL_S = 1.0
_TIMESTAMP = struct.Struct(">Q")


class SimulatorLog:
    """Appends stamped frames to a new ``.tlog`` (see the module notes).

    Parameters
    ----------
    path : Path
        The file; it must not exist yet (a run never writes over another's log).
    epoch_unix_s : float
        UNIX time of simulation time 0.
    max_bytes : int
        Size at which logging stops.

    Raises
    ------
    OSError
        When the file cannot be created.
    """

    def __init__(self, path: Path, epoch_unix_s: float, max_bytes: int,
                 wall_clock: Callable[[], float] = time.monotonic) -> None:
        self._file = open(path, "xb")
        self.path = path
        self._epoch_usec = round(epoch_unix_s * 1e6)
        self._max_bytes = max_bytes
        self._written = 0
        self._buffer = bytearray()
        self._wall_clock = wall_clock
        self._next_flush_s = wall_clock() + FLUSH_INTERVAL_S
        self._stopped = False

    def record(self, time_s: float, link: int, frames: Iterable[bytes]) -> None:
        """Log ``frames`` (each one whole frame) at simulation time ``time_s`` on ``link`` (1-3)."""
        if self._stopped:
            return
        stamp = _TIMESTAMP.pack(((self._epoch_usec + round(time_s * 1e6)) & ~3) | link)
        buffer = self._buffer
        for frame in frames:
            buffer += stamp
            buffer += frame
        if len(buffer) >= FLUSH_BYTES or self._wall_clock() >= self._next_flush_s:
            self.flush()

    def flush(self) -> None:
        """Write what is buffered (a write error stops the log, never the run)."""
        self._next_flush_s = self._wall_clock() + FLUSH_INTERVAL_S
        if not self._buffer or self._stopped:
            return
        data = bytes(self._buffer)
        self._buffer.clear()
        if self._written + len(data) > self._max_bytes:
            self._stop(f"{self.path} reached its size limit of {self._max_bytes} bytes")
            return
        try:
            self._file.write(data)
            self._file.flush()
        except OSError as exc:
            self._stop(f"cannot write {self.path}: {exc}")
            return
        self._written += len(data)

    def close(self) -> None:
        """Write what is buffered and close the file."""
        self.flush()
        try:
            self._file.close()
        except OSError as exc:
            logger.warning("closing %s: %s", self.path, exc)

    def _stop(self, why: str) -> None:
        self._stopped = True
        self._buffer.clear()
        logger.warning("simulator log stops here: %s (the run goes on)", why)
