"""NMEA 0183 from a GNSS receiver (the thesis' MTK at 10 Hz, or any talker) into GpsFix, with pynmeagps.

pynmeagps checks each sentence's checksum and decodes its fields; this module only puts the
sentences of one epoch together: GGA (position, altitude, fix quality, satellites, HDOP),
RMC or VTG (speed and course), GSA (2D or 3D, HDOP). A fix goes out once an epoch has both
its position and its velocity. Any talker counts (GP, GN, GL, GA, BD...). A bad checksum or
a sentence that does not parse is counted and dropped; other sentences are ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from pynmeagps import NMEAMessage, NMEAReader, VALCKSUM
from pynmeagps.exceptions import NMEAMessageError, NMEAParseError, NMEATypeError
from pynmeagps.nmeahelpers import calc_checksum

from mavboat.mavlink import mavlink
from mavboat.state import GpsFix

KNOT_M_S = 1852.0 / 3600.0
MAX_SENTENCE_BYTES = 120
"""NMEA allows 82 characters; a longer run without a line end is noise and is dropped."""
UERE_M = {
    mavlink.GPS_FIX_TYPE_3D_FIX: 2.5,
    mavlink.GPS_FIX_TYPE_2D_FIX: 2.5,
    mavlink.GPS_FIX_TYPE_DGPS: 1.0,
    mavlink.GPS_FIX_TYPE_RTK_FLOAT: 0.3,
    mavlink.GPS_FIX_TYPE_RTK_FIXED: 0.02,
}
"""User equivalent range error by fix type: horizontal accuracy ~ HDOP x UERE (NMEA gives no accuracy)."""
_QUALITY_FIX = {
    1: mavlink.GPS_FIX_TYPE_3D_FIX,
    2: mavlink.GPS_FIX_TYPE_DGPS,
    4: mavlink.GPS_FIX_TYPE_RTK_FIXED,
    5: mavlink.GPS_FIX_TYPE_RTK_FLOAT,
}
"""GGA quality -> GPS_FIX_TYPE (0 invalid, 6 dead reckoning and others: no fix)."""


def mtk_command(body: str) -> bytes:
    """A ``$PMTK...*CS`` sentence, checksummed by pynmeagps."""
    return f"${body}*{calc_checksum(body)}\r\n".encode("ascii")


MTK_10HZ = (
    mtk_command("PMTK314,0,1,1,1,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0"),  # RMC, VTG, GGA, GSA each fix
    mtk_command("PMTK220,100"),  # position fix every 100 ms
    mtk_command("PMTK300,100,0,0,0,0"),  # navigation rate 10 Hz (older firmware)
)
"""What the MTK receivers (MT3329/MT3339) take to send RMC, VTG, GGA and GSA at 10 Hz.

Only at 38400 baud or more: at 9600 ten epochs of these four sentences do not fit."""


@dataclass
class NmeaCounts:
    """Sentences taken, and bad ones dropped."""

    good: int = 0
    """Sentences that passed their checksum and parsed."""
    bad_checksum: int = 0
    unparsed: int = 0


class NmeaGps:
    """Bytes from the receiver in, GpsFix out; timestamps from ``now_s`` less the receiver's latency."""

    def __init__(self, now_s: Callable[[], float], latency_s: float) -> None:
        self._now_s, self._latency_s = now_s, latency_s
        self._buffer = bytearray()
        self.counts = NmeaCounts()
        self._epoch_time: object = None
        self._position: NMEAMessage | None = None
        self._velocity_ned: tuple[float, float, float] | None = None
        self._nav_mode = 3
        self._hdop = math.nan
        self._sent_epoch: object = None

    def configure_commands(self) -> tuple[bytes, ...]:
        """What to send the receiver on connecting (10 Hz, the four sentences)."""
        return MTK_10HZ

    def feed(self, data: bytes) -> list[GpsFix]:
        """Take what the port gave; the fixes completed by it."""
        self._buffer += data
        fixes: list[GpsFix] = []
        while True:
            end = self._buffer.find(b"\n")
            if end < 0:
                if len(self._buffer) > MAX_SENTENCE_BYTES:
                    self._buffer.clear()
                    self.counts.unparsed += 1
                return fixes
            line = bytes(self._buffer[:end + 1])
            del self._buffer[:end + 1]
            start = line.find(b"$")
            if start < 0:
                continue
            fix = self._sentence(line[start:])
            if fix is not None:
                fixes.append(fix)

    def _sentence(self, line: bytes) -> GpsFix | None:
        try:
            msg = NMEAReader.parse(line, validate=VALCKSUM)
        except NMEAParseError as exc:
            if "checksum" in str(exc):
                self.counts.bad_checksum += 1
            else:
                self.counts.unparsed += 1
            return None
        except (NMEAMessageError, NMEATypeError, ValueError):
            self.counts.unparsed += 1
            return None
        if msg is None:
            return None
        self.counts.good += 1
        kind = msg.msgID
        if kind == "GGA":
            self._start_epoch(msg.time)
            self._position = msg
            self._hdop = _number(msg.HDOP)
        elif kind == "RMC":
            self._start_epoch(msg.time)
            if msg.status == "A":
                self._velocity_ned = _velocity(_number(msg.spd) * KNOT_M_S, _number(msg.cog))
        elif kind == "VTG":
            self._velocity_ned = _velocity(_number(msg.sogn) * KNOT_M_S, _number(msg.cogt))
        elif kind == "GSA":
            self._nav_mode = int(msg.navMode) if msg.navMode != "" else 1
            hdop = _number(msg.HDOP)
            if math.isfinite(hdop):
                self._hdop = hdop
        else:
            return None
        return self._complete_fix()

    def _start_epoch(self, utc: object) -> None:
        if utc != self._epoch_time:
            self._epoch_time = utc
            self._position = None
            self._velocity_ned = None

    def _complete_fix(self) -> GpsFix | None:
        position, velocity = self._position, self._velocity_ned
        if position is None or velocity is None or self._sent_epoch == self._epoch_time:
            return None
        self._sent_epoch = self._epoch_time
        fix_type = self._fix_type(position)
        has_position = fix_type >= mavlink.GPS_FIX_TYPE_2D_FIX and position.lat != "" and position.lon != ""
        hdop = self._hdop if math.isfinite(self._hdop) else 99.99
        eph = hdop * UERE_M.get(fix_type, math.inf) if has_position else math.inf
        return GpsFix(
            time_s=self._now_s() - self._latency_s,
            lat_deg=float(position.lat) if has_position else 0.0,
            lon_deg=float(position.lon) if has_position else 0.0,
            alt_m=_number(position.alt) if has_position and position.alt != "" else 0.0,
            vel_ned_m_s=velocity if has_position else (0.0, 0.0, 0.0),
            fix_type=fix_type,
            satellites=int(position.numSV) if position.numSV != "" else 0,
            eph_m=eph,
            epv_m=eph * 1.5,
        )

    def _fix_type(self, position: NMEAMessage) -> int:
        quality = int(position.quality) if position.quality != "" else 0
        fix_type = _QUALITY_FIX.get(quality, mavlink.GPS_FIX_TYPE_NO_FIX)
        if fix_type == mavlink.GPS_FIX_TYPE_3D_FIX and self._nav_mode == 2:
            return mavlink.GPS_FIX_TYPE_2D_FIX
        return fix_type


def _number(value: object) -> float:
    """A numeric NMEA field, NaN when empty."""
    return float(value) if value != "" and value is not None else math.nan


def _velocity(speed_m_s: float, course_deg: float) -> tuple[float, float, float]:
    """North, east, down from speed over ground and true course (no course: standing still)."""
    if not math.isfinite(speed_m_s):
        return (0.0, 0.0, 0.0)
    if not math.isfinite(course_deg):
        course_deg = 0.0
    course = math.radians(course_deg)
    return (speed_m_s * math.cos(course), speed_m_s * math.sin(course), 0.0)
