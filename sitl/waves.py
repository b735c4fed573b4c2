"""Roll and pitch of the hull on a regular wave, so that the IMU sees heel.

A long-crested deep-water wave of height H and period T_w travels toward from + pi:
elevation zeta = H/2 cos(k (x cos chi + y sin chi) - omega t + phase), omega = 2 pi / T_w,
k = omega^2 / g. The hull's hydrostatic equilibrium follows the surface slope averaged over
its length (pitch) and beam (roll): slope x sinc(k L cos(chi - psi) / 2). Roll and pitch are
second-order oscillators driven toward that equilibrium, so resonance, damping and the
encounter frequency (from the boat's own motion through the wave field) come out by
themselves:  phi'' = w_phi^2 (phi_eq - phi) - 2 zeta_phi w_phi phi'.

Not modelled: heave, and the orbital acceleration of the water, which on a long wave tilts
the apparent vertical toward the surface normal; here the IMU sees gravity at the heel angle.
"""

import math
from dataclasses import dataclass

from sitl.constants import GRAVITY_M_S2


@dataclass(frozen=True)
class WaveParams:
    """The sea state: a single regular wave (height 0 = flat water)."""

    height_m: float = 0.0
    """Crest-to-trough height H."""
    period_s: float = 1.0
    """Wave period T_w."""
    from_rad: float = 0.0
    """Direction the waves come from, 0 = from north, clockwise."""


@dataclass(frozen=True)
class RollPitchParams:
    """Hull response (research §1.3 natural periods, Otter relative damping ratios)."""

    roll_period_s: float = 0.56
    """Natural roll period, from GM_T about 0.22 m for the catamaran (research §1.3)."""
    pitch_period_s: float = 0.5
    """Natural pitch period (research §1.3, Otter hydrostatic formulas)."""
    roll_damping_ratio: float = 0.2
    """Relative roll damping (Otter)."""
    pitch_damping_ratio: float = 0.4
    """Relative pitch damping (Otter)."""


def _sinc(x: float) -> float:
    return 1.0 if abs(x) < 1e-9 else math.sin(x) / x


class WaveMotion:
    """Roll and pitch state (rad, rad/s) integrated with semi-implicit Euler."""

    def __init__(
        self, sea: WaveParams, response: RollPitchParams, length_m: float, beam_m: float, phase_rad: float
    ) -> None:
        self._amplitude_m = 0.5 * sea.height_m
        self._omega_rad_s = 2.0 * math.pi / sea.period_s
        self._wavenumber_per_m = self._omega_rad_s**2 / GRAVITY_M_S2
        self._toward_rad = sea.from_rad + math.pi
        self._cos_toward = math.cos(self._toward_rad)
        self._sin_toward = math.sin(self._toward_rad)
        self._phase_rad = phase_rad
        self._length_m = length_m
        self._beam_m = beam_m
        roll_omega = 2.0 * math.pi / response.roll_period_s
        pitch_omega = 2.0 * math.pi / response.pitch_period_s
        self._roll_stiffness = roll_omega**2
        self._pitch_stiffness = pitch_omega**2
        self._roll_damping = 2.0 * response.roll_damping_ratio * roll_omega
        self._pitch_damping = 2.0 * response.pitch_damping_ratio * pitch_omega
        self.roll_rad = 0.0
        self.roll_rate_rad_s = 0.0
        self.pitch_rad = 0.0
        self.pitch_rate_rad_s = 0.0

    def equilibrium(self, north_m: float, east_m: float, yaw_rad: float, time_s: float) -> tuple[float, float]:
        """(roll, pitch) in rad that the hull would settle to on the local wave slope."""
        if self._amplitude_m == 0.0:
            return 0.0, 0.0
        k = self._wavenumber_per_m
        along_wave_m = north_m * self._cos_toward + east_m * self._sin_toward
        phase = k * along_wave_m - self._omega_rad_s * time_s + self._phase_rad
        steepness = -self._amplitude_m * k * math.sin(phase)
        relative_rad = self._toward_rad - yaw_rad
        along = math.cos(relative_rad)
        across = math.sin(relative_rad)
        slope_forward = steepness * along * _sinc(0.5 * k * self._length_m * along)
        slope_starboard = steepness * across * _sinc(0.5 * k * self._beam_m * across)
        return -math.atan(slope_starboard), math.atan(slope_forward)

    def step(self, north_m: float, east_m: float, yaw_rad: float, time_s: float, dt_s: float) -> None:
        """Advance roll and pitch by dt_s with the boat at (north, east, yaw) at time_s."""
        roll_eq, pitch_eq = self.equilibrium(north_m, east_m, yaw_rad, time_s)
        roll_accel = self._roll_stiffness * (roll_eq - self.roll_rad) - self._roll_damping * self.roll_rate_rad_s
        pitch_accel = self._pitch_stiffness * (pitch_eq - self.pitch_rad) - self._pitch_damping * self.pitch_rate_rad_s
        self.roll_rate_rad_s += roll_accel * dt_s
        self.pitch_rate_rad_s += pitch_accel * dt_s
        self.roll_rad += self.roll_rate_rad_s * dt_s
        self.pitch_rad += self.pitch_rate_rad_s * dt_s
