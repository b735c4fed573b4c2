"""The position and velocity filter: late fixes met at their own time, glitches refused, an outage
reported as it grows, and the IMU's acceleration in north-east axes."""

import math

import pytest

from estimators.position_velocity import (
    PositionVelocityFilter,
    PositionVelocityTuning,
    horizontal_acceleration_ne,
)

GRAVITY = 9.80665
DELAY_S = 0.15
SPEED = (1.2, -0.5)  # m/s north, east


def truth(time_s: float) -> tuple[float, float]:
    return SPEED[0] * time_s, SPEED[1] * time_s


def cruise(flt: PositionVelocityFilter, start_s: float, end_s: float, glitch=(0.0, 0.0),
           glitch_window=(math.inf, math.inf), gps=True) -> None:
    """IMU samples at 100 Hz (no acceleration), fixes at 10 Hz reporting the truth DELAY_S old."""
    for step in range(round(start_s * 100), round(end_s * 100)):
        time_s = (step + 1) * 0.01
        flt.predict(time_s, 0.01, (0.0, 0.0))
        if gps and (step + 1) % 10 == 0:
            data_time = time_s - DELAY_S
            north, east = truth(data_time)
            if glitch_window[0] <= time_s < glitch_window[1]:
                north, east = north + glitch[0], east + glitch[1]
            flt.fuse(data_time, (north, east), SPEED, 2.0, 0.2)


def test_a_late_fix_is_brought_up_to_now():
    """Every fix is 0.15 s old: the output is where the boat is now, not where the fix says."""
    flt = PositionVelocityFilter()
    flt.fuse(0.0, truth(0.0), SPEED, 2.0, 0.2)
    cruise(flt, 0.0, 20.0)
    est = flt.estimate(20.0)
    assert (est.north_m, est.east_m) == pytest.approx(truth(20.0), abs=0.02)
    assert (est.v_north_m_s, est.v_east_m_s) == pytest.approx(SPEED, abs=1e-3)


def test_a_20_m_glitch_for_10_s_is_refused_and_moves_the_estimate_by_less_than_3_m():
    flt = PositionVelocityFilter()
    flt.fuse(0.0, truth(0.0), SPEED, 2.0, 0.2)
    cruise(flt, 0.0, 30.0)
    cruise(flt, 30.0, 42.0, glitch=(20.0, 0.0), glitch_window=(30.0, 40.0))
    est = flt.estimate(42.0)
    assert math.dist((est.north_m, est.east_m), truth(42.0)) < 3.0
    assert not flt.refusing_position  # accepted again once the jump is gone


def test_a_jump_that_lasts_resets_the_position_to_the_gps():
    """Refused for glitch_reset_s (5 s here), a 20 m jump is taken as real."""
    flt = PositionVelocityFilter(PositionVelocityTuning(glitch_reset_s=5.0))
    flt.fuse(0.0, truth(0.0), SPEED, 2.0, 0.2)
    cruise(flt, 0.0, 10.0)
    cruise(flt, 10.0, 17.0, glitch=(20.0, 0.0), glitch_window=(10.0, math.inf))
    est = flt.estimate(17.0)
    assert est.north_m - truth(17.0)[0] == pytest.approx(20.0, abs=1.0)


def test_without_fixes_the_variance_grows_with_time():
    """The variance after 5, 10 and 20 s without GPS grows, by at least the velocity random walk's
    q t^3 / 3 (0.1 m^2/s^3: 33 m^2 after 10 s)."""
    flt = PositionVelocityFilter()
    flt.fuse(0.0, truth(0.0), SPEED, 2.0, 0.2)
    cruise(flt, 0.0, 20.0)
    variances = []
    for start, end in ((20.0, 25.0), (25.0, 30.0), (30.0, 40.0)):
        cruise(flt, start, end, gps=False)
        variances.append(flt.estimate(end).position_variance_m2)
    assert variances[0] < variances[1] < variances[2]
    assert variances[1] > 0.1 * 10.0 ** 3 / 3.0


@pytest.mark.parametrize("yaw_deg, expected", [(0.0, (1.0, 0.0)), (90.0, (0.0, 1.0)), (-135.0, (-0.7071, -0.7071))])
def test_the_imu_acceleration_is_rotated_to_north_east_and_gravity_removed(yaw_deg, expected):
    """A boat pitched 3 deg bow up accelerating forward at 1 m/s^2 reads f = R^T (a - g): in NED
    that is its forward acceleration along its heading."""
    pitch = math.radians(3.0)
    # f_body = R^T (a_n - g_n) with a_n = (cos yaw, sin yaw, 0), g_n = (0, 0, g), roll 0
    yaw = math.radians(yaw_deg)
    a_n = (math.cos(yaw), math.sin(yaw), 0.0)
    sp, cp, sy, cy = math.sin(pitch), math.cos(pitch), math.sin(yaw), math.cos(yaw)
    rows = ((cy * cp, -sy, cy * sp), (sy * cp, cy, sy * sp), (-sp, 0.0, cp))  # R_nb, roll 0
    d = (a_n[0], a_n[1], a_n[2] - GRAVITY)
    f_body = tuple(sum(rows[i][j] * d[i] for i in range(3)) for j in range(3))
    assert horizontal_acceleration_ne(f_body, 0.0, pitch, yaw) == pytest.approx(expected, abs=1e-4)
