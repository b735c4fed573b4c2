"""The angle/bias Kalman filter against the thesis's own equations and known behaviour."""

import math

import numpy as np
import pytest

from estimators.angle_bias_kalman import SEED_TUNING, AngleBiasKalman, AngleBiasTuning


class ThesisScalarFilter:
    """The thesis section 2.3 recursion, written out in degrees as the seed ran it."""

    def __init__(
        self, q_angle: float = 0.001, q_bias: float = 0.003, r_angle: float = 0.03
    ) -> None:
        self.q_angle, self.q_bias, self.r_angle = q_angle, q_bias, r_angle
        self.angle = 0.0
        self.bias = 0.0
        self.p = [[0.0, 0.0], [0.0, 0.0]]

    def get_angle(self, new_angle_deg: float, new_rate_deg_s: float, dt: float) -> float:
        p = self.p
        self.angle += dt * (new_rate_deg_s - self.bias)
        p[0][0] += dt * (dt * p[1][1] - p[0][1] - p[1][0] + self.q_angle)
        p[0][1] -= dt * p[1][1]
        p[1][0] -= dt * p[1][1]
        p[1][1] += self.q_bias * dt
        s = p[0][0] + self.r_angle
        k0, k1 = p[0][0] / s, p[1][0] / s
        y = new_angle_deg - self.angle
        self.angle += k0 * y
        self.bias += k1 * y
        p00, p01 = p[0][0], p[0][1]
        p[0][0] -= k0 * p00
        p[0][1] -= k0 * p01
        p[1][0] -= k1 * p00
        p[1][1] -= k1 * p01
        return self.angle


def test_radian_filter_is_the_seed_degree_filter_converted() -> None:
    """Same inputs in degrees (thesis recursion) and radians (ours): equal once converted."""
    rng = np.random.default_rng(7)
    reference = ThesisScalarFilter()
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False])
    for _ in range(2000):
        dt_s = rng.uniform(0.006, 0.012)
        rate_deg_s = rng.normal(0.0, 20.0)
        angle_deg = rng.normal(5.0, 3.0)
        expected_deg = reference.get_angle(angle_deg, rate_deg_s, dt_s)
        kalman.predict(np.array([math.radians(rate_deg_s)]), dt_s)
        kalman.update(np.array([math.radians(angle_deg)]))
        assert math.degrees(kalman.angles_rad[0]) == pytest.approx(expected_deg, abs=1e-9)
    assert math.degrees(kalman.biases_rad_s[0]) == pytest.approx(reference.bias, abs=1e-9)
    assert kalman.angle_variances_rad2[0] == pytest.approx(
        reference.p[0][0] * math.radians(1.0) ** 2, rel=1e-9
    )


def test_unit_of_the_constants_sets_the_variances_not_the_gains() -> None:
    """Read as radians, the seed's constants give the same angles but variances 3283x too big."""
    rng = np.random.default_rng(9)
    converted = AngleBiasKalman(SEED_TUNING, wraps=[False])
    misread = AngleBiasKalman(AngleBiasTuning(0.001, 0.003, 0.03), wraps=[False])
    for _ in range(500):
        rate, angle = rng.normal(0.0, 0.3), rng.normal(0.2, 0.02)
        for kalman in (converted, misread):
            kalman.predict(np.array([rate]), 0.01)
            kalman.update(np.array([angle]))
    assert converted.angles_rad[0] == pytest.approx(misread.angles_rad[0], abs=1e-12)
    ratio = misread.angle_variances_rad2[0] / converted.angle_variances_rad2[0]
    assert ratio == pytest.approx((180.0 / math.pi) ** 2, rel=1e-9)


def test_block_filter_equals_independent_filters() -> None:
    """One 3-channel filterpy filter matches three 1-channel filters, partial updates included."""
    rng = np.random.default_rng(11)
    wraps = [False, False, True]
    bank = AngleBiasKalman(SEED_TUNING, wraps=wraps)
    singles = [AngleBiasKalman(SEED_TUNING, wraps=[w]) for w in wraps]
    for step in range(1500):
        dt_s = 0.01 if step < 700 else 0.008
        rates = rng.normal(0.0, 0.5, 3)
        angles = np.array(
            [rng.normal(0.1, 0.05), rng.normal(-0.2, 0.05), rng.uniform(-math.pi, math.pi)]
        )
        if step % 7 == 0:
            angles[2] = math.nan
        if step % 11 == 0:
            angles[0] = math.nan
        bank.predict(rates, dt_s)
        bank.update(angles)
        for channel, single in enumerate(singles):
            single.predict(rates[channel : channel + 1], dt_s)
            single.update(angles[channel : channel + 1])
    for channel, single in enumerate(singles):
        assert bank.angles_rad[channel] == pytest.approx(single.angles_rad[0], abs=1e-12)
        assert bank.biases_rad_s[channel] == pytest.approx(single.biases_rad_s[0], abs=1e-12)
        assert bank.angle_variances_rad2[channel] == pytest.approx(
            single.angle_variances_rad2[0], rel=1e-9
        )


def test_constant_angle_with_gyro_bias_converges_and_estimates_the_bias() -> None:
    rng = np.random.default_rng(3)
    true_angle_rad = math.radians(12.0)
    true_bias_rad_s = math.radians(0.8)
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False])
    kalman.set_angle(0, true_angle_rad + rng.normal(0.0, math.radians(1.0)))
    bias_deg_s, angle_deg = [], []
    for _ in range(3000):  # 30 s at 100 Hz; gyro noise 0.2 deg/s, angle noise 1 deg
        gyro = true_bias_rad_s + rng.normal(0.0, math.radians(0.2))
        kalman.predict(np.array([gyro]), 0.01)
        kalman.update(np.array([true_angle_rad + rng.normal(0.0, math.radians(1.0))]))
        bias_deg_s.append(math.degrees(kalman.biases_rad_s[0]))
        angle_deg.append(math.degrees(kalman.angles_rad[0]))
    # Over the last 10 s: bias-estimate mean spreads ~0.012 deg/s between seeds.
    assert np.mean(bias_deg_s[-1000:]) == pytest.approx(0.8, abs=0.06)
    assert np.mean(angle_deg[-1000:]) == pytest.approx(12.0, abs=0.1)
    assert np.mean(bias_deg_s[:50]) < 0.4  # it starts from zero: the bias was learnt


def test_static_noise_is_reduced_as_the_seed_reports() -> None:
    """Compass noise of ~5 deg peak to peak (sigma 1.25 deg) comes out well under 1 deg."""
    rng = np.random.default_rng(5)
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[True])
    raw_deg = rng.normal(40.0, 1.25, 6000)
    filtered_deg = []
    for measurement_deg in raw_deg:
        kalman.predict(np.array([rng.normal(0.0, math.radians(0.2))]), 0.01)
        kalman.update(np.array([math.radians(measurement_deg)]))
        filtered_deg.append(math.degrees(kalman.angles_rad[0]))
    settled = np.array(filtered_deg[1000:])
    raw_settled = raw_deg[1000:]
    assert np.percentile(raw_settled, 99.5) - np.percentile(raw_settled, 0.5) > 5.0
    assert np.std(settled) < 0.35
    assert np.ptp(settled) < 2.0
    assert np.mean(settled) == pytest.approx(40.0, abs=0.2)


def test_heading_innovation_wraps_the_short_way() -> None:
    """From +179 deg, measurements of -179 deg pull through 180, never back through 0."""
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[True])
    kalman.set_angle(0, math.radians(179.0))
    trajectory_deg = []
    for _ in range(800):  # a step is partly taken as bias first: ~5 s to settle
        kalman.predict(np.zeros(1), 0.01)
        kalman.update(np.array([math.radians(-179.0)]))
        trajectory_deg.append(math.degrees(kalman.angles_rad[0]))
    assert all(abs(angle) > 178.5 for angle in trajectory_deg)
    assert trajectory_deg[-1] == pytest.approx(-179.0, abs=0.05)


def test_non_wrapping_channel_does_not_wrap() -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False])
    kalman.set_angle(0, 4.0)
    kalman.predict(np.zeros(1), 0.01)
    assert kalman.angles_rad[0] == pytest.approx(4.0)


def test_wrapping_channel_stays_in_range_while_spinning() -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[True])
    for _ in range(1000):
        kalman.predict(np.array([3.0]), 0.01)
        assert -math.pi < kalman.angles_rad[0] <= math.pi


@pytest.mark.parametrize("dt_s", [0.0, -0.01, math.nan, math.inf])
def test_bad_time_step_raises(dt_s: float) -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False])
    with pytest.raises(ValueError, match="dt_s"):
        kalman.predict(np.zeros(1), dt_s)


def test_bad_rates_raise_and_leave_state_alone() -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False, True])
    kalman.set_angle(0, 0.3)
    with pytest.raises(ValueError, match="rates_rad_s"):
        kalman.predict(np.array([math.nan, 0.0]), 0.01)
    with pytest.raises(ValueError, match="rates_rad_s"):
        kalman.predict(np.zeros(3), 0.01)
    assert kalman.angles_rad[0] == 0.3


def test_all_nan_update_changes_nothing() -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False, False])
    kalman.set_angle(1, 0.2)
    kalman.predict(np.zeros(2), 0.01)
    before = (kalman.angles_rad, kalman.angle_variances_rad2)
    kalman.update(np.array([math.nan, math.nan]))
    np.testing.assert_array_equal(kalman.angles_rad, before[0])
    np.testing.assert_array_equal(kalman.angle_variances_rad2, before[1])


def test_set_angle_checks_channel_and_value() -> None:
    kalman = AngleBiasKalman(SEED_TUNING, wraps=[False])
    with pytest.raises(IndexError, match="channel 1"):
        kalman.set_angle(1, 0.0)
    with pytest.raises(ValueError, match="finite"):
        kalman.set_angle(0, math.nan)


def test_tuning_rejects_bad_values() -> None:
    with pytest.raises(ValueError, match="measurement_variance_rad2"):
        AngleBiasTuning(1e-6, 1e-6, 0.0)
    with pytest.raises(ValueError, match="angle_noise_rad2_s"):
        AngleBiasTuning(-1.0, 1e-6, 1e-6)
