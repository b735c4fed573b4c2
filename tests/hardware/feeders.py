"""GPS output generated from a fix, as a receiver sends it: NMEA (pynmeagps) or UBX NAV-PVT (pyubx2)."""

from __future__ import annotations

import datetime
import math
from typing import NamedTuple

from pynmeagps import GET as NMEA_GET, NMEAMessage
from pyubx2 import GET as UBX_GET, UBXMessage

KNOT_M_S = 1852.0 / 3600.0
_NMEA_QUALITY = {0: 0, 1: 0, 2: 1, 3: 1, 4: 2, 5: 5, 6: 4}
"""GPS_FIX_TYPE -> GGA quality."""


class Fix(NamedTuple):
    """What the feeder reports (SI, GPS_FIX_TYPE numbering)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: tuple[float, float, float]
    fix_type: int = 3
    satellites: int = 10
    eph_m: float = 1.5
    hdop: float = 0.8


def _utc(time_s: float) -> datetime.time:
    whole = int(time_s) % 86400
    return datetime.time(whole // 3600, whole // 60 % 60, whole % 60, int(round((time_s % 1.0) * 1e6)) % 1000000)


def nmea_epoch(fix: Fix, time_s: float, talker: str = "GN") -> bytes:
    """RMC, VTG, GGA, GSA of one epoch, in the MTK's order."""
    north, east, _ = fix.vel_ned_m_s
    speed_kn = math.hypot(north, east) / KNOT_M_S
    course = math.degrees(math.atan2(east, north)) % 360.0
    utc = _utc(time_s)
    lat, lon = fix.lat_deg, fix.lon_deg  # signed: pynmeagps writes the hemisphere letters
    ns, ew = ("N" if fix.lat_deg >= 0 else "S"), ("E" if fix.lon_deg >= 0 else "W")
    quality = _NMEA_QUALITY.get(fix.fix_type, 1)
    sentences = [
        NMEAMessage(talker, "RMC", NMEA_GET, time=utc, status="A" if quality else "V", lat=lat, NS=ns, lon=lon, EW=ew,
                    spd=speed_kn, cog=course, date=datetime.date(2026, 12, 16), posMode="A"),
        NMEAMessage(talker, "VTG", NMEA_GET, cogt=course, cogtUnit="T", sogn=speed_kn, sognUnit="N",
                    sogk=speed_kn * 1.852, sogkUnit="K", posMode="A"),
        NMEAMessage(talker, "GGA", NMEA_GET, time=utc, lat=lat, NS=ns, lon=lon, EW=ew, quality=quality,
                    numSV=fix.satellites, HDOP=fix.hdop, alt=fix.alt_m, altUnit="M", sep=0.0, sepUnit="M"),
        NMEAMessage(talker, "GSA", NMEA_GET, opMode="A", navMode=3 if quality else 1, PDOP=fix.hdop * 1.5,
                    HDOP=fix.hdop, VDOP=fix.hdop * 1.2),
    ]
    return b"".join(s.serialize() for s in sentences)


def ubx_nav_pvt(fix: Fix, time_s: float) -> bytes:
    """One NAV-PVT; fix types 5 and 6 as RTK float and fixed (carrSoln 1, 2)."""
    north, east, down = fix.vel_ned_m_s
    ubx_fix = 0 if fix.fix_type < 2 else 2 if fix.fix_type == 2 else 3
    carrier = {5: 1, 6: 2}.get(fix.fix_type, 0)
    msg = UBXMessage("NAV", "NAV-PVT", UBX_GET, iTOW=int(time_s * 1000) % 604800000, year=2026, month=12, day=16,
                     fixType=ubx_fix, gnssFixOk=1 if ubx_fix else 0, carrSoln=carrier, numSV=fix.satellites,
                     lon=fix.lon_deg, lat=fix.lat_deg, height=int(fix.alt_m * 1000), hMSL=int(fix.alt_m * 1000),
                     hAcc=int(fix.eph_m * 1000), vAcc=int(fix.eph_m * 1500), velN=int(north * 1000),
                     velE=int(east * 1000), velD=int(down * 1000), gSpeed=int(math.hypot(north, east) * 1000),
                     headMot=math.degrees(math.atan2(east, north)) % 360.0, sAcc=100, headAcc=1.0, pDOP=fix.hdop)
    return msg.serialize()
