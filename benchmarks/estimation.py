"""``python benchmarks/estimation.py``: mavboat's estimator (EST_TYPE 0) against the thesis' (EST_TYPE 1).

Every case is sailed twice in the public in-process closed loop (``mavboat.closed_loop``: the
real simulator and vehicle, the same scenario and seed), once per estimator, with mavboat's
navigation for both (NAV_TYPE 0), at 5 km/h unless the case says otherwise. From the
simulator's truth, while a mission leg is followed (the turns onto each leg included): the
heading estimate's RMS and largest error, each estimate against the truth of the instant it
is made for (after every control step); the position and velocity errors of the navigation
state while it says its position can be trusted; the position standard deviation the estimator reports (EKF_STATUS_REPORT); the cost of
one IMU update, as a ratio to the thesis' filters timed in the same case. With the ``ahrs``
package installed, its Madgwick filter (gain 0.041) is run on the IMU samples of mavboat's run
as an outside reference (the same compass correction and declination as mavboat's).

Calibrations are measured in the simulator as a boat would on the water: the motor's field per
ampere from a throttle ramp held straight (compassmot), the iron from two circles driven level
(``estimators.level_calibration``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from estimators.compass_correction import CompassCorrection, motor_compensation_t_per_a  # noqa: E402
from estimators.declination import decimal_year, geomagnetic_field  # noqa: E402
from estimators.level_calibration import fit_level_calibration  # noqa: E402
from mavboat.closed_loop import ClosedLoop  # noqa: E402
from mavboat.modes import ModeNumber  # noqa: E402
from mission.builders import cycle_mission  # noqa: E402
from mission.geodesy import GeoPoint, LocalFrame  # noqa: E402
from mission.items import Mission  # noqa: E402
from sitl.environment import Current, Wind  # noqa: E402
from sitl.scenario import Scenario, StartPose  # noqa: E402
from sitl.simulation import Simulation  # noqa: E402
from sitl.waves import WaveParams  # noqa: E402

MILLIGAUSS_T = 1e-7
LEG_SPEED_M_S = 5.0 / 3.6
MAVBOAT, THESIS = 0, 1


@dataclass(frozen=True)
class Place:
    """A home on the water."""

    name: str
    lat_deg: float
    lon_deg: float
    alt_m: float


VICCHIO = Place("Vicchio 44N", 43.936445, 11.465400, 190.0)
SYDNEY = Place("Sydney 34S", -33.7952, 150.9983, 0.0)
UTQIAGVIK = Place("Utqiagvik 71N", 71.29, -156.78, 0.0)


def square_mission(place: Place, side_m: float = 40.0, cycles: int = 5) -> Mission:
    """Home, then a square east, north-east, north of it, ``cycles`` times, no holds."""
    frame = LocalFrame(place.lat_deg, place.lon_deg)
    corners = [frame.to_latlon(n, e) for n, e in ((0.0, side_m), (side_m, side_m), (side_m, 0.0), (0.0, 0.0))]
    return cycle_mission(GeoPoint(place.lat_deg, place.lon_deg), corners, cycles, 0.0, 2.0)


def straight_mission(place: Place, length_m: float = 150.0, cycles: int = 3) -> Mission:
    """Out ``length_m`` north-east and back, ``cycles`` times: long straight legs."""
    frame = LocalFrame(place.lat_deg, place.lon_deg)
    far = length_m / math.sqrt(2.0)
    points = [frame.to_latlon(far, far), frame.to_latlon(0.0, 0.0)]
    return cycle_mission(GeoPoint(place.lat_deg, place.lon_deg), points, cycles, 0.0, 2.0)


def at(place: Place, scenario: Scenario) -> Scenario:
    """``scenario`` with the boat starting at ``place``, bow north, in today's magnetic field (the
    vehicle's model is evaluated at today's date: at 71 N the declination moves 0.5 deg a year)."""
    mag = dataclasses.replace(scenario.mag, decimal_year=decimal_year_now())
    return dataclasses.replace(scenario, start=StartPose(place.lat_deg, place.lon_deg, place.alt_m, 0.0), mag=mag)


CALM = Scenario.default()
WAVES = dataclasses.replace(CALM, waves=WaveParams(0.08, 1.3, math.radians(315.0)),
                            wind=Wind(4.0, math.radians(315.0), 1.0))
CURRENT = dataclasses.replace(CALM, current=Current(0.3, math.radians(70.0)))
HIGH_MOTOR_FIELD = dataclasses.replace(CALM, mag=dataclasses.replace(CALM.mag, motor_t_per_a=(6e-7, -2e-7, 8e-7)))
IRON = dataclasses.replace(CALM, mag=dataclasses.replace(
    CALM.mag, hard_iron_t=(120e-7, -80e-7, 250e-7),
    soft_iron=((1.04, 0.03, -0.02), (0.03, 0.97, 0.01), (-0.02, 0.01, 1.01))))
GLITCH_S = (80.0, 90.0)
GLITCH = dataclasses.replace(CALM, gps=dataclasses.replace(
    CALM.gps, glitch_from_s=GLITCH_S[0], glitch_until_s=GLITCH_S[1], glitch_offset_ne_m=(20.0, 0.0)))
OUTAGE_S = (80.0, 100.0)
OUTAGE = dataclasses.replace(CALM, gps=dataclasses.replace(CALM.gps, lost_from_s=OUTAGE_S[0], lost_until_s=OUTAGE_S[1]))


@dataclass(frozen=True)
class Case:
    """One row pair of the table: where, in what world, on what mission, with what parameters."""

    label: str
    place: Place
    scenario: Scenario
    mission: str = "square"
    params: dict[str, float] = field(default_factory=dict)
    duration_s: float = 180.0


@dataclass
class Result:
    """What the truth says about one run."""

    armed: bool
    heading_rms_deg: float = math.nan
    heading_max_deg: float = math.nan
    position_rms_m: float = math.nan
    position_max_m: float = math.nan
    velocity_rms_m_s: float = math.nan
    reported_sd_m: float = math.nan
    update_cost_s: float = math.nan
    note: str = ""
    reference: tuple[float, float] | None = None
    """The ``ahrs`` Madgwick filter's heading RMS and max on the same samples, deg."""


def measure_motor_compensation(scenario: Scenario, seed: int) -> tuple[float, float, float]:
    """COMPASS_MOT (mGauss/A): the throttle ramped from 0 to full over 20 s, rudder centred, the
    field against the battery current (the heading stays put in calm water)."""
    sim = Simulation(scenario, seed=seed)
    fields, currents = [], []
    for step in range(2500):
        throttle = min(1.0, max(0.0, (step - 500) / 2000.0))
        sim.step(0.0, throttle)
        fields.append(sim.imu().mag_t)
        currents.append(sim.battery().current_a)
    compensation, _ = motor_compensation_t_per_a(np.array(fields), np.array(currents))
    return tuple(value / MILLIGAUSS_T for value in compensation)


def calibrate_on_water(scenario: Scenario, seed: int) -> tuple[dict[str, float], float]:
    """COMPASS_OFS/DIA/ODI from two slow circles (rudder hard over, motor slow: little current),
    fitted level against the World Magnetic Model; and the fitness, mGauss."""
    sim = Simulation(scenario, seed=seed)
    samples = []
    for step in range(6000):
        sim.step(1.0, 0.25)
        if step > 500:
            samples.append(sim.imu().mag_t)
    start = scenario.start
    wmm = geomagnetic_field(start.lat_deg, start.lon_deg, start.alt_m, scenario.mag.decimal_year)
    north, east, down = wmm.field_ned_t
    fit = fit_level_calibration(np.array(samples), math.hypot(north, east), down)
    params = {f"COMPASS_OFS_{a}": v / MILLIGAUSS_T for a, v in zip("XYZ", fit.offsets_t)}
    params.update({f"COMPASS_DIA_{a}": v for a, v in zip("XYZ", fit.diagonal)})
    params.update({f"COMPASS_ODI_{a}": v for a, v in zip("XYZ", fit.off_diagonal)})
    return params, fit.fitness_t / MILLIGAUSS_T


def sail(case: Case, est_type: int, seed: int, with_reference: bool) -> Result:
    """Sail ``case`` once with EST_TYPE ``est_type``."""
    mission = square_mission(case.place) if case.mission == "square" else straight_mission(case.place)
    params = {"WP_SPEED": LEG_SPEED_M_S, "FS_GPS_ENABLE": 0, **case.params, "EST_TYPE": est_type, "NAV_TYPE": 0}
    frame = LocalFrame(case.place.lat_deg, case.place.lon_deg)
    with tempfile.TemporaryDirectory() as state_dir:
        loop = ClosedLoop(Path(state_dir), scenario=at(case.place, case.scenario), seed=seed, params=params)
        try:
            loop.vehicle.mission_service.replace(mission)
            try:
                loop.wait_ready(60.0)
                loop.arm()
            except RuntimeError as refusal:
                return Result(False, note=f"cannot arm: {str(refusal)[:60]}")
            loop.vehicle.modes.set_mode(ModeNumber.AUTO, "benchmark")
            estimator = loop.vehicle.algorithms.estimator
            timing = [0.0, 0]
            imu_log: list[tuple] = []
            update = estimator.on_imu

            def timed_update(sample) -> None:
                started = time.perf_counter()
                update(sample)
                timing[0] += time.perf_counter() - started
                timing[1] += 1
                if with_reference:
                    battery = loop.vehicle.state.battery
                    current = battery.current_a if battery is not None else 0.0
                    imu_log.append((sample, current, loop.sim.truth().yaw_rad, following(loop)))

            estimator.on_imu = timed_update
            rows: list[tuple] = []
            truths = {}

            def keep_truth(l: ClosedLoop) -> None:
                truths[round(l.sim.time_s * 1e6)] = l.sim.truth()

            def observe(vehicle, now_s: float) -> None:
                """After each control step: the estimate against the truth of the same instant."""
                nav = vehicle.state.nav
                truth = truths.pop(round(now_s * 1e6), None)
                if nav is None or truth is None:
                    return
                north, east = frame.to_ne(nav.lat_deg, nav.lon_deg) if math.isfinite(nav.lat_deg) else (math.nan,) * 2
                true_north, true_east = frame.to_ne(truth.lat_deg, truth.lon_deg)
                variance = estimator.status(now_s).position_variance_m2
                rows.append((truth.time_s, math.remainder(nav.yaw_rad - truth.yaw_rad, 2 * math.pi),
                             north - true_north, east - true_east, nav.vel_ned_m_s[0] - truth.vel_ned_m_s[0],
                             nav.vel_ned_m_s[1] - truth.vel_ned_m_s[1], math.sqrt(variance), following(loop),
                             nav.position_ok))
                truths.clear()

            loop.observers.append(keep_truth)
            loop.vehicle.recorders.append(observe)
            loop.run(case.duration_s)
            announced = [text for _, text in loop.announced if "glitch" in text.lower()]
        finally:
            loop.close()
    table = np.array(rows, dtype=float)
    legs = table[:, 7] > 0
    heading = np.degrees(table[legs, 1])
    trusted = table[:, 8] > 0  # while the estimator says its position can be trusted
    position = np.hypot(table[trusted, 2], table[trusted, 3])
    result = Result(True, heading_rms_deg=_rms(heading), heading_max_deg=float(np.max(np.abs(heading))),
                    position_rms_m=_rms(position), position_max_m=float(np.nanmax(position)),
                    velocity_rms_m_s=_rms(np.hypot(table[trusted, 4], table[trusted, 5])),
                    reported_sd_m=float(np.nanmean(table[:, 6])), update_cost_s=timing[0] / max(1, timing[1]))
    result.note = _note(case, table, announced)
    if with_reference:
        result.reference = madgwick_reference(imu_log, case, params)
    return result


def following(loop: ClosedLoop) -> bool:
    """A mission leg is being followed."""
    last = loop.vehicle.missions.last
    return loop.vehicle.state.mode.number == ModeNumber.AUTO and last is not None and last.leg is not None


def _note(case: Case, table: np.ndarray, announced: list[str]) -> str:
    time_s = table[:, 0]
    if case.scenario is GLITCH:
        before = (time_s > GLITCH_S[0] - 5.0) & (time_s < GLITCH_S[0])
        during = (time_s >= GLITCH_S[0]) & (time_s < GLITCH_S[1] + 2.0)
        offset = table[before, 2:4].mean(axis=0)
        moved = float(np.max(np.hypot(table[during, 2] - offset[0], table[during, 3] - offset[1])))
        return f"moved {moved:.2f} m by the 20 m glitch; announced: {'yes' if announced else 'no'}"
    if case.scenario is OUTAGE:
        lost = table[(time_s >= OUTAGE_S[0]) & (table[:, 8] == 0)]
        delay = lost[0, 0] - OUTAGE_S[0] if len(lost) else math.nan
        end = table[np.argmin(np.abs(time_s - (OUTAGE_S[1] - 0.05)))]
        error_per_axis = math.hypot(end[2], end[3]) / math.sqrt(2.0)
        if not math.isfinite(end[6]):
            return f"unhealthy {delay:.2f} s after loss; no position while lost (the last fix's, no fix)"
        return (f"unhealthy {delay:.2f} s after loss; dead reckoning after 20 s: error {error_per_axis:.1f} m "
                f"per axis, reported sd {end[6]:.1f} m")
    return ""


def madgwick_reference(imu_log: list[tuple], case: Case, params: dict[str, float]) -> tuple[float, float] | None:
    """The ``ahrs`` package's Madgwick MARG filter on the same samples, heading error on the legs, deg."""
    try:
        from ahrs.common.orientation import ecompass
        from ahrs.filters import Madgwick
    except ImportError:
        return None
    correction = CompassCorrection(
        offsets_t=tuple(params.get(f"COMPASS_OFS_{a}", 0.0) * MILLIGAUSS_T for a in "XYZ"),
        diagonal=tuple(params.get(f"COMPASS_DIA_{a}", 1.0) for a in "XYZ"),
        off_diagonal=tuple(params.get(f"COMPASS_ODI_{a}", 0.0) for a in "XYZ"),
        motor_t_per_a=tuple(params.get(f"COMPASS_MOT_{a}", 0.0) * MILLIGAUSS_T * (params.get("COMPASS_MOTCT") == 2)
                            for a in "XYZ"))
    start = case.place
    declination = geomagnetic_field(start.lat_deg, start.lon_deg, start.alt_m,
                                    decimal_year_now()).declination_rad
    madgwick = Madgwick(frequency=100.0, gain=0.041)
    first = imu_log[0][0]
    q = ecompass(-np.array(first.accel_m_s2), np.array(first.mag_t) * 1e9, frame="NED", representation="quaternion")
    errors = []
    for sample, current, true_yaw, on_leg in imu_log:
        mag = np.array(correction.apply(sample.mag_t, current)) * 1e9
        q = madgwick.updateMARG(q, gyr=np.array(sample.gyro_rad_s), acc=-np.array(sample.accel_m_s2), mag=mag)
        w, x, y, z = q
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) + declination
        if on_leg:
            errors.append(math.degrees(math.remainder(yaw - true_yaw, 2 * math.pi)))
    errors = np.array(errors)
    return _rms(errors), float(np.max(np.abs(errors)))


def decimal_year_now() -> float:
    """The magnetic model's epoch the vehicle uses (now)."""
    from datetime import datetime, timezone

    return decimal_year(datetime.now(timezone.utc))


def _rms(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(values ** 2))) if values.size else math.nan


def cases(seed: int) -> list[Case]:
    """The table's cases, with the calibrations measured first."""
    motor = measure_motor_compensation(HIGH_MOTOR_FIELD, seed)
    motor_params = {"COMPASS_MOT_X": motor[0], "COMPASS_MOT_Y": motor[1], "COMPASS_MOT_Z": motor[2], "COMPASS_MOTCT": 2}
    iron_params, fitness_mg = calibrate_on_water(IRON, seed)
    print(f"  level calibration from two circles: fitness {fitness_mg:.1f} mG; "
          + ", ".join(f"{name} {value:.3f}" for name, value in iron_params.items()))
    calm_motor = measure_motor_compensation(CALM, seed)
    default_motor = {"COMPASS_MOT_X": calm_motor[0], "COMPASS_MOT_Y": calm_motor[1],
                     "COMPASS_MOT_Z": calm_motor[2], "COMPASS_MOTCT": 2}
    print(f"  COMPASS_MOT measured on a throttle ramp: ({motor[0]:.2f}, {motor[1]:.2f}, {motor[2]:.2f}) mG/A "
          f"(simulated field: (6, -2, 8) mG/A); in the default world "
          f"({calm_motor[0]:.2f}, {calm_motor[1]:.2f}, {calm_motor[2]:.2f}) (simulated: (1.5, -0.5, 2))")
    return [
        Case("calm, straight", VICCHIO, CALM, "straight", default_motor),
        Case("calm, straight", SYDNEY, CALM, "straight", default_motor),
        Case("calm, turns", VICCHIO, CALM, "square", default_motor),
        Case("calm, turns", SYDNEY, CALM, "square", default_motor),
        Case("calm, turns", UTQIAGVIK, CALM, "square", default_motor),
        Case("waves + wind + turns", VICCHIO, WAVES, "square", default_motor),
        Case("waves + wind + turns", SYDNEY, WAVES, "square", default_motor),
        Case("waves + wind + turns", UTQIAGVIK, WAVES, "square", default_motor),
        Case("current 0.3 m/s (course != heading)", VICCHIO, CURRENT, "square", default_motor),
        Case("motor field x4, 8 km/h, no COMPASS_MOT", VICCHIO, HIGH_MOTOR_FIELD, "square", {"WP_SPEED": 2.2}),
        Case("motor field x4, 8 km/h, COMPASS_MOT", VICCHIO, HIGH_MOTOR_FIELD, "square",
             {"WP_SPEED": 2.2, **motor_params}),
        Case("hard+soft iron, uncalibrated", VICCHIO, IRON, "square", default_motor),
        Case("hard+soft iron, calibrated on water", VICCHIO, IRON, "square", {**default_motor, **iron_params}),
        Case("GPS glitch 20 m for 10 s", VICCHIO, GLITCH, "square", default_motor),
        Case("GPS outage 20 s", VICCHIO, OUTAGE, "square", default_motor),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1, help="the simulator's seed for every run")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per run (default 180)")
    parser.add_argument("--only", default=None, help="run only the cases whose label contains this text")
    args = parser.parse_args(argv)
    print("Estimation: mavboat (EST_TYPE 0) vs the thesis (EST_TYPE 1), NAV_TYPE 0, legs at 5 km/h; "
          "errors against the simulator's truth")
    selected = [c for c in cases(args.seed) if args.only is None or args.only in c.label]
    header = (f"{'case':<40} {'place':<14} {'est':<8} {'hdg RMS':>8} {'hdg max':>8} {'pos RMS':>8} "
              f"{'pos max':>8} {'vel RMS':>8} {'rep. sd':>8} {'cost':>7}  note")
    print(header)
    print("-" * len(header))
    for case in selected:
        if args.duration is not None:
            case = dataclasses.replace(case, duration_s=args.duration)
        thesis = sail(case, THESIS, args.seed, with_reference=False)
        ours = sail(case, MAVBOAT, args.seed, with_reference=True)
        for label, result in (("mavboat", ours), ("thesis", thesis)):
            cost = (f"x{result.update_cost_s / thesis.update_cost_s:.2f}"
                    if result.armed and thesis.armed else "")
            if not result.armed:
                print(f"{case.label:<40} {case.place.name:<14} {label:<8} {'':>8} {'':>8} {'':>8} {'':>8} {'':>8} "
                      f"{'':>8} {cost:>7}  {result.note}")
                continue
            print(f"{case.label:<40} {case.place.name:<14} {label:<8} {result.heading_rms_deg:8.2f} "
                  f"{result.heading_max_deg:8.2f} {result.position_rms_m:8.2f} {result.position_max_m:8.2f} "
                  f"{result.velocity_rms_m_s:8.3f} {result.reported_sd_m:8.2f} {cost:>7}  {result.note}")
        if ours.reference is not None:
            print(f"{case.label:<40} {case.place.name:<14} {'ahrs':<8} {ours.reference[0]:8.2f} {ours.reference[1]:8.2f}"
                  f"  (Madgwick 0.041 on mavboat's run's samples)")
    print("hdg: heading error on the legs, deg; pos: horizontal position error, m; vel: horizontal velocity "
          "error, m/s; rep. sd: the position standard deviation per axis the estimator reports, m; cost: one IMU "
          "update as a multiple of the thesis' filters in the same case")
    return 0


if __name__ == "__main__":
    sys.exit(main())
