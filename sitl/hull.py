"""3-DOF (surge, sway, yaw) manoeuvring kinetics of the seed's 0.7 m, 4 kg catamaran.

Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
ch. 6 (manoeuvring models) with an irrotational constant current (ch. 10, ocean currents):

    M nu_r_dot + C_RB(nu_r) nu_r + C_A(nu_r) nu_r + D(nu_r) nu_r = tau

with nu_r = nu - nu_c = (u_r, v_r, r) the velocity through the water in the FRD body frame.
For a constant irrotational current the rigid-body terms written in nu (M_RB nu_dot +
C_RB(nu) nu, with the C_RB parametrisation that does not depend on linear velocity) equal
the same terms written in nu_r, so the whole model runs on nu_r. The centre of gravity is
taken at the body origin (x_g = 0), so M is diagonal:

    M = diag(m - X_udot, m - Y_vdot, I_z - N_rdot)
    C(nu_r) nu_r = [-(m - Y_vdot) v_r r,  (m - X_udot) u_r r,  (X_udot - Y_vdot) u_r v_r]

(the yaw entry is the Munk moment). C is skew-symmetric, so it moves energy between the
axes and never creates any; D is the only energy sink. Damping, with positive magnitudes:

    D(nu_r) nu_r = [(d_u + d_uu |u_r|) u_r,
                    (d_v + d_vU |u_r| + d_vv |v_r|) v_r,
                    (d_r + d_rU |u_r| + d_rr |r|) r]

where the |u_r| terms are the demihulls' lift in sway and yaw (Clarke et al. 1982), which
keeps the turning circle nearly independent of speed as on real hulls.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class CatamaranParams:
    """Rigid-body, added-mass and damping coefficients, all positive magnitudes.

    Fossen's hydrodynamic derivatives are their negatives: X_udot = -surge_added_mass_kg,
    X_u = -surge_linear_damping_n_s_m, and so on. Unless noted, values are from
    research/physics-estimation-guidance.md §1.3 (first-principles estimates scaled from
    Fossen's Otter USV; to be checked by identification on the real boat).
    """

    mass_kg: float = 4.0
    """m: about 4 kg with both packs (the issue's figure; the thesis gives none)."""
    length_m: float = 0.70
    """L: about 0.7 m (the issue; research: a 0.6-0.8 m RC sport catamaran)."""
    beam_m: float = 0.30
    """B: overall beam of the two hulls."""
    draft_m: float = 0.05
    """T: draft of each hull (0.08 m wide), giving C_b about 0.7 for the displacement."""
    yaw_inertia_kg_m2: float = 0.12
    """I_z = m (0.25 L)^2: Otter radius of gyration R66 = 0.25 L."""
    surge_added_mass_kg: float = 0.5
    """-X_udot: Soding (1982) A11 = 2.7 rho V^(5/3) / L^2 = 0.55 kg (MSS addedMassSurge)."""
    sway_added_mass_kg: float = 5.0
    """-Y_vdot: 2 hulls x rho pi T^2 / 2 x L = 5.5 kg; the Otter ratio 1.5 m gives 6 kg."""
    yaw_added_inertia_kg_m2: float = 0.2
    """-N_rdot: about 1.7 I_z (Otter ratio)."""
    surge_linear_damping_n_s_m: float = 0.5
    """-X_u: the low-speed laminar part; keeps the surge decay finite near rest."""
    surge_quadratic_damping_n_s2_m2: float = 2.0
    """-X_|u|u: ITTC friction 1/2 rho S (1 + k) C_f = 0.6 (S 0.21 m^2, Re 7e5, k 0.1) times
    2-3 for wave resistance at Fn 0.38 (1 m/s)."""
    sway_linear_damping_n_s_m: float = 9.0
    """-Y_v = (m - Y_vdot) / T_sway with T_sway = 1 s (Otter's choice)."""
    sway_quadratic_damping_n_s2_m2: float = 40.0
    """-Y_|v|v: cross-flow drag 1/2 rho T L C_D x 2 hulls = 38.5 with C_D = 1.1."""
    yaw_linear_damping_n_m_s: float = 0.32
    """-N_r = (I_z - N_rdot) / T_yaw with T_yaw = 1 s."""
    yaw_quadratic_damping_n_m_s2: float = 0.42
    """-N_|r|r: cross-flow rho T C_D sum over 2 hulls of the integral of |x|^3 = 0.41."""
    sway_lift_damping_kg_m: float = 11.4
    """-dY_v/dU: lift of the two demihulls as low-aspect wings, growing with forward speed.
    Clarke et al. (1982) Y_v' = -pi (T/L)^2 (1 + 0.40 C_b B_h / T) per hull, i.e.
    Y_v = -1/2 rho pi T^2 (1 + 0.4 C_b B_h / T) U = -5.7 U per hull (B_h 0.08 m, C_b 0.7)."""
    yaw_lift_damping_kg_m: float = 1.36
    """-dN_r/dU: Clarke et al. (1982) N_r' = -pi (T/L)^2 (0.25 + 0.039 B_h/T - 0.56 B_h/L) per
    hull, i.e. N_r = -1/2 rho pi T^2 L (0.248) U = -0.68 U per hull. (Clarke's N_v is the Munk
    moment, already in C_A; his Y_r is negligible here.)"""

    @property
    def surge_inertia_kg(self) -> float:
        """M11 = m - X_udot (kg)."""
        return self.mass_kg + self.surge_added_mass_kg

    @property
    def sway_inertia_kg(self) -> float:
        """M22 = m - Y_vdot (kg)."""
        return self.mass_kg + self.sway_added_mass_kg

    @property
    def total_yaw_inertia_kg_m2(self) -> float:
        """M33 = I_z - N_rdot (kg m^2)."""
        return self.yaw_inertia_kg_m2 + self.yaw_added_inertia_kg_m2


def relative_acceleration(
    params: CatamaranParams,
    surge_m_s: float,
    sway_m_s: float,
    yaw_rate_rad_s: float,
    force_x_n: float,
    force_y_n: float,
    moment_z_n_m: float,
) -> tuple[float, float, float]:
    """nu_r_dot = M^-1 (tau - C(nu_r) nu_r - D(nu_r) nu_r).

    Parameters
    ----------
    params
        The hull coefficients.
    surge_m_s, sway_m_s, yaw_rate_rad_s
        nu_r: velocity through the water in the FRD body frame (m/s, m/s, rad/s).
    force_x_n, force_y_n, moment_z_n_m
        tau: external surge and sway force (N) and yaw moment (N m, positive turns to
        starboard) from propeller, rudder and wind.

    Returns
    -------
    (u_r_dot, v_r_dot, r_dot) in m/s^2, m/s^2 and rad/s^2.
    """
    m11 = params.mass_kg + params.surge_added_mass_kg
    m22 = params.mass_kg + params.sway_added_mass_kg
    m33 = params.yaw_inertia_kg_m2 + params.yaw_added_inertia_kg_m2
    u, v, r = surge_m_s, sway_m_s, yaw_rate_rad_s
    damping_x = (params.surge_linear_damping_n_s_m + params.surge_quadratic_damping_n_s2_m2 * abs(u)) * u
    speed = abs(u)
    damping_y = (
        params.sway_linear_damping_n_s_m
        + params.sway_lift_damping_kg_m * speed
        + params.sway_quadratic_damping_n_s2_m2 * abs(v)
    ) * v
    damping_n = (
        params.yaw_linear_damping_n_m_s
        + params.yaw_lift_damping_kg_m * speed
        + params.yaw_quadratic_damping_n_m_s2 * abs(r)
    ) * r
    # C(nu_r) nu_r, rigid body plus added mass (Fossen 2021, ch. 6, 3-DOF with x_g = 0).
    coriolis_x = -m22 * v * r
    coriolis_y = m11 * u * r
    munk_moment = (m22 - m11) * u * v
    return (
        (force_x_n - coriolis_x - damping_x) / m11,
        (force_y_n - coriolis_y - damping_y) / m22,
        (moment_z_n_m - munk_moment - damping_n) / m33,
    )
