"""Rudder servo and rudder forces.

Sign convention: a positive rudder angle deflects the trailing edge to starboard; the
water then pushes the stern to port and the boat turns to starboard (yaw rate > 0).
A positive command (-1..1) gives a positive angle.

Forces follow the MMG standard method (Yasukawa & Yoshimura 2015, J. Mar. Sci. Technol.
20:37-52 [mem]) with the catamaran simplifications of research §1.2 (t_R = a_H = 0):
F_N = 1/2 rho A_R C_La U_R^2 sin(alpha_R), X_R = -F_N sin(delta), Y_R = -F_N cos(delta),
N_R = x_R Y_R. The inflow seen by the rudder is the water speed at the rudder plus the
propeller slipstream over the part of the span behind the propeller (momentum theory):
u_R^2 = eta (u_a + kappa (u_inf - u_a))^2 + (1 - eta) u_a^2, u_inf^2 = u_a^2 + 8 T / (rho pi D^2).
alpha_R is the angle between the blade and that inflow, clamped at stall. Without
slipstream the force always opposes the blade's motion through the water, so the rudder
can only take energy out of the boat.
"""

import math
from dataclasses import dataclass

from sitl.constants import WATER_DENSITY_KG_M3


@dataclass(frozen=True)
class RudderParams:
    """Servo and blade constants (SI)."""

    travel_rad: float = math.radians(45.0)
    """Full command (+-1) angle: the seed limits the rudder to +-45 deg around centre."""
    slew_rate_rad_s: float = math.radians(60.0) / 0.16
    """HS-430BH-class analog servo, 0.16 s per 60 deg (the seed's "16 ms" read as 0.16 s)."""
    deadband_rad: float = math.radians(0.7)
    """Servo deadband: about 8 us of a 1000 us / 90 deg pulse span (analog servo class)."""
    pwm_frame_s: float = 0.02
    """The servo sees a new pulse every 20 ms (50 Hz PWM): commands are held that long."""
    area_m2: float = 0.0018
    """A_R: 18 cm^2 wetted (research §1.3). The seed's rudder is a 100 x 40 mm Ergal blade
    reaching 90 mm deep: about 60 mm of it wetted at a mean chord of 30 mm (aspect ratio 2)."""
    slipstream_fraction: float = 0.3
    """eta: part of the blade inside the propeller jet. MMG uses D / span (0.57 with the
    blade right behind the screw); RC sport catamarans like the seed's carry the rudder,
    with its cooling-water scoop, on a transom bracket beside the propeller, so only the
    edge of the jet reaches it. Assumed; identify from a turning test at bollard."""
    lift_slope_per_rad: float = 3.0
    """C_La (research §1.3): between 2.60 (pi AR / (1 + sqrt(1 + (AR/2)^2)) at AR 2, MSS
    coeffLiftDrag) and 3.88 (AR 4, full mirror effect of the hull bottom)."""
    stall_angle_rad: float = math.radians(27.0)
    """Effective angle of attack clamp (research: 25-30 deg)."""
    position_x_m: float = -0.35
    """x_R: rudder stock at the stern, half a hull length aft of the centre of gravity."""
    slipstream_development: float = 0.6
    """kappa: fraction of the far-wake velocity increase reached at the rudder (MMG 0.5-0.7)."""


class Servo:
    """Rudder servo: 50 Hz command hold, deadband, slew-rate limit and travel limit."""

    def __init__(self, params: RudderParams) -> None:
        self._params = params
        self._angle_rad = 0.0
        self._target_rad = 0.0
        self._since_frame_s = params.pwm_frame_s

    @property
    def angle_rad(self) -> float:
        """Present rudder angle (rad, positive trailing edge to starboard)."""
        return self._angle_rad

    def update(self, command: float, dt_s: float) -> float:
        """Advance the servo by dt_s toward command (-1..1, clamped) and return the angle."""
        params = self._params
        self._since_frame_s += dt_s
        if self._since_frame_s >= params.pwm_frame_s - 1e-9:
            self._since_frame_s = 0.0
            self._target_rad = max(-1.0, min(1.0, command)) * params.travel_rad
        error_rad = self._target_rad - self._angle_rad
        if abs(error_rad) > 0.5 * params.deadband_rad:
            max_step_rad = params.slew_rate_rad_s * dt_s
            self._angle_rad += max(-max_step_rad, min(max_step_rad, error_rad))
        return self._angle_rad


def rudder_forces(
    params: RudderParams,
    rudder_rad: float,
    advance_speed_m_s: float,
    sway_m_s: float,
    yaw_rate_rad_s: float,
    thrust_n: float,
    prop_diameter_m: float,
) -> tuple[float, float, float]:
    """Surge force, sway force (N) and yaw moment (N m) of the rudder on the hull.

    Parameters
    ----------
    rudder_rad
        delta, positive trailing edge to starboard.
    advance_speed_m_s
        u_a: axial water speed at the propeller and rudder (body x, m/s).
    sway_m_s, yaw_rate_rad_s
        v_r and r through the water; the rudder's own lateral speed is v_r + x_R r.
    thrust_n, prop_diameter_m
        Propeller thrust and diameter for the slipstream.
    """
    axial = advance_speed_m_s
    if thrust_n > 0.0:
        far_wake = math.sqrt(axial * axial + 8.0 * thrust_n / (WATER_DENSITY_KG_M3 * math.pi * prop_diameter_m**2))
        behind_prop = axial + params.slipstream_development * (far_wake - axial)
        in_jet = params.slipstream_fraction
        axial_squared = in_jet * behind_prop * behind_prop + (1.0 - in_jet) * axial * axial
        axial = math.copysign(math.sqrt(axial_squared), behind_prop)
    lateral = sway_m_s + params.position_x_m * yaw_rate_rad_s
    cos_d, sin_d = math.cos(rudder_rad), math.sin(rudder_rad)
    # Blade normal n = (sin d, cos d); inflow components along the normal and the chord.
    normal_speed = axial * sin_d + lateral * cos_d
    chord_speed = axial * cos_d - lateral * sin_d
    attack_rad = math.atan2(normal_speed, abs(chord_speed))
    attack_rad = max(-params.stall_angle_rad, min(params.stall_angle_rad, attack_rad))
    inflow_squared = normal_speed * normal_speed + chord_speed * chord_speed
    lift_per_speed_squared = 0.5 * WATER_DENSITY_KG_M3 * params.area_m2 * params.lift_slope_per_rad
    normal_force = lift_per_speed_squared * inflow_squared * math.sin(attack_rad)
    force_y = -normal_force * cos_d
    return -normal_force * sin_d, force_y, params.position_x_m * force_y
