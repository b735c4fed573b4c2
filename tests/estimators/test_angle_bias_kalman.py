"""The angle/bias Kalman filter against the thesis's own equations and known behaviour."""

import math

import numpy as np
import pytest
from filterpy.common import inv_diagonal
from filterpy.kalman import KalmanFilter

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


class GenericFilterpyBank:
    """The same block filter run the generic way: filterpy's np.linalg.inv, the full
    recursion every step, F, B, Q, H and R built afresh at each call."""

    def __init__(self, tuning: AngleBiasTuning, wraps: list[bool]) -> None:
        n = len(wraps)
        self.n, self.wraps, self.tuning = n, wraps, tuning
        self.filter = KalmanFilter(dim_x=2 * n, dim_z=n, dim_u=n)
        self.filter.x = np.zeros((2 * n, 1))
        self.filter.P = np.zeros((2 * n, 2 * n))

    def predict(self, rates: np.ndarray, dt_s: float) -> None:
        n = self.n
        transition, control = np.eye(2 * n), np.zeros((2 * n, n))
        for channel in range(n):
            transition[2 * channel, 2 * channel + 1] = -dt_s
            control[2 * channel, channel] = dt_s
        q = np.tile([self.tuning.angle_noise_rad2_s, self.tuning.bias_noise_rad2_s3], n) * dt_s
        self.filter.predict(u=rates.reshape(n, 1), B=control, F=transition, Q=np.diag(q))
        self._wrap()

    def update(self, angles: np.ndarray) -> None:
        channels = [c for c in range(self.n) if math.isfinite(angles[c])]
        if not channels:
            return
        matrix = np.zeros((len(channels), 2 * self.n))
        for row, channel in enumerate(channels):
            matrix[row, 2 * channel] = 1.0
        predicted = matrix @ self.filter.x
        innovation = angles[channels].reshape(-1, 1) - predicted
        for row, channel in enumerate(channels):
            if self.wraps[channel]:
                innovation[row, 0] = math.remainder(innovation[row, 0], 2 * math.pi)
        noise = np.eye(len(channels)) * self.tuning.measurement_variance_rad2
        self.filter.update(predicted + innovation, R=noise, H=matrix)
        self._wrap()

    def _wrap(self) -> None:
        for channel in range(self.n):
            if self.wraps[channel]:
                angle = math.remainder(self.filter.x[2 * channel, 0], 2 * math.pi)
                self.filter.x[2 * channel, 0] = math.pi if angle == -math.pi else angle


def test_innovation_covariance_is_diagonal_so_the_diagonal_inverse_is_exact() -> None:
    """P stays block diagonal with exact zeros off the blocks, for any dt and measured subset;
    so S = H P H^T + R is diagonal and filterpy's inv_diagonal equals np.linalg.inv bit for bit."""
    rng = np.random.default_rng(13)
    wraps = [False, False, True]
    bank = AngleBiasKalman(SEED_TUNING, wraps=wraps)
    off_block = np.ones((6, 6), dtype=bool)
    for channel in range(3):
        off_block[2 * channel : 2 * channel + 2, 2 * channel : 2 * channel + 2] = False
    for step in range(3000):
        bank.predict(rng.normal(0.0, 0.5, 3), float(rng.choice([0.01, 0.008, 0.02])))
        angles = rng.normal(0.0, 0.3, 3)
        angles[rng.random(3) < 0.2] = math.nan
        covariance = bank.covariance
        assert np.all(covariance[off_block] == 0.0), f"step {step}"
        channels = [c for c in range(3) if math.isfinite(angles[c])]
        if channels:
            matrix = np.zeros((len(channels), 6))
            matrix[range(len(channels)), [2 * c for c in channels]] = 1.0
            innovation_covariance = matrix @ covariance @ matrix.T + np.eye(len(channels)) * (
                SEED_TUNING.measurement_variance_rad2
            )
            off_diagonal = ~np.eye(len(channels), dtype=bool)
            assert np.all(innovation_covariance[off_diagonal] == 0.0)
            np.testing.assert_array_equal(
                inv_diagonal(innovation_covariance), np.linalg.inv(innovation_covariance)
            )
        bank.update(angles)


def test_matches_filterpy_run_the_generic_way() -> None:
    """The cached matrices, diagonal inverse and steady-state calls change nothing: x and P
    equal a generic filterpy run, through settling, steady stretches, dt changes (including
    ones just outside the 1e-9 sharing window), unmeasured channels and double predicts."""
    rng = np.random.default_rng(17)
    wraps = [False, False, True]
    bank = AngleBiasKalman(SEED_TUNING, wraps=wraps)
    generic = GenericFilterpyBank(SEED_TUNING, wraps)
    settled_steps = 0
    for step in range(9000):
        dt_s = 0.01
        if 3000 <= step < 3200:
            dt_s = 0.01 * (1.0 + 1e-7) if step % 2 else 0.01  # distinct steps: not shared
        elif 5000 <= step < 5100:
            dt_s = 0.02
        rates = rng.normal(0.0, 1.0, 3)
        angles = np.array(
            [rng.normal(0.1, 0.05), rng.normal(-0.2, 0.05), rng.uniform(-math.pi, math.pi)]
        )
        if 6000 <= step < 6050:
            angles[2] = math.nan
        if step in (7000, 7001):
            angles[:] = math.nan
        for kalman in (bank, generic):
            kalman.predict(rates, dt_s)
            if step == 8000:
                kalman.predict(rates, dt_s)
        np.testing.assert_allclose(bank.covariance, generic.filter.P, rtol=1e-12, atol=0)
        np.testing.assert_allclose(
            bank.angle_variances_rad2, np.diag(generic.filter.P)[0::2], rtol=1e-12, atol=0
        )
        bank.update(angles)
        generic.update(angles)
        settled_steps += bank.settled
        state = generic.filter.x[:, 0]
        np.testing.assert_allclose(bank.angles_rad, state[0::2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(bank.biases_rad_s, state[1::2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(bank.covariance, generic.filter.P, rtol=1e-12, atol=0)
    assert settled_steps > 2500


def test_zero_process_noise_with_a_channel_never_measured() -> None:
    """With Q = 0 the zero covariance is a fixed point from the start, measured or not:
    a steady state may only be taken with every channel measured."""
    tuning = AngleBiasTuning(0.0, 0.0, SEED_TUNING.measurement_variance_rad2)
    bank = AngleBiasKalman(tuning, wraps=[False, True])
    generic = GenericFilterpyBank(tuning, [False, True])
    for _ in range(20):
        for kalman in (bank, generic):
            kalman.predict(np.array([0.3, -0.2]), 0.01)
            kalman.update(np.array([0.1, math.nan]))
    np.testing.assert_allclose(bank.angles_rad, generic.filter.x[0::2, 0], rtol=0, atol=1e-15)


def test_settles_and_leaves_the_steady_state() -> None:
    bank = AngleBiasKalman(SEED_TUNING, wraps=[False, True])
    for _ in range(1500):
        bank.predict((0.01, -0.02), 0.01)
        bank.update((0.1, 2.0))
    assert bank.settled
    bank.predict((0.01, -0.02), 0.01 * (1.0 + 1e-12))  # float timestamp jitter: same step
    bank.update((0.1, 2.0))
    assert bank.settled
    bank.predict((0.01, -0.02), 0.011)
    assert not bank.settled
    bank.update((0.1, 2.0))
    bank.reset()
    assert not bank.settled


def test_variances_are_read_only_snapshots() -> None:
    bank = AngleBiasKalman(SEED_TUNING, wraps=[False])
    bank.predict((0.0,), 0.01)
    variances = bank.angle_variances_rad2
    kept = variances.copy()
    with pytest.raises(ValueError):
        variances[0] = 1.0
    for _ in range(2000):
        bank.predict((0.0,), 0.01)
        bank.update((0.1,))
    np.testing.assert_array_equal(variances, kept)


def test_predict_and_update_hand_back_the_state_they_leave_settling_settled_and_partly_measured() -> None:
    bank = AngleBiasKalman(SEED_TUNING, wraps=[False, True])
    rng = np.random.default_rng(3)

    def state_now() -> list[float]:
        angles, biases = bank.angles_and_biases()
        return [value for pair in zip(angles, biases) for value in pair]

    for step in range(3000):  # partly measured now and then at first, then settling and settled
        rates = (float(rng.normal(0.0, 0.01)), float(rng.normal(0.0, 0.01)))
        assert list(bank.predict(rates, 0.01)) == state_now()
        partial = step < 500 and step % 7 == 0
        measured = (float(rng.normal(0.1, 0.03)), math.nan if partial else float(rng.normal(3.1, 0.03)))
        assert list(bank.update(measured)) == state_now()
    assert bank.settled
    assert list(bank.predict(np.array([0.0, 0.0]), 0.01)) == state_now()
    assert list(bank.update(np.array([0.1, 3.0]))) == state_now()
