"""Roll and pitch of the hull on a regular wave, so that the IMU sees heel; and the wave's
first-order surge and sway forces and yaw moment, so that the boat is pushed about as well.

A long-crested deep-water wave of height H and period T_w travels toward from + pi:
elevation zeta = H/2 cos(k (x cos chi + y sin chi) - omega t + phase), omega = 2 pi / T_w,
k = omega^2 / g. The hull's hydrostatic equilibrium follows the surface slope averaged over
its length (pitch) and beam (roll): slope x sinc(k L cos(chi - psi) / 2). Roll and pitch are
second-order oscillators driven toward that equilibrium, so resonance, damping and the
encounter frequency (from the boat's own motion through the wave field) come out by
themselves:  phi'' = w_phi^2 (phi_eq - phi) - 2 zeta_phi w_phi phi'.

Not modelled: heave; the IMU sees gravity at the heel angle plus the horizontal accelerations
the wave forces below give the hull.

First-order horizontal wave forces (``WaveForces``), the long-wave (G.I. Taylor / Morison
inertia) approximation for a hull much smaller than the wave: the water's orbital
acceleration along the wave's travel, at the mean depth of the hull (half its draft T),

    a_w = omega^2 (H/2) exp(-k T/2) sin(theta),  theta = k (x cos chi + y sin chi) - omega t + phase

(deep water; the same phase as the elevation above), pushes each part of the hull with the
Froude-Krylov force of its displaced water (rho V = m, afloat) plus the diffraction force of
its added mass, as it would a body of water. Over the hull's waterplane, L x B, at relative
wave angle beta = chi - psi (kappa = k cos(beta), u = kappa L / 2):

    X = (m - X_udot) a_w cos(beta) S,   Y = (m - Y_vdot) a_w sin(beta) S,
    S = sinc(k L cos(beta) / 2) sinc(k B sin(beta) / 2)   (the phase averaged over the hull)
    N = the sway force's moment along the length, int x f_y(x) dx
      = (m - Y_vdot) omega^2 (H/2) exp(-k T/2) sin(beta) sinc(k B sin(beta) / 2) cos(theta)
        L (sin(u) - u cos(u)) / (2 u^2)                       (-> kappa L^2 / 12 as u -> 0)

so the sway and surge forces are in phase with the water's acceleration, the yaw moment a
quarter period apart, all at the encounter frequency (theta is taken where the boat is). For
the shipped 0.08 m, 1.3 s wave on the 0.7 m, 4 kg catamaran: a_w 0.88 m/s^2, a sway force of
up to 7.8 N abeam, 3.5 N of surge head on, a yaw moment of up to 0.37 N m at 45 deg; adrift,
the simulated hull then sways 4 cm either way abeam (the water's orbit) and yaws 0.15 deg
either way at 45 deg (the rudder and the hull's yaw damping resist the moment). Assumptions: deep water (depth >
half a wavelength); the hull's own wave radiation and its drag on the orbital velocity left
out (the hull's damping acts on its velocity through the mean water, as the current's);
the second-order mean drift force left out (it is of order (k H)^2 smaller). A ripple
(``RIPPLE_HEIGHT_M`` or lower) is there for the IMU's heel only and pushes nothing: the calm
scenario stays the reference it was.
"""

import math
from dataclasses import dataclass

from sitl.constants import GRAVITY_M_S2
from sitl.hull import CatamaranParams

RIPPLE_HEIGHT_M = 0.02
"""Waves this high or lower only heel the hull (the calm scenario's 1 cm ripple)."""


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


def _moment_arm_m(u: float, length_m: float) -> float:
    """L (sin(u) - u cos(u)) / (2 u^2): the yaw moment's lever over the hull for u = kappa L / 2."""
    if abs(u) < 1e-4:
        return length_m * u / 6.0
    return length_m * (math.sin(u) - u * math.cos(u)) / (2.0 * u * u)


class WaveForces:
    """The regular wave's first-order surge and sway forces and yaw moment on the hull (see the
    module notes); nothing for a ripple."""

    def __init__(self, sea: WaveParams, hull: CatamaranParams, phase_rad: float) -> None:
        self.active = sea.height_m > RIPPLE_HEIGHT_M
        omega = 2.0 * math.pi / sea.period_s
        self._omega_rad_s = omega
        self._wavenumber_per_m = omega**2 / GRAVITY_M_S2
        toward = sea.from_rad + math.pi
        self._toward_rad = toward
        self._cos_toward = math.cos(toward)
        self._sin_toward = math.sin(toward)
        self._phase_rad = phase_rad
        self._accel_amplitude_m_s2 = (
            omega**2 * 0.5 * sea.height_m * math.exp(-self._wavenumber_per_m * 0.5 * hull.draft_m)
        )
        self._surge_mass_kg = hull.mass_kg + hull.surge_added_mass_kg
        self._sway_mass_kg = hull.mass_kg + hull.sway_added_mass_kg
        self._length_m = hull.length_m
        self._beam_m = hull.beam_m

    def body_forces(self, north_m: float, east_m: float, yaw_rad: float, time_s: float) -> tuple[float, float, float]:
        """(X, Y, N): surge and sway force (N) and yaw moment (N m) with the boat there then."""
        if not self.active:
            return 0.0, 0.0, 0.0
        k = self._wavenumber_per_m
        phase = k * (north_m * self._cos_toward + east_m * self._sin_toward) - self._omega_rad_s * time_s + self._phase_rad
        relative = self._toward_rad - yaw_rad
        along, across = math.cos(relative), math.sin(relative)
        beam_average = _sinc(0.5 * k * self._beam_m * across)
        acceleration = self._accel_amplitude_m_s2 * math.sin(phase) * _sinc(0.5 * k * self._length_m * along) * beam_average
        moment_arm = _moment_arm_m(0.5 * k * along * self._length_m, self._length_m)
        yaw_moment = (self._sway_mass_kg * self._accel_amplitude_m_s2 * across * beam_average
                      * math.cos(phase) * moment_arm)
        return (self._surge_mass_kg * acceleration * along, self._sway_mass_kg * acceleration * across, yaw_moment)
