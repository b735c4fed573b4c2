"""The estimator front end: compass offsets, declination, GPS timeout, dt and the NavState it assembles.

Tested through the public behaviour every estimator offers (``on_imu``, ``on_gps``,
``nav_state``, ``position_ok``, ``declination_rad``, ``attitude``), built as the vehicle
builds it from a registry of the declared parameters.

Known answers come from a level boat at rest in a field of 47.5 uT dipping 60 deg (Italy):
horizontal H = 23.75 uT, vertical Z = 41.14 uT. At magnetic heading psi the body (FRD) field
is (H cos psi, -H sin psi, Z) and a level compass reads atan2(-m_y, m_x) = psi. The first
accepted sample initialises the heading filter to that reading, so the first estimate is
it exactly; the declination is added on output: yaw = psi + declination.
"""

import math
from datetime import datetime, timezone

import pytest

from mavboat.algorithms import build_estimator
from mavboat.parameters import declared_params
from mavboat.state import GpsFix, ImuSample

DATE = datetime(2026, 6, 1, tzinfo=timezone.utc)  # the magnetic model's epoch for these tests
GRAVITY = 9.80665
FIELD_T, DIP_RAD = 47.5e-6, math.radians(60.0)
H_T, Z_T = FIELD_T * math.cos(DIP_RAD), FIELD_T * math.sin(DIP_RAD)
LEVEL = (0.0, 0.0, -GRAVITY)  # specific force of a level boat at rest, FRD
MILLIGAUSS = 1e-7  # tesla

VICCHIO = (43.936445, 11.465400)
AUCKLAND = (-36.85, 174.76)
# WMM-2025 at sea level on 2026-06-01 (decimal year 2026.414), east positive:
VICCHIO_DECLINATION_DEG = 4.01
AUCKLAND_DECLINATION_DEG = 20.31


def estimator(**values):
    """The estimator EST_TYPE selects, with ``values`` set first."""
    params = declared_params()
    for name, value in values.items():
        params.set(name, value)
    return build_estimator(params, DATE), params


def field_at(psi_rad: float) -> tuple[float, float, float]:
    """The body field of a level boat at magnetic heading ``psi_rad``."""
    return (H_T * math.cos(psi_rad), -H_T * math.sin(psi_rad), Z_T)


def imu(time_s: float, mag_t=field_at(0.0), gyro=(0.0, 0.0, 0.0), accel=LEVEL) -> ImuSample:
    return ImuSample(time_s, accel, gyro, mag_t)


def fix(time_s: float, lat_lon=VICCHIO, fix_type: int = 3, alt_m: float = 0.0, vel=(0.0, 0.0, 0.0)) -> GpsFix:
    return GpsFix(time_s, lat_lon[0], lat_lon[1], alt_m, vel, fix_type, 12, 0.8, 1.2)


def test_there_is_no_state_before_the_first_imu_sample():
    est, _ = estimator()
    assert est.attitude is None and est.nav_state(0.0) is None
    est.on_gps(fix(0.0))
    assert est.nav_state(0.0) is None


def test_a_level_compass_gives_the_magnetic_heading_with_no_declination_before_a_fix():
    """psi = 30 deg, no fix yet, COMPASS_AUTODEC = 1: the declination is not known (0), yaw = 30 deg."""
    est, _ = estimator()
    est.on_imu(imu(1.0, field_at(math.radians(30.0))))
    assert est.declination_rad == 0.0
    assert math.degrees(est.nav_state(1.0).yaw_rad) == pytest.approx(30.0, abs=1e-9)


def test_compass_offsets_are_added_to_the_raw_field_in_milligauss():
    """A hard-iron bias of (-100, +50, 0) mGauss = (-10, +5, 0) uT on a boat heading magnetic east:
    raw = (0 - 10, -23.75 + 5, 41.14) uT reads atan2(18.75, -10) = 118.07 deg; with
    COMPASS_OFS_X = 100, COMPASS_OFS_Y = -50 (added to the raw field) it reads 90 deg."""
    east = field_at(math.pi / 2)
    raw = (east[0] - 100 * MILLIGAUSS, east[1] + 50 * MILLIGAUSS, east[2])
    uncorrected, _ = estimator()
    uncorrected.on_imu(imu(1.0, raw))
    assert math.degrees(uncorrected.attitude.yaw_rad) == pytest.approx(180.0 - math.degrees(math.atan(18.75 / 10.0)),
                                                                       abs=1e-6)
    assert math.degrees(uncorrected.attitude.yaw_rad) == pytest.approx(118.07, abs=0.01)
    corrected, _ = estimator(COMPASS_OFS_X=100.0, COMPASS_OFS_Y=-50.0)
    corrected.on_imu(imu(1.0, raw))
    assert math.degrees(corrected.attitude.yaw_rad) == pytest.approx(90.0, abs=1e-6)


def test_compass_offsets_set_after_start_apply_to_the_next_sample():
    """Heading magnetic east with 4 uT too much on x and 8 uT too little on z: uncorrected the
    compass reads atan2(23.75, 4) = 80.44 deg; COMPASS_OFS_X = -40, COMPASS_OFS_Z = +80 mGauss,
    set after the estimator was built, bring it back to 90 deg."""
    east = field_at(math.pi / 2)
    raw = (east[0] + 4e-6, east[1], east[2] - 8e-6)
    uncorrected, _ = estimator()
    uncorrected.on_imu(imu(1.0, raw))
    assert math.degrees(uncorrected.attitude.yaw_rad) == pytest.approx(math.degrees(math.atan2(23.75, 4.0)), abs=1e-6)
    est, params = estimator()
    params.set("COMPASS_OFS_X", -40.0)
    params.set("COMPASS_OFS_Z", 80.0)
    est.on_imu(imu(1.0, raw))
    assert math.degrees(est.attitude.yaw_rad) == pytest.approx(90.0, abs=1e-6)
    assert est.attitude.mag_accepted


def test_the_first_good_fix_sets_the_declination_from_the_world_magnetic_model():
    """At Lake Vicchio, WMM-2025 gives +4.01 deg (the thesis used a fixed +2 deg for Italy);
    a boat heading magnetic north then points 4.01 deg true."""
    est, _ = estimator()
    est.on_gps(fix(1.0))
    assert math.degrees(est.declination_rad) == pytest.approx(VICCHIO_DECLINATION_DEG, abs=0.01)
    est.on_imu(imu(1.0, field_at(0.0)))
    assert math.degrees(est.nav_state(1.0).yaw_rad) == pytest.approx(VICCHIO_DECLINATION_DEG, abs=0.01)


def test_south_of_the_equator_the_declination_is_the_models_there():
    """Auckland: +20.31 deg east (WMM-2025, 2026.4)."""
    est, _ = estimator()
    est.on_gps(fix(1.0, AUCKLAND))
    assert math.degrees(est.declination_rad) == pytest.approx(AUCKLAND_DECLINATION_DEG, abs=0.01)


def test_a_fix_without_3d_does_not_set_the_declination_and_later_fixes_do_not_move_it():
    est, _ = estimator()
    est.on_gps(fix(1.0, AUCKLAND, fix_type=2))
    assert est.declination_rad == 0.0
    est.on_gps(fix(2.0, VICCHIO))
    est.on_gps(fix(3.0, AUCKLAND))  # the boat does not cross the world between two fixes
    assert math.degrees(est.declination_rad) == pytest.approx(VICCHIO_DECLINATION_DEG, abs=0.01)


def test_with_compass_autodec_off_compass_dec_is_used_before_and_after_a_fix():
    """COMPASS_AUTODEC = 0, COMPASS_DEC = 0.05 rad: 0.05 throughout, and a boat heading magnetic
    north points 0.05 rad true."""
    est, _ = estimator(COMPASS_AUTODEC=0, COMPASS_DEC=0.05)
    assert est.declination_rad == pytest.approx(0.05, rel=1e-6)
    est.on_gps(fix(1.0))
    assert est.declination_rad == pytest.approx(0.05, rel=1e-6)
    est.on_imu(imu(1.0))
    assert est.nav_state(1.0).yaw_rad == pytest.approx(0.05, rel=1e-6)


def test_switching_compass_autodec_and_compass_dec_at_run_time_takes_effect_at_once():
    """WMM (4.01 deg) -> AUTODEC 0 with COMPASS_DEC 0 -> COMPASS_DEC -0.1 rad -> AUTODEC 1: back to 4.01 deg,
    the model's answer at the first fix remembered."""
    est, params = estimator()
    est.on_gps(fix(1.0))
    params.set("COMPASS_AUTODEC", 0)
    assert est.declination_rad == 0.0
    params.set("COMPASS_DEC", -0.1)
    assert est.declination_rad == pytest.approx(-0.1, rel=1e-6)
    est.on_imu(imu(1.0))
    assert est.attitude.yaw_rad == pytest.approx(-0.1, rel=1e-6)
    params.set("COMPASS_AUTODEC", 1)
    assert math.degrees(est.declination_rad) == pytest.approx(VICCHIO_DECLINATION_DEG, abs=0.01)


def test_the_thesis_estimator_uses_its_fixed_two_degrees_everywhere():
    """EST_TYPE = 1: +2 deg before any fix, at Auckland (where the model says 20.31) and whatever
    COMPASS_AUTODEC / COMPASS_DEC say."""
    est, params = estimator(EST_TYPE=1)
    assert math.degrees(est.declination_rad) == pytest.approx(2.0, abs=1e-9)
    est.on_gps(fix(1.0, AUCKLAND))
    params.set("COMPASS_AUTODEC", 0)
    params.set("COMPASS_DEC", 0.3)
    assert math.degrees(est.declination_rad) == pytest.approx(2.0, abs=1e-9)
    est.on_imu(imu(1.0))
    assert math.degrees(est.attitude.yaw_rad) == pytest.approx(2.0, abs=1e-6)


def test_the_position_is_trusted_for_gps_timeout_after_the_last_3d_fix():
    """GPS_TIMEOUT = 1 s: a fix at t = 10 s is good up to t = 11 s inclusive, not at 11.01 s;
    with GPS_TIMEOUT = 3 s up to 13 s."""
    est, params = estimator()
    assert not est.position_ok(0.0)
    est.on_gps(fix(10.0))
    assert est.position_ok(10.5) and est.position_ok(11.0) and not est.position_ok(11.01)
    params.set("GPS_TIMEOUT", 3.0)
    assert est.position_ok(12.9) and not est.position_ok(13.1)


def test_a_fix_that_is_not_3d_is_not_a_position():
    est, _ = estimator()
    est.on_gps(fix(10.0, fix_type=2))
    assert not est.position_ok(10.0)


def test_the_nav_state_pairs_the_attitude_with_the_latest_fix():
    """A boat heeled 10 deg to starboard (f = (0, -g sin 10, -g cos 10)), heading magnetic north
    (body field (H, Z sin 10, Z cos 10)), its heading turning at 0.02 rad/s (body rates
    (0, 0.02 sin 10, 0.02 cos 10): the heel keeps, the pitch stays 0), with a fix 0.3 s old moving
    (1.0, -0.5, 0.1) m/s: every field of the NavState is the sum of those parts."""
    roll = math.radians(10.0)
    est, _ = estimator(COMPASS_AUTODEC=0, COMPASS_DEC=0.0)
    est.on_gps(fix(4.7, (43.9, 11.4), alt_m=2.5, vel=(1.0, -0.5, 0.1)))
    accel = (0.0, -GRAVITY * math.sin(roll), -GRAVITY * math.cos(roll))
    gyro = (0.0, 0.02 * math.sin(roll), 0.02 * math.cos(roll))
    est.on_imu(imu(5.0, (H_T, Z_T * math.sin(roll), Z_T * math.cos(roll)), gyro=gyro, accel=accel))
    state = est.nav_state(5.0)
    assert state.time_s == 5.0
    assert (state.lat_deg, state.lon_deg, state.alt_m, state.vel_ned_m_s) == (43.9, 11.4, 2.5, (1.0, -0.5, 0.1))
    assert state.position_ok
    assert math.degrees(state.roll_rad) == pytest.approx(10.0, abs=1e-6)
    assert state.pitch_rad == pytest.approx(0.0, abs=1e-9)
    assert state.yaw_rad == pytest.approx(0.0, abs=1e-6)  # the tilt-compensated compass: north
    assert state.rates_rad_s == pytest.approx(gyro, abs=1e-12)
    assert state.attitude_ok == est.attitude.healthy
    assert state.ground_speed_m_s == pytest.approx(math.hypot(1.0, -0.5))


def test_without_a_fix_the_nav_state_has_no_position_and_no_velocity():
    est, _ = estimator()
    est.on_imu(imu(1.0))
    state = est.nav_state(1.0)
    assert math.isnan(state.lat_deg) and math.isnan(state.lon_deg) and math.isnan(state.alt_m)
    assert state.vel_ned_m_s == (0.0, 0.0, 0.0) and not state.position_ok


def test_the_imu_step_is_the_time_between_samples_and_nominal_when_that_is_not_usable():
    """With the compass gated out (a zero field) the heading integrates the gyro alone:
    yaw = r * sum(dt), r = 0.5 rad/s. The steps are: first sample 0.01 (nominal), +0.05 s -> 0.05,
    the same time again (0) -> 0.01, a 1 s gap (over 0.2 s) -> 0.01, time going back -> 0.01:
    yaw = 0.5 * (0.01 + 0.05 + 0.01 + 0.01 + 0.01) = 0.045 rad."""
    est, _ = estimator()
    no_field = (0.0, 0.0, 0.0)
    expected = 0.0
    for time_s, dt_s in ((100.0, 0.01), (100.05, 0.05), (100.05, 0.01), (101.05, 0.01), (100.9, 0.01)):
        est.on_imu(imu(time_s, no_field, gyro=(0.0, 0.0, 0.5)))
        expected += 0.5 * dt_s
        assert est.attitude.yaw_rad == pytest.approx(expected, abs=1e-9), time_s
    assert expected == pytest.approx(0.045)
    assert not est.attitude.mag_accepted
