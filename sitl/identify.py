"""`python -m sitl.identify`: measure the boat model as one would measure the real boat.

Runs the in-process plant in flat calm water (no current, wind or waves) and prints:
steady speed against throttle (0.2..1.0, full and 20 % charge), turning-circle diameters
at two approach speeds and several rudder angles, and first-order Nomoto K and T fitted to
a small rudder step at the same two speeds. `--params` also lists every model parameter
with the source or derivation written beside it in the code.
"""

import argparse
import ast
import dataclasses
import inspect
import math
from dataclasses import dataclass

import numpy as np

from sitl.boat import Boat, BoatParams, BoatState, Environment
from sitl.noise import NoiseSource
from sitl.simulation import DT_S

SETTLE_S = 40.0
"""Time to reach a steady straight run or a steady turn (surge time constant is ~1-5 s)."""
APPROACH_SPEEDS_M_S = (0.8, 1.39)
"""Approach speeds for turns and Nomoto fits: a slow troll and the seed's 5 km/h test speed."""
TURN_RUDDER_DEG = (10.0, 20.0, 30.0, 45.0)
NOMOTO_STEP_DEG = 5.0


@dataclass(frozen=True)
class SteadyRun:
    """A straight run at constant throttle, after settling."""

    throttle: float
    speed_m_s: float
    prop_rpm: float
    thrust_n: float
    battery_current_a: float
    battery_voltage_v: float


@dataclass(frozen=True)
class TurningCircle:
    """A steady turn at constant throttle and rudder."""

    rudder_deg: float
    diameter_m: float
    """Least-squares circle fitted to one revolution of the track."""
    kinematic_diameter_m: float
    """2 U / r from the speed over ground and yaw rate in the turn."""
    speed_m_s: float
    yaw_rate_rad_s: float
    drift_deg: float
    """Drift angle atan2(-v, u): how far the bow points inside the track."""


@dataclass(frozen=True)
class NomotoFit:
    """First-order Nomoto model T r' + r = K delta fitted to a rudder step."""

    speed_m_s: float
    gain_per_s: float
    """K (1/s): steady yaw rate per radian of rudder."""
    time_constant_s: float
    """T (s)."""
    rms_residual_rad_s: float


def _boat(params: BoatParams, initial: BoatState = BoatState(), battery_charge: float = 1.0) -> Boat:
    return Boat(params, Environment(), NoiseSource(np.random.default_rng(0)), DT_S, initial, battery_charge)


def _run(boat: Boat, rudder: float, throttle: float, duration_s: float) -> None:
    for _ in range(round(duration_s / DT_S)):
        boat.step(rudder, throttle)


def steady_run(throttle: float, params: BoatParams = BoatParams(), battery_charge: float = 1.0) -> SteadyRun:
    """Settle a straight run at throttle (0..1) and report it."""
    boat = _boat(params, battery_charge=battery_charge)
    _run(boat, 0.0, throttle, SETTLE_S)
    return SteadyRun(
        throttle=throttle,
        speed_m_s=boat.velocity_through_water_m_s[0],
        prop_rpm=boat.prop_speed_rev_s * 60.0,
        thrust_n=boat.thrust_n,
        battery_current_a=boat.battery_current_a,
        battery_voltage_v=boat.battery().voltage_v,
    )


def throttle_for_speed(speed_m_s: float, params: BoatParams = BoatParams()) -> float:
    """Throttle whose steady straight speed is speed_m_s (bisection; speed rises with throttle)."""
    low, high = 0.0, 1.0
    for _ in range(30):
        middle = 0.5 * (low + high)
        if steady_run(middle, params).speed_m_s < speed_m_s:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def fit_circle(points: np.ndarray) -> tuple[float, float, float]:
    """(centre north, centre east, radius) of the least-squares circle through points (N, 2).

    Kasa's algebraic fit: x^2 + y^2 = 2 a x + 2 b y + c, linear in (a, b, c).
    """
    x, y = points[:, 0], points[:, 1]
    design = np.column_stack([2.0 * x, 2.0 * y, np.ones_like(x)])
    (a, b, c), *_ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    return float(a), float(b), float(math.sqrt(c + a * a + b * b))


def turning_circle(throttle: float, rudder_deg: float, params: BoatParams = BoatParams()) -> TurningCircle:
    """Settle a turn at throttle and rudder angle, then fit one revolution of the track."""
    boat = _boat(params)
    rudder = rudder_deg / math.degrees(params.rudder.travel_rad)
    _run(boat, rudder, throttle, SETTLE_S)
    yaw_rate = boat.yaw_rate_rad_s
    points = []
    for _ in range(round(2.0 * math.pi / abs(yaw_rate) / DT_S)):
        boat.step(rudder, throttle)
        points.append(boat.position_ned_m)
    _, _, radius = fit_circle(np.array(points))
    surge, sway = boat.velocity_through_water_m_s
    speed = math.hypot(*boat.velocity_ned_m_s)
    return TurningCircle(
        rudder_deg=rudder_deg,
        diameter_m=2.0 * radius,
        kinematic_diameter_m=2.0 * speed / abs(boat.yaw_rate_rad_s),
        speed_m_s=speed,
        yaw_rate_rad_s=boat.yaw_rate_rad_s,
        drift_deg=math.degrees(math.atan2(-sway, surge)),
    )


def fit_first_order_step(time_s: np.ndarray, response: np.ndarray, step: float) -> tuple[float, float, float]:
    """(K, T, rms residual) of y = K step (1 - exp(-t / T)) fitted by least squares.

    For each T the best K is linear; T is found by golden-section search on log T.
    """

    def best_gain(time_constant_s: float) -> tuple[float, float]:
        shape = step * (1.0 - np.exp(-time_s / time_constant_s))
        gain = float(shape @ response / (shape @ shape))
        return gain, float(np.sqrt(np.mean((response - gain * shape) ** 2)))

    low, high = math.log(1e-3), math.log(100.0)
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(80):
        left = high - ratio * (high - low)
        right = low + ratio * (high - low)
        if best_gain(math.exp(left))[1] < best_gain(math.exp(right))[1]:
            high = right
        else:
            low = left
    time_constant = math.exp(0.5 * (low + high))
    gain, residual = best_gain(time_constant)
    return gain, time_constant, residual


def nomoto_fit(throttle: float, params: BoatParams = BoatParams(), step_deg: float = NOMOTO_STEP_DEG) -> NomotoFit:
    """Settle a straight run, step the rudder by step_deg and fit r(t) for 20 s."""
    boat = _boat(params)
    _run(boat, 0.0, throttle, SETTLE_S)
    speed = boat.velocity_through_water_m_s[0]
    rudder = step_deg / math.degrees(params.rudder.travel_rad)
    rates = []
    for _ in range(round(20.0 / DT_S)):
        boat.step(rudder, throttle)
        rates.append(boat.yaw_rate_rad_s)
    time_s = DT_S * np.arange(1, len(rates) + 1)
    gain, time_constant, residual = fit_first_order_step(time_s, np.array(rates), math.radians(step_deg))
    return NomotoFit(speed, gain, time_constant, residual)


def parameter_sources(instance: object) -> list[tuple[str, object, str]]:
    """(field, value, the docstring written under it) for every field of a params dataclass."""
    class_node = ast.parse(inspect.getsource(type(instance))).body[0]
    assert isinstance(class_node, ast.ClassDef)
    notes: dict[str, str] = {}
    body = class_node.body
    for node, following in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if isinstance(following, ast.Expr) and isinstance(following.value, ast.Constant):
                notes[node.target.id] = " ".join(str(following.value.value).split())
    fields = dataclasses.fields(instance)
    return [(item.name, getattr(instance, item.name), notes.get(item.name, "")) for item in fields]


def _print_parameters(params: BoatParams) -> None:
    print("\nParameters and their sources")
    for group in dataclasses.fields(params):
        component = getattr(params, group.name)
        print(f"  [{group.name}] {type(component).__name__}")
        for name, value, note in parameter_sources(component):
            shown = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"    {name} = {shown}\n        {note}")


def main(argv: list[str] | None = None) -> None:
    """Print the identification tables."""
    parser = argparse.ArgumentParser(prog="python -m sitl.identify", description=__doc__.splitlines()[0])
    parser.add_argument("--params", action="store_true", help="also list every parameter with its source")
    args = parser.parse_args(argv)
    params = BoatParams()
    length_m = params.hull.length_m

    print("Steady speed against throttle (flat water, rudder centred)")
    print("  throttle  speed m/s  km/h   prop rpm  thrust N  current A  pack V | speed at 20 % charge")
    for throttle in np.arange(0.2, 1.01, 0.1):
        full = steady_run(float(throttle), params)
        low = steady_run(float(throttle), params, battery_charge=0.2)
        print(
            f"  {throttle:8.1f}  {full.speed_m_s:9.3f}  {full.speed_m_s * 3.6:4.1f}  {full.prop_rpm:9.0f}"
            f"  {full.thrust_n:8.2f}  {full.battery_current_a:9.2f}  {full.battery_voltage_v:6.2f}"
            f" | {low.speed_m_s:.3f}"
        )

    throttles = [throttle_for_speed(speed, params) for speed in APPROACH_SPEEDS_M_S]
    print(f"\nTurning circles (L = {length_m} m; full rudder = {math.degrees(params.rudder.travel_rad):.0f} deg)")
    print("  approach m/s  throttle  rudder deg  diameter m  (L)    2U/r m  speed m/s  r deg/s  drift deg")
    for speed, throttle in zip(APPROACH_SPEEDS_M_S, throttles):
        for rudder_deg in TURN_RUDDER_DEG:
            turn = turning_circle(throttle, rudder_deg, params)
            print(
                f"  {speed:12.2f}  {throttle:8.3f}  {rudder_deg:10.0f}  {turn.diameter_m:10.2f}"
                f"  ({turn.diameter_m / length_m:3.1f})  {turn.kinematic_diameter_m:6.2f}  {turn.speed_m_s:9.2f}"
                f"  {math.degrees(turn.yaw_rate_rad_s):7.1f}  {turn.drift_deg:9.1f}"
            )

    print(f"\nFirst-order Nomoto model T r' + r = K delta, fitted to a {NOMOTO_STEP_DEG:.0f} deg rudder step")
    print("  speed m/s  K 1/s   T s    K' = K L / U  T' = T U / L  rms residual deg/s")
    for throttle in throttles:
        fit = nomoto_fit(throttle, params)
        print(
            f"  {fit.speed_m_s:9.2f}  {fit.gain_per_s:5.2f}  {fit.time_constant_s:5.2f}"
            f"  {fit.gain_per_s * length_m / fit.speed_m_s:12.2f}"
            f"  {fit.time_constant_s * fit.speed_m_s / length_m:12.2f}"
            f"  {math.degrees(fit.rms_residual_rad_s):18.3f}"
        )
    if args.params:
        _print_parameters(params)


if __name__ == "__main__":
    main()
