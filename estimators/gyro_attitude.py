"""A gyro-aided attitude and heading filter with gyro-bias states: mavboat's AHRS.

Three angle/bias Kalman channels (roll, pitch, true heading), each with two states, driven
by the bias-corrected gyro through the exact Euler kinematics

    roll'    = p + (q sin(roll) + r cos(roll)) tan(pitch)
    pitch'   = q cos(roll) - r sin(roll)
    heading' = (q sin(roll) + r cos(roll)) / cos(pitch)

and corrected by:

- the gravity direction of the accelerometer once the boat's own acceleration is taken out
  (the GPS acceleration over ground, met with the accelerometer sample of its time: the surge,
  the sway on the waves, the turn; until the GPS has one, the turn's centripetal part, body
  rate x velocity through the water), its noise inflated by how far the specific force's length
  strays from g (what the corrections miss); while still at the start, the accelerometer alone,
  trusted to its noise (the alignment, see ``GyroAttitudeTuning``);
- the tilt-compensated magnetic heading (exact rotation with the filter's own roll and
  pitch), only for samples whose strength and inclination agree with the field expected at
  the boat (the World Magnetic Model's), plus the declination;
- optionally GPS course over ground (``fuse_course``), which the caller offers on straight,
  fast runs.

Why this shape, measured step by step in the closed loop (Lake Vicchio mission, calm, motor
running, 200 s; pitch error / heading error RMS against the truth, turns included): the
thesis' filters with exact tilt, 1.42 / 2.86 deg: they weigh the accelerometer so heavily
(R/Q = 30) that every surge of the speed controller (0.28 m/s^2 RMS, 1.6 deg of apparent
tilt) tilts the estimated vertical, and the compass, tilt-compensated with it, errs by that
times tan(dip). Exact Euler kinematics and process noises set from the gyro's own noise
density and bias walk (the vertical follows the gyro for seconds): 0.77 / 1.65 deg. The
surge taken out with the GPS acceleration: 0.61 / 1.06 deg; the late GPS acceleration met with
the accelerometer sample of its own time: 0.32 / 0.84 deg. The yaw bias from the first still half
second and the compass weighed by tan(dip) took the first turns' errors out (71 N: 22 deg
peaks to 5). At 71 N (dip 81 deg) that left 1.53 / 1.74 deg (seeds 1, 2; replayed runs),
mostly tilt errors of 0.3 deg times tan(dip): with the true tilt in the compass, 0.44 / 0.41 deg;
and the error was not only the start's (after the first 20 s, 1.20 / 1.69 deg). An alignment
while still (the accelerometer trusted to 0.3 deg until the roll and pitch biases are known to a
bound scaled by the dip: ready to arm at 0.85 s at 44 N, 2.25 s at 71 N) took the start's 4 deg
out (0.88 / 1.39); the accelerometer weighed at 2 deg rather than 6 in motion, 0.70 / 0.76; the
GPS's whole horizontal acceleration taken out (the sway too, which the waves drive), 0.50 /
0.66. A boat swinging to the wind before arming had its swing taken as the yaw bias (1 deg/s
at 71 N in the waves case, 3.5 deg of error in the first 10 s): when the compass sees a swing
the yaw bias is left to the compass (ready at 6-13 s in that case). ``benchmarks/estimation.py``
then: calm turns 0.23 (44 N), 0.22 (34 S), 0.48 deg (71 N); waves, wind and turns 0.53, 0.46,
0.84 deg. A full quaternion EKF would couple axes a boat never exercises (it stays within
a few degrees of level); these channels run in plain floats at the thesis' filters' cost
(``benchmarks/estimation.py`` prints the ratio).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from estimators.angles import wrap_angle_rad
from estimators.base import AttitudeEstimate
from estimators.heading_swing import HeadingSwing
from estimators.tilt_compass import accel_tilt_xyz

GRAVITY_M_S2 = 9.80665
_TILT_HISTORY = 100
"""Samples of accelerometer and angles kept to meet a late GPS acceleration (1 s at 100 Hz)."""
_STILL_MAX_STRAY = 0.02
"""A specific force this far from g (0.02 g, five times the accelerometer's noise): the
boat is being accelerated, the alignment ends."""


@dataclass(frozen=True)
class GyroAttitudeTuning:
    """Noise settings of the filter (SI: rad, s).

    Attributes
    ----------
    angle_noise_rad2_s : float
        Angle random walk of the gyro, rad^2/s (its noise density squared: 0.03 deg/s/sqrt(Hz)).
    bias_noise_rad2_s3 : float
        Bias random walk, rad^2/s^3 (0.02 deg/s/sqrt(s) squared).
    accel_tilt_sigma_rad : float
        Noise of one accelerometer tilt sample at rest, rad.
    accel_disturbance_scale : float
        Extra tilt sigma per unit of |(|f| - g)| / g, rad.
    mag_heading_sigma_rad : float
        Noise of one compass heading sample, rad.
    course_sigma_rad : float
        Noise of one course-over-ground sample taken as heading, rad.
    initial_angle_sigma_rad, initial_bias_sigma_rad_s : float
        Uncertainty at the first sample.
    max_healthy_angle_std_rad : float
        An angle whose standard deviation exceeds this makes the estimate unhealthy.
    max_healthy_bias_std_rad_s : float
        So does a yaw gyro bias not yet known to this: until then a turn would carry the heading
        away by the bias times its duration (at 71 N, where the compass is weighed lightly,
        the compass alone takes a few tens of seconds at rest to find it).
    still_averaging_s, still_rate_rad_s, still_bias_sigma_rad_s : float
        As ArduPilot calibrates its gyros at boot: if the yaw rate stays within
        ``still_rate_rad_s`` from the start until the alignment ends (``still_averaging_s`` at
        least), its mean starts the yaw bias, trusted to ``still_bias_sigma_rad_s`` (a floating
        boat rolls and pitches on a ripple but hardly yaws); otherwise, or when the compass saw
        the boat swing meanwhile (``estimators.heading_swing``: moored or adrift, a boat swings
        to the wind), the compass finds it.
    still_tilt_sigma_rad : float
        Alignment: from the first sample while the boat stays still (the yaw rate within
        ``still_rate_rad_s``, the specific force's length near g), nothing
        but gravity moves the accelerometer, so its tilt is trusted to ``still_tilt_sigma_rad``
        (its noise and a ripple's heel) and the roll and pitch gyro biases are learnt from it
        in seconds rather than in the minutes the motion's tuning takes.
    aligned_tilt_bias_std_rad_s : float
        The alignment ends, and the estimate may become healthy, once the roll and pitch bias
        standard deviations are within this at a dip of 60 deg, scaled by tan(60 deg) / tan(dip)
        where the field dips more steeply (a tilt error misleads the compass by tan(dip) times
        itself): 0.85 s at 44 N, 2.25 s at 71 N. Motion ends it early (the estimate is then
        healthy on the other criteria alone).
    """

    angle_noise_rad2_s: float = math.radians(0.03) ** 2
    bias_noise_rad2_s3: float = math.radians(0.02) ** 2
    accel_tilt_sigma_rad: float = math.radians(2.0)
    accel_disturbance_scale: float = math.radians(60.0)
    mag_heading_sigma_rad: float = math.radians(6.0)
    course_sigma_rad: float = math.radians(4.0)
    initial_angle_sigma_rad: float = math.radians(10.0)
    initial_bias_sigma_rad_s: float = math.radians(0.5)
    max_healthy_angle_std_rad: float = math.radians(5.0)
    max_healthy_bias_std_rad_s: float = math.radians(0.15)
    still_averaging_s: float = 0.5
    still_rate_rad_s: float = math.radians(5.0)
    still_bias_sigma_rad_s: float = math.radians(0.1)
    still_tilt_sigma_rad: float = math.radians(0.3)
    aligned_tilt_bias_std_rad_s: float = math.radians(0.15)


@dataclass(frozen=True)
class FieldGate:
    """Which compass samples agree with the expected Earth field.

    Attributes
    ----------
    total_t : float
        Expected strength, tesla (the World Magnetic Model's at the boat).
    inclination_rad : float
        Expected dip below the horizontal, rad.
    strength_tolerance : float
        Accepted relative difference of strength (0.15: within 15 %).
    inclination_tolerance_rad : float
        Accepted difference of the measured dip, rad.
    """

    total_t: float
    inclination_rad: float
    strength_tolerance: float = 0.15
    inclination_tolerance_rad: float = math.radians(8.0)

    def accepts(self, level_x: float, level_y: float, level_z: float) -> bool:
        """True when a field already derotated to the level frame matches the expectation."""
        horizontal = math.hypot(level_x, level_y)
        strength = math.hypot(horizontal, level_z)
        if not abs(strength - self.total_t) <= self.strength_tolerance * self.total_t:
            return False
        return abs(math.atan2(level_z, horizontal) - self.inclination_rad) <= self.inclination_tolerance_rad


EARTH_WIDE_GATE = FieldGate(total_t=45e-6, inclination_rad=0.0, strength_tolerance=0.6,
                            inclination_tolerance_rad=math.radians(90.0))
"""Accepts any field the Earth has (22-67 uT, any dip), until the place is known."""


class _AngleBiasChannel:
    """One angle and its gyro bias: a two-state Kalman filter written in floats."""

    __slots__ = ("angle", "bias", "p00", "p01", "p11")

    def __init__(self, angle: float, angle_var: float, bias_var: float) -> None:
        self.angle, self.bias = angle, 0.0
        self.p00, self.p01, self.p11 = angle_var, 0.0, bias_var

    def predict(self, rate: float, dt: float, q_angle: float, q_bias: float) -> None:
        """angle += rate * dt, with the covariance of angle -= bias * dt."""
        self.angle += rate * dt
        p01, p11 = self.p01, self.p11
        self.p00 += dt * (dt * p11 - 2.0 * p01) + q_angle * dt
        self.p01 = p01 - dt * p11
        self.p11 = p11 + q_bias * dt

    def correct(self, innovation: float, variance: float) -> None:
        """Fuse a measurement of the angle whose innovation (measured - angle) is given."""
        p00, p01 = self.p00, self.p01
        s = p00 + variance
        k0, k1 = p00 / s, p01 / s
        self.angle += k0 * innovation
        self.bias += k1 * innovation
        self.p00 = p00 - k0 * p00
        self.p01 = p01 - k0 * p01
        self.p11 -= k1 * p01


class GyroAttitudeFilter:
    """Roll, pitch and true heading with gyro biases; see the module notes.

    Call ``update`` at the IMU rate with calibrated samples (the compass already corrected for
    iron and motor); ``expect_field`` once the place is known; ``set_ground_velocity`` with the
    velocity over ground; ``fuse_course`` with a course over ground judged usable.
    """

    def __init__(self, tuning: GyroAttitudeTuning | None = None) -> None:
        self._tuning = tuning or GyroAttitudeTuning()
        self._gate = EARTH_WIDE_GATE
        self._mag_sigma_rad = self._tuning.mag_heading_sigma_rad
        self.reset()

    def reset(self) -> None:
        """Forget everything but the expected field: uninitialised until the next samples."""
        self._channels: list[_AngleBiasChannel] | None = None
        self._heading_initialised = False
        self._velocity_ne: tuple[float, float] | None = None
        self._accel_ne: tuple[float, float] | None = None
        self._accel_age_s = 0.0
        self._tilt_history: deque[tuple[float, ...]] = deque(maxlen=_TILT_HISTORY)
        """(f_x, f_y, f_z less the turn's part of a_z, the turn's parts of a_x and a_y, roll, pitch,
        heading) of the latest samples."""
        self._rates = (0.0, 0.0, 0.0)
        self._still_sum = [0.0, 0.0]
        """Yaw gyro and time summed while the boat has not turned since the start (None once done)."""
        self._still_swing = HeadingSwing()
        """The compass's headings over the same time."""
        self._aligning = True
        """Still since the start and the roll and pitch biases not yet learnt (see the tuning)."""
        self._measured_dip_rad = 0.0
        """The dip of the latest accepted compass sample, until the place is known."""
        self._last_estimate: AttitudeEstimate | None = None
        self.mag_rejections = 0
        """Compass samples refused by the field gate since the start."""

    def expect_field(self, gate: FieldGate) -> None:
        """Gate the compass around the field expected where the boat is, and weigh it by the dip there.

        A tilt error e misleads the compass by about e tan(dip): 1.7 e at 60 deg, 6.3 e at 81 deg
        (71 N), so the compass's noise is scaled by tan(dip) / tan(60 deg) where the field dips
        more steeply than in the tuning's Italy.
        """
        self._gate = gate
        steepness = math.tan(min(abs(gate.inclination_rad), math.radians(89.0))) / math.tan(math.radians(60.0))
        self._mag_sigma_rad = self._tuning.mag_heading_sigma_rad * max(1.0, steepness)

    def set_ground_motion(self, velocity_ne_m_s: tuple[float, float] | None,
                          accel_ne_m_s2: tuple[float, float] | None = None, accel_age_s: float = 0.0) -> None:
        """The velocity through the water (north, east; over ground where the current is not known),
        m/s, for the centripetal correction, and the acceleration over ground measured by the GPS,
        m/s^2, as it was ``accel_age_s`` ago: it is taken out of the accelerometer sample of that
        time, whose tilt then corrects the filter as it was then (without one, the turn's part is
        taken from the velocity). None forgets both."""
        self._velocity_ne = velocity_ne_m_s
        if velocity_ne_m_s is None:
            self._accel_ne, self._accel_age_s = None, 0.0
        else:
            self._accel_ne, self._accel_age_s = accel_ne_m_s2, accel_age_s

    @property
    def heading_rad(self) -> float | None:
        """The true heading now, or None before the compass has given one."""
        if self._channels is None or not self._heading_initialised:
            return None
        return self._channels[2].angle

    def fuse_course(self, course_rad: float, sigma_rad: float | None = None) -> float | None:
        """Correct the heading with a course over ground taken as the bow's direction; returns
        the innovation (course - heading), rad, or None when there is no heading yet."""
        if self._channels is None or not self._heading_initialised:
            return None
        channel = self._channels[2]
        innovation = wrap_angle_rad(course_rad - channel.angle)
        sigma = self._tuning.course_sigma_rad if sigma_rad is None else sigma_rad
        channel.correct(innovation, sigma * sigma)
        channel.angle = wrap_angle_rad(channel.angle)
        return innovation

    def update(self, accel_m_s2: tuple[float, float, float], gyro_rad_s: tuple[float, float, float],
               mag_t: tuple[float, float, float] | None, dt_s: float, declination_rad: float) -> AttitudeEstimate:
        """Advance by ``dt_s`` with one IMU sample; ``mag_t`` calibrated (or None: no new sample).

        A sample whose inputs are not finite leaves the state untouched and returns the previous
        estimate marked unhealthy.
        """
        f_x, f_y, f_z = accel_m_s2
        p, q, r = gyro_rad_s
        if not (dt_s > 0.0 and math.isfinite(f_x + f_y + f_z + p + q + r + dt_s + declination_rad)):
            return self._unhealthy()
        tuning = self._tuning
        channels = self._channels
        if channels is None:
            roll0, pitch0 = accel_tilt_xyz(f_x, f_y, f_z)
            angle_var, bias_var = tuning.initial_angle_sigma_rad ** 2, tuning.initial_bias_sigma_rad_s ** 2
            channels = self._channels = [_AngleBiasChannel(roll0, angle_var, bias_var),
                                         _AngleBiasChannel(pitch0, angle_var, bias_var),
                                         _AngleBiasChannel(0.0, angle_var, bias_var)]
        roll_ch, pitch_ch, heading_ch = channels
        if self._still_sum is not None:
            self._average_while_still(r, dt_s)
        p -= roll_ch.bias
        q -= pitch_ch.bias
        r -= heading_ch.bias
        roll, pitch = roll_ch.angle, pitch_ch.angle
        sin_roll, cos_roll = math.sin(roll), math.cos(roll)
        cos_pitch = math.cos(pitch)
        cos_pitch = cos_pitch if abs(cos_pitch) > 1e-3 else 1e-3
        vertical_rate = q * sin_roll + r * cos_roll
        if self._aligning:
            self._aligning = self._still(f_x, f_y, f_z, vertical_rate / cos_pitch) and not self._tilt_biases_learnt()
        q_angle, q_bias = tuning.angle_noise_rad2_s, tuning.bias_noise_rad2_s3
        roll_ch.predict(p + vertical_rate * math.sin(pitch) / cos_pitch, dt_s, q_angle, q_bias)
        pitch_ch.predict(q * cos_roll - r * sin_roll, dt_s, q_angle, q_bias)
        heading_ch.predict(vertical_rate / cos_pitch, dt_s, q_angle, q_bias)
        heading_ch.angle = wrap_angle_rad(heading_ch.angle)
        self._rates = (p, q, r)

        if self._aligning:
            self._align_tilt(f_x, f_y, f_z)
        else:
            self._correct_tilt(f_x, f_y, f_z, p, q, r, heading_ch.angle, dt_s)
        mag_accepted = False
        if mag_t is not None and math.isfinite(sum(mag_t)):
            mag_accepted = self._correct_heading(mag_t, declination_rad)
        return self._estimate(mag_accepted)

    def _average_while_still(self, r: float, dt_s: float) -> None:
        tuning = self._tuning
        if abs(r) > tuning.still_rate_rad_s:
            self._still_sum = None
            return
        total = self._still_sum
        total[0] += r * dt_s
        total[1] += dt_s
        if total[1] >= tuning.still_averaging_s and not self._aligning:
            if not self._still_swing.swung(tuning.still_bias_sigma_rad_s):
                heading_ch = self._channels[2]
                heading_ch.bias = total[0] / total[1]
                heading_ch.p01, heading_ch.p11 = 0.0, tuning.still_bias_sigma_rad_s ** 2
            self._still_sum = None

    def _still(self, f_x: float, f_y: float, f_z: float, heading_rate: float) -> bool:
        """Nothing but gravity on the accelerometer: not turning (the heading's rate, which a roll
        on the waves does not move as it does the body's yaw rate), not accelerating (a steady
        drift before the wind, or a steady run, leaves it a tilt sensor)."""
        stray = abs(math.sqrt(f_x * f_x + f_y * f_y + f_z * f_z) - GRAVITY_M_S2) / GRAVITY_M_S2
        return abs(heading_rate) <= self._tuning.still_rate_rad_s and stray <= _STILL_MAX_STRAY

    def _tilt_biases_learnt(self) -> bool:
        """Roll and pitch biases known to the alignment's bound at the dip where the boat is."""
        dip = self._gate.inclination_rad if self._gate is not EARTH_WIDE_GATE else self._measured_dip_rad
        steepness = math.tan(min(abs(dip), math.radians(89.0))) / math.tan(math.radians(60.0))
        bound = self._tuning.aligned_tilt_bias_std_rad_s / max(1.0, steepness)
        roll_ch, pitch_ch, _ = self._channels
        return max(roll_ch.p11, pitch_ch.p11) <= bound * bound

    def _align_tilt(self, f_x: float, f_y: float, f_z: float) -> None:
        """Still: the accelerometer's tilt as it is, trusted to its noise."""
        roll_ch, pitch_ch, _ = self._channels
        measured_roll, measured_pitch = accel_tilt_xyz(f_x, f_y, f_z)
        variance = self._tuning.still_tilt_sigma_rad ** 2
        roll_ch.correct(wrap_angle_rad(measured_roll - roll_ch.angle), variance)
        pitch_ch.correct(measured_pitch - pitch_ch.angle, variance)

    def _correct_tilt(self, f_x: float, f_y: float, f_z: float, p: float, q: float, r: float,
                      heading: float, dt_s: float) -> None:
        tuning = self._tuning
        roll_ch, pitch_ch, _ = self._channels
        velocity = self._velocity_ne
        turn_x = turn_y = 0.0
        if velocity is not None and self._heading_initialised:
            # f = a - g, a = dv/dt + omega x v in body axes: the turn's omega x v from the ground
            # velocity now, or better the GPS's acceleration over ground, the whole of a_x and
            # a_y (surge, sway on the waves, the turn), late: met with the sample of its time
            cos_h, sin_h = math.cos(heading), math.sin(heading)
            v_x = velocity[0] * cos_h + velocity[1] * sin_h
            v_y = velocity[1] * cos_h - velocity[0] * sin_h
            turn_x, turn_y = r * v_y, r * v_x
            f_z -= p * v_y - q * v_x
        history = self._tilt_history
        history.append((f_x, f_y, f_z, turn_x, turn_y, roll_ch.angle, pitch_ch.angle, heading))
        age_samples = round(self._accel_age_s / dt_s)
        accel_ne = self._accel_ne
        if velocity is not None and self._heading_initialised and accel_ne is not None and age_samples < len(history):
            f_x, f_y, f_z, _, _, roll_then, pitch_then, heading_then = history[-1 - age_samples]
            cos_then, sin_then = math.cos(heading_then), math.sin(heading_then)
            f_x -= accel_ne[0] * cos_then + accel_ne[1] * sin_then
            f_y -= accel_ne[1] * cos_then - accel_ne[0] * sin_then
        else:
            f_x += turn_x
            f_y -= turn_y
            roll_then, pitch_then = roll_ch.angle, pitch_ch.angle
        measured_roll, measured_pitch = accel_tilt_xyz(f_x, f_y, f_z)
        stray = abs(math.sqrt(f_x * f_x + f_y * f_y + f_z * f_z) - GRAVITY_M_S2) / GRAVITY_M_S2
        sigma = tuning.accel_tilt_sigma_rad + tuning.accel_disturbance_scale * stray
        variance = sigma * sigma
        roll_ch.correct(wrap_angle_rad(measured_roll - roll_then), variance)
        pitch_ch.correct(measured_pitch - pitch_then, variance)

    def _correct_heading(self, mag_t: tuple[float, float, float], declination_rad: float) -> bool:
        roll_ch, pitch_ch, heading_ch = self._channels
        m_x, m_y, m_z = mag_t
        sin_roll, cos_roll = math.sin(roll_ch.angle), math.cos(roll_ch.angle)
        sin_pitch, cos_pitch = math.sin(pitch_ch.angle), math.cos(pitch_ch.angle)
        across = sin_roll * m_y + cos_roll * m_z
        level_x = cos_pitch * m_x + sin_pitch * across
        level_y = cos_roll * m_y - sin_roll * m_z
        level_z = cos_pitch * across - sin_pitch * m_x
        if not self._gate.accepts(level_x, level_y, level_z):
            self.mag_rejections += 1
            return False
        magnetic = math.atan2(-level_y, level_x)
        measured = wrap_angle_rad(magnetic + declination_rad)
        if self._still_sum is not None:
            # the magnetic heading: the declination, known from the first GPS fix on, is no swing
            self._still_swing.add(self._still_sum[1], magnetic)
        if self._gate is EARTH_WIDE_GATE:
            self._measured_dip_rad = math.atan2(level_z, math.hypot(level_x, level_y))
        if not self._heading_initialised:
            heading_ch.angle = measured
            self._heading_initialised = True
            return True
        sigma = self._mag_sigma_rad
        heading_ch.correct(wrap_angle_rad(measured - heading_ch.angle), sigma * sigma)
        heading_ch.angle = wrap_angle_rad(heading_ch.angle)
        return True

    def _estimate(self, mag_accepted: bool) -> AttitudeEstimate:
        roll_ch, pitch_ch, heading_ch = self._channels
        variances = (roll_ch.p00, pitch_ch.p00, heading_ch.p00)
        tuning = self._tuning
        healthy = (self._heading_initialised and not self._aligning and max(variances) <= tuning.max_healthy_angle_std_rad ** 2
                   and heading_ch.p11 <= tuning.max_healthy_bias_std_rad_s ** 2)
        p, q, r = self._rates
        estimate = AttitudeEstimate(roll_ch.angle, pitch_ch.angle, heading_ch.angle, p, q, r,
                                    (roll_ch.bias, pitch_ch.bias, heading_ch.bias), variances,
                                    mag_accepted, healthy)
        self._last_estimate = estimate
        return estimate

    def _unhealthy(self) -> AttitudeEstimate:
        last = self._last_estimate
        if last is None:
            return AttitudeEstimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0),
                                    (math.inf, math.inf, math.inf), False, False)
        return last._replace(mag_accepted=False, healthy=False)


def velocity_slope(times_s: list[float], velocities_ne_m_s: list[tuple[float, float]]) -> tuple[float, float]:
    """The least-squares rate of change of a few velocity samples (north, east), m/s^2; zero for
    fewer than three."""
    count = len(times_s)
    if count < 3:
        return 0.0, 0.0
    mean_t = sum(times_s) / count
    spread = sum((t - mean_t) ** 2 for t in times_s)
    if spread <= 0.0:
        return 0.0, 0.0
    mean_n = sum(v[0] for v in velocities_ne_m_s) / count
    mean_e = sum(v[1] for v in velocities_ne_m_s) / count
    slope_n = sum((t - mean_t) * (v[0] - mean_n) for t, v in zip(times_s, velocities_ne_m_s)) / spread
    slope_e = sum((t - mean_t) * (v[1] - mean_e) for t, v in zip(times_s, velocities_ne_m_s)) / spread
    return slope_n, slope_e
