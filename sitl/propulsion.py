"""Forward-only ESC, brushless outrunner and propeller of the seed boat.

Chain: throttle command -> ESC duty (PWM average voltage = duty x battery voltage) ->
DC-motor steady speed against the propeller's torque -> first-order lag T_m -> thrust
T = rho D^4 K_T(J) n|n| (Fossen 2021, ch. 9, propeller models) and the current drawn.

The motor is the seed's ROXXY 3548/06 (700 rpm/V). Its steady speed solves
k (V_m - k w) / R - k I_0 = Q(n) with k = 60 / (2 pi Kv) the torque and back-EMF constant,
w = 2 pi n, and Q = rho D^5 K_Q(J) n|n|. K_T and K_Q are linear in the advance ratio
J = u_a / (n D): K(J) = K_0 (1 - J / J_0), so both forces are quadratics in n.
"""

import functools
import math
from dataclasses import dataclass

from sitl.constants import WATER_DENSITY_KG_M3


@dataclass(frozen=True)
class PropulsionParams:
    """ESC, motor and propeller constants (SI)."""

    esc_deadband: float = 0.03
    """Throttle below this is "stopped"; above it the duty rises linearly to 1 (the seed's
    ESC is forward only: neutral servo value 90 = stopped, 180 = full)."""
    motor_kv_rpm_per_v: float = 700.0
    """Kv of the seed's ROXXY/Robbe 3548/06 outrunner."""
    motor_resistance_ohm: float = 0.05
    """Winding (about 40 mOhm, typical of 3548-class 700 Kv outrunners [mem]) plus ESC
    and wiring."""
    motor_no_load_current_a: float = 1.0
    """I_0: iron and friction losses, typical of this motor class [mem]."""
    motor_time_constant_s: float = 0.1
    """T_m: first-order lag of propeller speed (Otter T_n = 0.1 s; research 0.05-0.15 s)."""
    avionics_power_w: float = 3.0
    """Arduino, GPS, XBee Pro, IMU and servo idle through the ESC's 5 V BEC."""
    prop_diameter_m: float = 0.034
    """D: research §1.3 sizes a 40 mm screw for 25 N bollard thrust at 12 000 rpm; this motor
    on a full 6S pack turns about 17 300 rpm at bollard, where 34 mm gives 26.5 N
    (the seed's plastic M4 RC propeller is not specified further)."""
    thrust_coefficient_j0: float = 0.24
    """K_T0: thrust coefficient at J = 0 (research §1.3)."""
    torque_coefficient_j0: float = 0.035
    """K_Q0: torque coefficient at J = 0, K_T0 x 0.145, the K_Q0 / K_T0 ratio of a
    Wageningen B4-70 screw at P/D = 1 (K_T0 about 0.45, 10 K_Q0 about 0.65) [mem]. With one
    J_0 for both coefficients the open-water efficiency J K_T / (2 pi K_Q) is 1.09 J, so the linear fit only holds at
    small J; this boat runs near J = 0.3."""
    zero_thrust_advance_ratio: float = 1.1
    """J_0: advance ratio of zero thrust and torque (research §1.3, about P/D)."""
    wake_fraction: float = 0.05
    """w: u_a = (1 - w) u_r (research §1.3)."""
    thrust_deduction: float = 0.05
    """t: hull surge force = (1 - t) T (research §1.3)."""

    @functools.cached_property
    def torque_constant_n_m_per_a(self) -> float:
        """k = 60 / (2 pi Kv): torque per amp and back-EMF per rad/s (SI)."""
        return 60.0 / (2.0 * math.pi * self.motor_kv_rpm_per_v)


def esc_duty(params: PropulsionParams, throttle: float) -> float:
    """ESC PWM duty 0..1 for a throttle command 0..1 (clamped; below the deadband: 0)."""
    if not throttle > params.esc_deadband:
        return 0.0
    if throttle >= 1.0:
        return 1.0
    return (throttle - params.esc_deadband) / (1.0 - params.esc_deadband)


def propeller_thrust_n(params: PropulsionParams, prop_speed_rev_s: float, advance_speed_m_s: float) -> float:
    """T = rho D^4 K_T(J) n|n| in N, with K_T(J) = K_T0 (1 - J / J_0), J = u_a / (n D)."""
    n = prop_speed_rev_s
    diameter = params.prop_diameter_m
    return (
        WATER_DENSITY_KG_M3
        * diameter**4
        * params.thrust_coefficient_j0
        * (n * abs(n) - abs(n) * advance_speed_m_s / (diameter * params.zero_thrust_advance_ratio))
    )


def propeller_torque_n_m(params: PropulsionParams, prop_speed_rev_s: float, advance_speed_m_s: float) -> float:
    """Q = rho D^5 K_Q(J) n|n| in N m, with K_Q(J) = K_Q0 (1 - J / J_0)."""
    n = prop_speed_rev_s
    diameter = params.prop_diameter_m
    return (
        WATER_DENSITY_KG_M3
        * diameter**5
        * params.torque_coefficient_j0
        * (n * abs(n) - abs(n) * advance_speed_m_s / (diameter * params.zero_thrust_advance_ratio))
    )


def steady_prop_speed_rev_s(params: PropulsionParams, motor_voltage_v: float, advance_speed_m_s: float) -> float:
    """Propeller speed n >= 0 (rev/s) where motor torque equals propeller torque.

    Solves k (V_m - 2 pi k n) / R - k I_0 = rho D^5 K_Q0 (n^2 - n u_a / (D J_0)) for its
    positive root; zero when V_m cannot overcome the no-load current.
    """
    k = params.torque_constant_n_m_per_a
    resistance = params.motor_resistance_ohm
    diameter = params.prop_diameter_m
    torque_scale = WATER_DENSITY_KG_M3 * diameter**5 * params.torque_coefficient_j0
    a = torque_scale
    b = 2.0 * math.pi * k * k / resistance - torque_scale * advance_speed_m_s / (
        diameter * params.zero_thrust_advance_ratio
    )
    c = k * params.motor_no_load_current_a - k * motor_voltage_v / resistance
    if c >= 0.0:
        return 0.0
    # The positive root (-b + sqrt(b^2 - 4ac)) / 2a, rationalised: no cancellation when a is small.
    return -2.0 * c / (b + math.sqrt(b * b - 4.0 * a * c))


def motor_current_a(params: PropulsionParams, prop_speed_rev_s: float, prop_torque_n_m: float) -> float:
    """Motor winding current (A): load torque over k plus the no-load current; 0 at rest.

    Quasi-steady: the current that accelerates the rotor during the lag is neglected.
    """
    if prop_speed_rev_s <= 0.0:
        return 0.0
    return max(prop_torque_n_m, 0.0) / params.torque_constant_n_m_per_a + params.motor_no_load_current_a


def battery_current_a(
    params: PropulsionParams, prop_speed_rev_s: float, winding_current_a: float, battery_voltage_v: float
) -> float:
    """Current drawn from the battery (A): motor electrical power plus avionics over V.

    Motor electrical power = (back-EMF + I R) I; with PWM averaging this equals
    duty x V_batt x I at steady state.
    """
    back_emf_v = params.torque_constant_n_m_per_a * 2.0 * math.pi * prop_speed_rev_s
    motor_power_w = (back_emf_v + winding_current_a * params.motor_resistance_ohm) * winding_current_a
    return (motor_power_w + params.avionics_power_w) / battery_voltage_v
