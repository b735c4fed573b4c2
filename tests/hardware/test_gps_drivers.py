"""The GPS drivers on generated NMEA and UBX: fixes, talkers, fix types, checksums, split reads."""

from __future__ import annotations

import math

import pytest

from mavboat.hal.nmea_gps import MTK_10HZ, NmeaGps
from mavboat.hal.ubx_gps import UbxGps, configuration_commands
from mavboat.mavlink import mavlink
from tests.hardware.feeders import Fix, nmea_epoch, ubx_nav_pvt

FIJI = Fix(-16.7812345, 179.9999876, 2.5, (1.0, -0.5, 0.0), satellites=11)


def clock(now: float = 10.0):
    return lambda: now


@pytest.mark.parametrize("talker", ["GN", "GP", "GL", "GA", "BD"])
def test_an_nmea_epoch_is_one_fix_at_arrival_less_latency(talker: str) -> None:
    gps = NmeaGps(clock(10.0), latency_s=0.1)
    (fix,) = gps.feed(nmea_epoch(FIJI, 43200.1, talker))
    assert fix.time_s == pytest.approx(9.9)
    assert fix.lat_deg == pytest.approx(FIJI.lat_deg, abs=1e-7)
    assert fix.lon_deg == pytest.approx(FIJI.lon_deg, abs=1e-7)
    assert fix.alt_m == pytest.approx(2.5)
    assert fix.vel_ned_m_s[0] == pytest.approx(1.0, abs=0.01) and fix.vel_ned_m_s[1] == pytest.approx(-0.5, abs=0.01)
    assert fix.fix_type == mavlink.GPS_FIX_TYPE_3D_FIX and fix.satellites == 11
    assert fix.eph_m == pytest.approx(0.8 * 2.5)


def test_nmea_west_and_north_and_byte_by_byte() -> None:
    gps = NmeaGps(clock(), 0.0)
    data = nmea_epoch(Fix(64.9, -179.99, 0.0, (0.0, 0.0, 0.0)), 100.0) + nmea_epoch(Fix(64.9, -179.99, 0.0, (0.0, 0.0, 0.0)), 100.1)
    fixes = [f for b in data for f in gps.feed(bytes([b]))]
    assert len(fixes) == 2
    assert fixes[0].lat_deg == pytest.approx(64.9) and fixes[0].lon_deg == pytest.approx(-179.99)


@pytest.mark.parametrize("fix_type", [mavlink.GPS_FIX_TYPE_DGPS, mavlink.GPS_FIX_TYPE_RTK_FLOAT, mavlink.GPS_FIX_TYPE_RTK_FIXED])
def test_nmea_quality_gives_the_rtk_fix_types(fix_type: int) -> None:
    (fix,) = NmeaGps(clock(), 0.0).feed(nmea_epoch(FIJI._replace(fix_type=fix_type), 1.0))
    assert fix.fix_type == fix_type


def test_a_bad_checksum_is_counted_and_dropped() -> None:
    gps = NmeaGps(clock(), 0.0)
    epoch = bytearray(nmea_epoch(FIJI, 1.0))
    gga = epoch.index(b"GGA")
    epoch[gga + 12] ^= 0x01  # a digit of the time flipped: the checksum no longer matches
    assert gps.feed(bytes(epoch)) == []
    assert gps.counts.bad_checksum == 1
    assert len(gps.feed(nmea_epoch(FIJI, 1.1))) == 1


def test_no_fix_is_no_position() -> None:
    (fix,) = NmeaGps(clock(), 0.0).feed(nmea_epoch(FIJI._replace(fix_type=1), 1.0))
    assert not fix.has_fix and math.isinf(fix.eph_m)


def test_mtk_commands_are_checksummed_sentences() -> None:
    assert MTK_10HZ[1] == b"$PMTK220,100*2F\r\n"


@pytest.mark.parametrize("fix_type", [3, 5, 6])
def test_ubx_nav_pvt_with_rtk(fix_type: int) -> None:
    gps = UbxGps(clock(5.0), latency_s=0.05)
    noise = b"\xb5\x00junk$GPGGA,\r\n"
    (fix,) = gps.feed(noise + ubx_nav_pvt(FIJI._replace(fix_type=fix_type, eph_m=0.02), 1.0))
    assert fix.fix_type == fix_type
    assert fix.time_s == pytest.approx(4.95)
    assert fix.lat_deg == pytest.approx(FIJI.lat_deg, abs=1e-7) and fix.lon_deg == pytest.approx(FIJI.lon_deg, abs=1e-7)
    assert fix.eph_m == pytest.approx(0.02) and fix.vel_ned_m_s == pytest.approx((1.0, -0.5, 0.0))


def test_ubx_bad_checksum_and_split_frames() -> None:
    gps = UbxGps(clock(), 0.0)
    frame = bytearray(ubx_nav_pvt(FIJI, 1.0))
    frame[-1] ^= 0xFF
    assert gps.feed(bytes(frame)) == [] and gps.counts.bad_checksum == 1
    good = ubx_nav_pvt(FIJI, 1.1)
    assert gps.feed(good[:30]) == []
    assert len(gps.feed(good[30:])) == 1


def test_ubx_configuration_is_three_frames() -> None:
    commands = configuration_commands()
    assert len(commands) == 3 and all(c.startswith(b"\xb5\x62\x06") for c in commands)
