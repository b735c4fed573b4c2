"""The gyro-aided attitude filter against synthetic truth: waves and turns, the compass gate,
the turn's centripetal acceleration, the course over ground."""

import math

import numpy as np
import pytest

from estimators.gyro_attitude import EARTH_WIDE_GATE, FieldGate, GyroAttitudeFilter, velocity_slope
from tests.estimators.synthetic_attitude import (
    DIP_RAD,
    EARTH_FIELD_T,
    GRAVITY_M_S2,
    SensorErrors,
    earth_field_ned,
    field_body,
    imu_samples,
    wave_and_turn_motion,
    wrapped_difference_rad,
)

ITALY = FieldGate(EARTH_FIELD_T, DIP_RAD)


def sail(motion, errors, seed=3, gate=ITALY):
    """Run the filter along a synthetic motion; the estimates' (roll, pitch, yaw, biases) per sample."""
    accel, gyro, mag = imu_samples(motion, earth_field_ned(), errors, np.random.default_rng(seed))
    ahrs = GyroAttitudeFilter()
    ahrs.expect_field(gate)
    out = []
    for a, g, m in zip(accel, gyro, mag):
        est = ahrs.update(tuple(a), tuple(g), tuple(m), motion.dt_s, 0.0)
        out.append((est.roll_rad, est.pitch_rad, est.yaw_rad, *est.gyro_bias_rad_s))
    return np.array(out), ahrs


def research_errors(bias_deg_s=(0.5, -0.5, 0.5)):
    """Sensor noise as the research trajectory has it (section 3.2), a residual gyro bias of 0.5 deg/s."""
    return SensorErrors(gyro_bias_rad_s=np.radians(bias_deg_s), gyro_noise_rad_s=math.radians(0.21),
                        accel_noise_m_s2=0.04, mag_noise_t=2e-7, mag_hard_iron_t=np.zeros(3),
                        mag_soft_iron=np.eye(3))


def test_through_waves_and_turns_the_heading_stays_within_a_degree_and_the_biases_are_found():
    """The research trajectory: wave roll 4 deg at 0.7 Hz, pitch 2 deg at 0.9 Hz, five turns of
    0.3-0.6 rad/s, gyro biased 0.5 deg/s on every axis. After a minute to find the biases, the
    heading is within 1 deg RMS of the truth (the research's gyro-aided filters: 0.7-1.9 deg;
    the accelerometer-tilted compass: 4 deg) and each bias within 0.05 deg/s."""
    turns = [(60.0, 0.3), (70.0, 0.0), (90.0, -0.6), (97.0, 0.0), (120.0, 0.45), (130.0, 0.0),
             (150.0, -0.3), (165.0, 0.0), (190.0, 0.6), (196.0, 0.0)]
    motion = wave_and_turn_motion(240.0, 100.0, 0.3, turns)
    out, _ = sail(motion, research_errors())
    settled = motion.time_s >= 60.0
    heading_error = np.degrees(wrapped_difference_rad(out[settled, 2], motion.yaw_rad[settled]))
    assert np.sqrt(np.mean(heading_error ** 2)) < 1.0
    assert np.degrees(np.abs(out[-1, 3:6] - np.radians(0.5) * np.array([1, -1, 1]))) == pytest.approx(
        [0.0, 0.0, 0.0], abs=0.05)
    tilt_error = np.degrees(np.hypot(out[settled, 0] - motion.roll_rad[settled],
                                     out[settled, 1] - motion.pitch_rad[settled]))
    assert np.sqrt(np.mean(tilt_error ** 2)) < 0.3


def test_the_gate_accepts_the_expected_field_and_refuses_a_wrong_strength_or_dip():
    """Level, at magnetic north: (H, 0, Z) of the expected 47.5 uT dipping 60 deg passes; 20 % stronger,
    or dipping 70 deg at the same strength, does not. Before the place is known any Earth field passes."""
    def level(total, dip):
        return total * math.cos(dip), 0.0, total * math.sin(dip)

    assert ITALY.accepts(*level(EARTH_FIELD_T, DIP_RAD))
    assert not ITALY.accepts(*level(1.2 * EARTH_FIELD_T, DIP_RAD))
    assert not ITALY.accepts(*level(EARTH_FIELD_T, math.radians(70.0)))
    assert EARTH_WIDE_GATE.accepts(*level(25e-6, math.radians(-70.0)))  # far south: weak, pointing up


def test_a_refused_compass_sample_leaves_the_heading_to_the_gyro():
    """Level at rest heading 0: a sample pointing magnetic east but twice too strong is refused, counted,
    and the heading stays 0."""
    ahrs = GyroAttitudeFilter()
    ahrs.expect_field(ITALY)
    level = (0.0, 0.0, -GRAVITY_M_S2)
    north = tuple(field_body(earth_field_ned(), 0.0, 0.0, 0.0))
    ahrs.update(level, (0.0, 0.0, 0.0), north, 0.01, 0.0)
    east_doubled = tuple(2.0 * field_body(earth_field_ned(), 0.0, 0.0, math.pi / 2))
    est = ahrs.update(level, (0.0, 0.0, 0.0), east_doubled, 0.01, 0.0)
    assert not est.mag_accepted and ahrs.mag_rejections == 1
    assert est.yaw_rad == pytest.approx(0.0, abs=1e-12)


def steady_turn_roll_deg(with_velocity: bool) -> float:
    """Level boat heading north at 1.5 m/s, turning to starboard at 0.5 rad/s for 20 s: the
    accelerometer feels the centripetal 0.75 m/s^2 to starboard (f_y = +r u) besides gravity."""
    ahrs = GyroAttitudeFilter()
    ahrs.expect_field(ITALY)
    speed, rate, dt = 1.5, 0.5, 0.01
    yaw = 0.0
    for _ in range(2000):
        force = (0.0, rate * speed, -GRAVITY_M_S2)
        mag = tuple(field_body(earth_field_ned(), 0.0, 0.0, yaw))
        if with_velocity:
            ahrs.set_ground_motion((speed * math.cos(yaw), speed * math.sin(yaw)))
        est = ahrs.update(force, (0.0, 0.0, rate), mag, dt, 0.0)
        yaw = math.remainder(yaw + rate * dt, 2 * math.pi)
    return math.degrees(est.roll_rad)


def test_the_turns_centripetal_acceleration_is_taken_out_given_the_velocity_over_ground():
    """Uncorrected the apparent vertical leans atan(0.75 / 9.81) = 4.4 deg out of the turn, and the
    estimate with it (a little more: the roll bias state takes part of the steady disagreement);
    given the velocity the filter keeps the boat level."""
    assert steady_turn_roll_deg(with_velocity=True) == pytest.approx(0.0, abs=0.05)
    assert -5.5 < steady_turn_roll_deg(with_velocity=False) < -4.0


def test_a_course_over_ground_pulls_the_heading_by_the_kalman_gain():
    """Level at rest, heading 0 from the compass: a course of 2 deg moves the heading toward it by
    the gain P / (P + sigma^2), between 0 and 2 deg, and returns the innovation."""
    ahrs = GyroAttitudeFilter()
    ahrs.expect_field(ITALY)
    north = tuple(field_body(earth_field_ned(), 0.0, 0.0, 0.0))
    assert ahrs.fuse_course(0.1) is None  # no heading yet
    for _ in range(100):
        ahrs.update((0.0, 0.0, -GRAVITY_M_S2), (0.0, 0.0, 0.0), north, 0.01, 0.0)
    before = ahrs.heading_rad
    innovation = ahrs.fuse_course(math.radians(2.0))
    assert innovation == pytest.approx(math.radians(2.0) - before)
    assert 0.0 < ahrs.heading_rad - before < math.radians(2.0)


def test_the_velocity_slope_is_the_least_squares_rate():
    """v = (1 + 0.5 t, -0.2 t) sampled at 10 Hz gives (0.5, -0.2) m/s^2; fewer than three samples give 0."""
    times = [0.0, 0.1, 0.2, 0.3, 0.4]
    assert velocity_slope(times, [(1.0 + 0.5 * t, -0.2 * t) for t in times]) == pytest.approx((0.5, -0.2))
    assert velocity_slope(times[:2], [(0.0, 0.0), (1.0, 1.0)]) == (0.0, 0.0)


def align_at_rest(dip_deg: float, bias_deg_s=(0.3, -0.3, 0.2), duration_s: float = 6.0):
    """A boat floating still on a ripple (roll 0.3 deg, pitch 0.2 deg) under a field of ``dip_deg``:
    the first healthy time, s, and the roll and pitch bias errors then, deg/s."""
    motion = wave_and_turn_motion(duration_s, 100.0, 0.3, [], math.radians(0.3), 1.0, math.radians(0.2), 1.0)
    errors = research_errors(bias_deg_s)
    accel, gyro, mag = imu_samples(motion, earth_field_ned(dip_rad=math.radians(dip_deg)), errors,
                                   np.random.default_rng(5))
    ahrs = GyroAttitudeFilter()
    ahrs.expect_field(FieldGate(EARTH_FIELD_T, math.radians(dip_deg)))
    for time_s, a, g, m in zip(motion.time_s, accel, gyro, mag):
        est = ahrs.update(tuple(a), tuple(g), tuple(m), motion.dt_s, 0.0)
        if est.healthy:
            bias_error = np.degrees(np.array(est.gyro_bias_rad_s[:2]) - np.radians(bias_deg_s[:2]))
            return float(time_s), bias_error
    return math.inf, None


@pytest.mark.parametrize("dip_deg", [60.0, 81.0])
def test_at_rest_the_estimate_is_healthy_once_the_roll_and_pitch_biases_are_learnt(dip_deg):
    """Still, the accelerometer is trusted as the tilt sensor it then is: the roll and pitch gyro
    biases (0.3 deg/s, which at 81 deg of dip would mislead the compass by a few degrees within
    seconds of a start) are found to within twice the alignment's bound (0.15 deg/s at 60 deg,
    0.043 deg/s at 81 deg) before the estimate says it is healthy, within a second at 60 deg and
    about two at 81 deg."""
    healthy_at_s, bias_error = align_at_rest(dip_deg)
    bound_deg_s = 0.15 / max(1.0, math.tan(math.radians(dip_deg)) / math.tan(math.radians(60.0)))
    assert healthy_at_s < (1.2 if dip_deg == 60.0 else 3.0)
    assert np.max(np.abs(bias_error)) < 2.0 * bound_deg_s


def test_the_alignment_takes_longer_where_the_field_dips_more_steeply():
    """The bound on the tilt biases is scaled by tan(60 deg) / tan(dip): 81 deg waits longer."""
    assert align_at_rest(81.0)[0] > 1.5 * align_at_rest(60.0)[0]

