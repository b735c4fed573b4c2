"""The in-process simulator: the boat, its environment and its sensors on one clock.

Fixed physics step dt_s = 0.01 s (100 Hz IMU); a GPS fix every 10 steps (10 Hz). Every
random draw comes, in a fixed order, from one numpy Generator seeded by the scenario's seed
(or the override), so a run is the same bit for bit for a given seed. Readings for the
current time are computed once when the time is reached; the getters only return them.
"""

import math
from typing import NamedTuple

import numpy as np

from sitl.battery import BatteryReading
from sitl.boat import Boat, BoatParams, BoatState, Environment
from sitl.constants import GRAVITY_M_S2
from sitl.environment import Current
from sitl.frames import (
    Quaternion,
    Vector3,
    attitude_quaternion,
    body_rates_from_euler_rates,
    body_to_ned_matrix,
    ned_to_body,
)
from sitl.geodesy import LocalFrame
from sitl.gps import GpsReading, GpsReceiver
from sitl.imu import ImuReading, InertialSensors, isa_pressure_pa
from sitl.magnetometer import Magnetometer, earth_field_ned_t
from sitl.noise import NoiseSource
from sitl.rc import RcReading, RcReceiver
from sitl.scenario import Scenario

DT_S = 0.01
"""Physics and IMU step (s)."""
GPS_PERIOD_STEPS = 10
"""Steps between GPS fixes (10 Hz)."""


class Truth(NamedTuple):
    """The true state at time_s, for scoring an autopilot (SI units, NED/FRD)."""

    time_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    north_m: float
    """Position relative to the start point."""
    east_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    quaternion: Quaternion
    """[w, x, y, z] NED-to-body attitude."""
    body_rates_rad_s: Vector3
    """(p, q, r) in body axes."""
    vel_ned_m_s: Vector3
    """Velocity over ground."""
    specific_force_m_s2: Vector3
    """What a perfect accelerometer would read, body axes."""
    surge_m_s: float
    """Speed through the water along body x."""
    sway_m_s: float
    """Speed through the water along body y."""
    speed_through_water_m_s: float
    rudder_rad: float
    """Servo angle, positive trailing edge to starboard (turns to starboard)."""
    prop_rpm: float
    thrust_n: float
    gyro_bias_rad_s: Vector3
    """The gyro's true bias now (turn-on plus random walk)."""
    gps_error_ned_m: Vector3
    """The GPS's true slowly wandering error now (before white noise and latency)."""


def _at_rest_over_ground(heading_rad: float, current: Current) -> BoatState:
    """The boat held still at the start point and let go at time 0: nu_r = -nu_c."""
    current_north, current_east = current.velocity_ned_m_s
    cos_yaw, sin_yaw = math.cos(heading_rad), math.sin(heading_rad)
    return BoatState(
        yaw_rad=heading_rad,
        surge_m_s=-(cos_yaw * current_north + sin_yaw * current_east),
        sway_m_s=-(-sin_yaw * current_north + cos_yaw * current_east),
    )


class Simulation:
    """The boat in its scenario, stepped with zero-order-hold rudder and throttle commands."""

    dt_s: float = DT_S

    def __init__(self, scenario: Scenario, seed: int | None = None, boat_params: BoatParams | None = None) -> None:
        self.scenario = scenario
        self._noise = NoiseSource(np.random.default_rng(scenario.seed if seed is None else seed))
        start = scenario.start
        self.frame = LocalFrame(start.lat_deg, start.lon_deg, start.alt_m)
        self._boat = Boat(
            boat_params or BoatParams(),
            Environment(scenario.current, scenario.wind, scenario.waves),
            self._noise,
            DT_S,
            _at_rest_over_ground(start.heading_rad, scenario.current),
            scenario.battery_charge,
        )
        self._imu = InertialSensors(scenario.imu, DT_S)
        self._static_pressure_pa = isa_pressure_pa(start.alt_m)
        """True pressure at the board: the boat stays on the surface, at the start altitude."""
        self._earth_field = earth_field_ned_t(start.lat_deg, start.lon_deg, start.alt_m, scenario.mag.decimal_year)
        self._mag = Magnetometer(scenario.mag, self._earth_field)
        initial_wander = self._noise.normals(GpsReceiver.INITIAL_NOISE_DRAWS)
        self._gps = GpsReceiver(scenario.gps, self.frame, DT_S, GPS_PERIOD_STEPS * DT_S, initial_wander)
        self._rc = RcReceiver(scenario.rc)
        self._steps = 0
        self._gps_reading: GpsReading | None = None
        self._sample_sensors()

    @property
    def time_s(self) -> float:
        """Simulation time (s), 0 at the start, advancing dt_s per step."""
        return self._steps * DT_S

    @property
    def step_index(self) -> int:
        """Steps taken so far."""
        return self._steps

    @property
    def earth_field_ned_t(self) -> Vector3:
        """The World Magnetic Model field at the start (north, east, down), tesla."""
        return self._earth_field

    def step(self, rudder_command: float, throttle_command: float) -> None:
        """Advance one dt_s holding the commands.

        rudder_command: -1..1, positive turns to starboard (clamped).
        throttle_command: 0..1, forward only (clamped; below the ESC deadband = stopped).
        """
        if not (math.isfinite(rudder_command) and math.isfinite(throttle_command)):
            raise ValueError(f"commands must be finite, got rudder {rudder_command}, throttle {throttle_command}")
        fouled_from = self.scenario.propeller_fouled_from_s
        if fouled_from is not None and self.time_s >= fouled_from:
            self._boat.thrust_factor = self.scenario.propeller_fouled_thrust
        self._boat.step(rudder_command, throttle_command)
        self._steps += 1
        self._sample_sensors()

    def _sample_sensors(self) -> None:
        boat = self._boat
        roll, pitch, roll_rate, pitch_rate = boat.roll_pitch
        yaw = boat.yaw_rad
        body_to_ned = body_to_ned_matrix(roll, pitch, yaw)
        forward_accel, starboard_accel = boat.accel_level_m_s2
        cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
        specific_force_ned = (
            cos_yaw * forward_accel - sin_yaw * starboard_accel,
            sin_yaw * forward_accel + cos_yaw * starboard_accel,
            -GRAVITY_M_S2,
        )
        self._specific_force = ned_to_body(body_to_ned, specific_force_ned)
        self._body_rates = body_rates_from_euler_rates(roll, pitch, roll_rate, pitch_rate, boat.yaw_rate_rad_s)
        imu_noise = self._noise.normals(InertialSensors.NOISE_DRAWS)
        accel, gyro, pressure_pa = self._imu.sample(
            self._specific_force, self._body_rates, self._static_pressure_pa, imu_noise
        )
        mag = self._mag.sample(body_to_ned, boat.battery_current_a, self._noise.normals(Magnetometer.NOISE_DRAWS))
        time_s = self.time_s
        self._imu_reading = ImuReading(time_s, accel, gyro, mag, pressure_pa, self.scenario.imu.temperature_c)
        north, east = boat.position_ned_m
        velocity_north, velocity_east = boat.velocity_ned_m_s
        self._gps.record(north, east, 0.0, (velocity_north, velocity_east, 0.0))
        if self._steps % GPS_PERIOD_STEPS == 0:
            self._gps_reading = self._gps.fix(time_s, self._noise.normals(GpsReceiver.NOISE_DRAWS))
        else:
            self._gps_reading = None

    def imu(self) -> ImuReading:
        """The IMU sample at the current time."""
        return self._imu_reading

    def gps(self) -> GpsReading | None:
        """The GPS report due at the current time, or None between fixes."""
        return self._gps_reading

    def rc(self) -> RcReading | None:
        """The RC receiver output now; None when absent or lost."""
        return self._rc.reading(self.time_s)

    def battery(self) -> BatteryReading:
        """The battery monitor reading now."""
        return self._boat.battery()

    def truth(self) -> Truth:
        """The true state now."""
        boat = self._boat
        roll, pitch, _, _ = boat.roll_pitch
        yaw = boat.yaw_rad
        north, east = boat.position_ned_m
        lat_deg, lon_deg, alt_m = self.frame.to_geodetic(north, east, 0.0)
        surge, sway = boat.velocity_through_water_m_s
        velocity_north, velocity_east = boat.velocity_ned_m_s
        return Truth(
            time_s=self.time_s,
            lat_deg=lat_deg,
            lon_deg=lon_deg,
            alt_m=alt_m,
            north_m=north,
            east_m=east,
            roll_rad=roll,
            pitch_rad=pitch,
            yaw_rad=yaw,
            quaternion=attitude_quaternion(roll, pitch, yaw),
            body_rates_rad_s=self._body_rates,
            vel_ned_m_s=(velocity_north, velocity_east, 0.0),
            specific_force_m_s2=self._specific_force,
            surge_m_s=surge,
            sway_m_s=sway,
            speed_through_water_m_s=math.hypot(surge, sway),
            rudder_rad=boat.rudder_rad,
            prop_rpm=boat.prop_speed_rev_s * 60.0,
            thrust_n=boat.thrust_n,
            gyro_bias_rad_s=self._imu.gyro_bias_rad_s,
            gps_error_ned_m=self._gps.error_ned_m,
        )
