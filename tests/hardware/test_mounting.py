"""Mounting: the IMU board's rotation into the hull's axes, the antenna's lever arm."""

from __future__ import annotations

import math

import pytest

from mavboat.hal.mounting import at_imu, rotate, rotation_matrix
from mavboat.state import GpsFix


def test_a_board_turned_round_reads_forward_as_forward() -> None:
    turned = rotation_matrix(0.0, 0.0, math.pi)
    assert rotate(turned, (-1.0, 0.0, -9.8)) == pytest.approx((1.0, 0.0, -9.8))


def test_a_board_upside_down() -> None:
    flipped = rotation_matrix(math.pi, 0.0, 0.0)
    assert rotate(flipped, (0.0, 0.0, 9.8)) == pytest.approx((0.0, 0.0, -9.8), abs=1e-9)


def test_the_antenna_forward_of_the_imu_facing_east_across_the_meridian() -> None:
    fix = GpsFix(0.0, -16.78, -179.99999, 1.0, (0.0, 0.0, 0.0), 3, 10, 1.0, 1.5)
    moved = at_imu(fix, (2.0, 0.0, -0.5), yaw_rad=math.pi / 2)
    assert moved.lon_deg > 179.0, "wrapped across the meridian"
    east_m = ((fix.lon_deg - moved.lon_deg + 180.0) % 360.0 - 180.0) * math.pi / 180 * 6378137.0 * math.cos(math.radians(-16.78))
    assert east_m == pytest.approx(2.0, rel=1e-3) and moved.lat_deg == pytest.approx(fix.lat_deg)
    assert moved.alt_m == pytest.approx(0.5)
    assert at_imu(fix, (2.0, 0.0, 0.0), None) is fix
