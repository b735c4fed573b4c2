"""u-blox UBX (M8, M9, F9P) into GpsFix, with pyubx2: NAV-PVT only, RTK fix types included.

pyubx2 checks each frame's checksum and decodes NAV-PVT (degrees, mm, mm/s); this module
finds the frames in the byte stream and says what a fix is: ``fixType`` 2 or 3 with
``gnssFixOK``, upgraded to RTK float or fixed by ``carrSoln``. Frames of other classes
(ACKs, NMEA a receiver still sends) are skipped; a bad checksum is counted and dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from pyubx2 import SET, UBXMessage, UBXReader, VALCKSUM
from pyubx2.exceptions import UBXMessageError, UBXParseError, UBXTypeError

from mavboat.mavlink import mavlink
from mavboat.state import GpsFix

UBX_SYNC = b"\xb5\x62"
HEADER_BYTES = 6
CHECKSUM_BYTES = 2
MAX_PAYLOAD_BYTES = 1024
NAV_PVT = (0x01, 0x07)
MM = 1e-3
RATE_MS = 100
"""10 Hz navigation."""
_CARRIER_FIX = {1: mavlink.GPS_FIX_TYPE_RTK_FLOAT, 2: mavlink.GPS_FIX_TYPE_RTK_FIXED}


def configuration_commands() -> tuple[bytes, ...]:
    """NAV-PVT at 10 Hz on UART1, RTCM 3 accepted in, NMEA out off: for M9/F9 (CFG-VALSET) and M8 (CFG-RATE, CFG-MSG).

    Each generation ignores the other's messages (a NAK), so both go out.
    """
    valset = UBXMessage.config_set(1, 0, [
        ("CFG_RATE_MEAS", RATE_MS),
        ("CFG_MSGOUT_UBX_NAV_PVT_UART1", 1),
        ("CFG_UART1INPROT_RTCM3X", 1),
        ("CFG_UART1OUTPROT_UBX", 1),
        ("CFG_UART1OUTPROT_NMEA", 0),
    ])
    rate = UBXMessage("CFG", "CFG-RATE", SET, measRate=RATE_MS, navRate=1, timeRef=0)
    pvt = UBXMessage("CFG", "CFG-MSG", SET, msgClass=NAV_PVT[0], msgID=NAV_PVT[1], rateUART1=1, rateUSB=1)
    return tuple(m.serialize() for m in (valset, rate, pvt))


@dataclass
class UbxCounts:
    """Frames taken, and bad ones dropped."""

    good: int = 0
    """NAV-PVT frames that passed their checksum."""
    bad_checksum: int = 0
    unparsed: int = 0


class UbxGps:
    """Bytes from the receiver in, GpsFix out; timestamps from ``now_s`` less the receiver's latency."""

    def __init__(self, now_s: Callable[[], float], latency_s: float) -> None:
        self._now_s, self._latency_s = now_s, latency_s
        self._buffer = bytearray()
        self.counts = UbxCounts()

    def configure_commands(self) -> tuple[bytes, ...]:
        """What to send the receiver on connecting."""
        return configuration_commands()

    def feed(self, data: bytes) -> list[GpsFix]:
        """Take what the port gave; the fixes in it."""
        buffer = self._buffer
        buffer += data
        fixes: list[GpsFix] = []
        while True:
            start = buffer.find(UBX_SYNC)
            if start < 0:
                del buffer[:max(0, len(buffer) - 1)]  # keep a trailing 0xB5
                return fixes
            del buffer[:start]
            if len(buffer) < HEADER_BYTES:
                return fixes
            length = int.from_bytes(buffer[4:6], "little")
            if length > MAX_PAYLOAD_BYTES:
                del buffer[:2]
                self.counts.unparsed += 1
                continue
            end = HEADER_BYTES + length + CHECKSUM_BYTES
            if len(buffer) < end:
                return fixes
            frame = bytes(buffer[:end])
            if (frame[2], frame[3]) != NAV_PVT:
                del buffer[:end]
                continue
            try:
                msg = UBXReader.parse(frame, validate=VALCKSUM)
            except UBXParseError as exc:
                if "checksum" in str(exc):
                    self.counts.bad_checksum += 1
                else:
                    self.counts.unparsed += 1
                del buffer[:2]  # the sync bytes may have been data: look again just after them
                continue
            except (UBXMessageError, UBXTypeError, ValueError):
                self.counts.unparsed += 1
                del buffer[:2]
                continue
            del buffer[:end]
            self.counts.good += 1
            fixes.append(self._fix(msg))

    def _fix(self, pvt: UBXMessage) -> GpsFix:
        fix_type = fix_type_of(pvt.fixType, pvt.gnssFixOk, pvt.carrSoln)
        has_position = fix_type >= mavlink.GPS_FIX_TYPE_2D_FIX
        return GpsFix(
            time_s=self._now_s() - self._latency_s,
            lat_deg=float(pvt.lat),
            lon_deg=float(pvt.lon),
            alt_m=pvt.hMSL * MM,
            vel_ned_m_s=(pvt.velN * MM, pvt.velE * MM, pvt.velD * MM),
            fix_type=fix_type,
            satellites=int(pvt.numSV),
            eph_m=pvt.hAcc * MM if has_position else math.inf,
            epv_m=pvt.vAcc * MM if has_position else math.inf,
        )


def fix_type_of(ubx_fix_type: int, fix_ok: int, carrier_solution: int) -> int:
    """GPS_FIX_TYPE of NAV-PVT's fixType (2 = 2D, 3 = 3D, 4 = GNSS + dead reckoning), gnssFixOK and carrSoln."""
    if not fix_ok or ubx_fix_type not in (2, 3, 4):
        return mavlink.GPS_FIX_TYPE_NO_FIX
    if ubx_fix_type == 2:
        return mavlink.GPS_FIX_TYPE_2D_FIX
    return _CARRIER_FIX.get(carrier_solution, mavlink.GPS_FIX_TYPE_3D_FIX)
