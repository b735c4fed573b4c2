"""The plant: hull, propulsion, rudder, battery, current, wind and waves stepped together.

One fixed step of forward Euler for the velocities (the hull's time constants are 0.2-1 s
against a 0.01 s step), then positions from the updated velocities; the propeller lag and
the wind gust use their exact discretisations. Commands are held for the step.
"""

import math
from dataclasses import dataclass, field

from sitl.battery import Battery, BatteryParams, BatteryReading
from sitl.environment import Current, GustProcess, Wind, WindageParams, wind_forces
from sitl.frames import wrap_pi
from sitl.hull import CatamaranParams, relative_acceleration
from sitl.noise import NoiseSource
from sitl.propulsion import (
    PropulsionParams,
    battery_current_a,
    esc_duty,
    motor_current_a,
    propeller_thrust_n,
    propeller_torque_n_m,
    steady_prop_speed_rev_s,
)
from sitl.rudder import RudderParams, Servo, rudder_forces
from sitl.waves import RollPitchParams, WaveForces, WaveMotion, WaveParams


@dataclass(frozen=True)
class BoatParams:
    """Everything physical about the boat itself (not its environment)."""

    hull: CatamaranParams = field(default_factory=CatamaranParams)
    propulsion: PropulsionParams = field(default_factory=PropulsionParams)
    rudder: RudderParams = field(default_factory=RudderParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    windage: WindageParams = field(default_factory=WindageParams)
    roll_pitch: RollPitchParams = field(default_factory=RollPitchParams)


@dataclass(frozen=True)
class BoatState:
    """Planar pose and velocity through the water, to start a boat from."""

    north_m: float = 0.0
    east_m: float = 0.0
    yaw_rad: float = 0.0
    surge_m_s: float = 0.0
    """u_r: forward speed through the water."""
    sway_m_s: float = 0.0
    """v_r: starboard speed through the water."""
    yaw_rate_rad_s: float = 0.0
    prop_speed_rev_s: float = 0.0


@dataclass(frozen=True)
class Environment:
    """Current, wind and sea state around the boat."""

    current: Current = field(default_factory=Current)
    wind: Wind = field(default_factory=Wind)
    waves: WaveParams = field(default_factory=WaveParams)


class Boat:
    """Integrates the boat's motion one fixed step at a time."""

    def __init__(
        self,
        params: BoatParams,
        environment: Environment,
        noise: NoiseSource,
        dt_s: float,
        initial: BoatState = BoatState(),
        battery_charge: float = 1.0,
    ) -> None:
        self.params = params
        self.environment = environment
        self.dt_s = dt_s
        self._noise = noise
        self._steps = 0
        self._servo = Servo(params.rudder)
        self._battery = Battery(params.battery, battery_charge)
        self._motor_decay = math.exp(-dt_s / params.propulsion.motor_time_constant_s)
        wind = environment.wind
        self._gust = GustProcess(
            wind.gust_m_s, params.windage.gust_time_constant_s, dt_s, wind.gust_m_s * noise.normals(1)[0]
        )
        wave_phase_rad = noise.uniform(-math.pi, math.pi)
        hull = params.hull
        self._waves = WaveMotion(environment.waves, params.roll_pitch, hull.length_m, hull.beam_m, wave_phase_rad)
        wave_forces = WaveForces(environment.waves, hull, wave_phase_rad)
        self._wave_forces = wave_forces if wave_forces.active else None
        self._current_north, self._current_east = environment.current.velocity_ned_m_s
        self._cos_wind_from = math.cos(wind.from_rad)
        self._sin_wind_from = math.sin(wind.from_rad)
        self._north_m = initial.north_m
        self._east_m = initial.east_m
        self._yaw_rad = wrap_pi(initial.yaw_rad)
        self._surge = initial.surge_m_s
        self._sway = initial.sway_m_s
        self._yaw_rate = initial.yaw_rate_rad_s
        self._prop_speed = initial.prop_speed_rev_s
        self._thrust_n = 0.0
        self.thrust_factor = 1.0
        """Share of the propeller's thrust that reaches the water (below 1 when fouled)."""
        self._battery_current_a = 0.0
        self._accel_level = (0.0, 0.0)
        self._velocity_ned = self._ground_velocity()

    def _ground_velocity(self) -> tuple[float, float]:
        cos_yaw, sin_yaw = math.cos(self._yaw_rad), math.sin(self._yaw_rad)
        return (
            cos_yaw * self._surge - sin_yaw * self._sway + self._current_north,
            sin_yaw * self._surge + cos_yaw * self._sway + self._current_east,
        )

    def step(self, rudder_command: float, throttle_command: float) -> None:
        """Advance dt_s holding rudder (-1..1, + turns to starboard) and throttle (0..1)."""
        params = self.params
        propulsion = params.propulsion
        dt = self.dt_s
        u, v, r = self._surge, self._sway, self._yaw_rate
        rudder_rad = self._servo.update(rudder_command, dt)
        advance = (1.0 - propulsion.wake_fraction) * u
        prop_speed = self._prop_speed
        thrust = propeller_thrust_n(propulsion, prop_speed, advance) * self.thrust_factor
        winding_a = motor_current_a(propulsion, prop_speed, propeller_torque_n_m(propulsion, prop_speed, advance))
        battery_voltage = self._battery.voltage_v
        self._battery_current_a = battery_current_a(propulsion, prop_speed, winding_a, battery_voltage)
        motor_voltage = esc_duty(propulsion, throttle_command) * battery_voltage
        target_speed = steady_prop_speed_rev_s(propulsion, motor_voltage, advance)
        self._prop_speed = target_speed + (prop_speed - target_speed) * self._motor_decay
        self._battery.step(self._battery_current_a, dt)
        self._thrust_n = thrust

        rudder_x, rudder_y, rudder_n = rudder_forces(
            params.rudder, rudder_rad, advance, v, r, thrust, propulsion.prop_diameter_m
        )
        wind_x, wind_y, wind_n = self._wind_forces(self._gust.step(self._noise.normals(1)[0]))
        force_x = (1.0 - propulsion.thrust_deduction) * thrust + rudder_x + wind_x
        force_y = rudder_y + wind_y
        moment_n = rudder_n + wind_n
        if self._wave_forces is not None:
            wave_x, wave_y, wave_n = self._wave_forces.body_forces(
                self._north_m, self._east_m, self._yaw_rad, self._steps * dt
            )
            force_x, force_y, moment_n = force_x + wave_x, force_y + wave_y, moment_n + wave_n
        du, dv, dr = relative_acceleration(params.hull, u, v, r, force_x, force_y, moment_n)
        # NED acceleration in yaw-aligned level axes: nu_r_dot + r x nu_r (the current is constant).
        self._accel_level = (du - r * v, dv + r * u)
        self._surge = u + du * dt
        self._sway = v + dv * dt
        self._yaw_rate = r + dr * dt
        self._yaw_rad = wrap_pi(self._yaw_rad + self._yaw_rate * dt)
        self._velocity_ned = self._ground_velocity()
        self._north_m += self._velocity_ned[0] * dt
        self._east_m += self._velocity_ned[1] * dt
        self._waves.step(self._north_m, self._east_m, self._yaw_rad, (self._steps + 1) * dt, dt)
        self._steps += 1

    def _wind_forces(self, gust_m_s: float) -> tuple[float, float, float]:
        wind_speed = max(0.0, self.environment.wind.speed_m_s + gust_m_s)
        if wind_speed == 0.0:
            return 0.0, 0.0, 0.0
        # The air moves toward from + pi; relative wind = wind velocity - ground velocity.
        air_north = -wind_speed * self._cos_wind_from - self._velocity_ned[0]
        air_east = -wind_speed * self._sin_wind_from - self._velocity_ned[1]
        cos_yaw, sin_yaw = math.cos(self._yaw_rad), math.sin(self._yaw_rad)
        return wind_forces(
            self.params.windage,
            self.params.hull.length_m,
            cos_yaw * air_north + sin_yaw * air_east,
            -sin_yaw * air_north + cos_yaw * air_east,
        )

    @property
    def time_s(self) -> float:
        """Simulation time (s) since the start."""
        return self._steps * self.dt_s

    @property
    def position_ned_m(self) -> tuple[float, float]:
        """(north, east) in metres from the start origin."""
        return self._north_m, self._east_m

    @property
    def yaw_rad(self) -> float:
        """Heading, 0 = north, clockwise, wrapped to (-pi, pi]."""
        return self._yaw_rad

    @property
    def velocity_through_water_m_s(self) -> tuple[float, float]:
        """(u_r, v_r): surge and sway speed through the water, body axes."""
        return self._surge, self._sway

    @property
    def yaw_rate_rad_s(self) -> float:
        """r: rate of change of heading (rad/s)."""
        return self._yaw_rate

    @property
    def velocity_ned_m_s(self) -> tuple[float, float]:
        """(north, east) velocity over ground (m/s)."""
        return self._velocity_ned

    @property
    def accel_level_m_s2(self) -> tuple[float, float]:
        """Horizontal acceleration over the last step in yaw-aligned level axes (fwd, stbd)."""
        return self._accel_level

    @property
    def roll_pitch(self) -> tuple[float, float, float, float]:
        """(roll, pitch, roll rate, pitch rate) from the waves, rad and rad/s."""
        waves = self._waves
        return waves.roll_rad, waves.pitch_rad, waves.roll_rate_rad_s, waves.pitch_rate_rad_s

    @property
    def rudder_rad(self) -> float:
        """Servo angle (rad, positive trailing edge to starboard)."""
        return self._servo.angle_rad

    @property
    def prop_speed_rev_s(self) -> float:
        """Propeller speed (rev/s)."""
        return self._prop_speed

    @property
    def thrust_n(self) -> float:
        """Propeller thrust over the last step (N)."""
        return self._thrust_n

    @property
    def battery_current_a(self) -> float:
        """Current drawn from the battery over the last step (A)."""
        return self._battery_current_a

    def battery(self) -> BatteryReading:
        """Battery monitor reading now."""
        return self._battery.reading()
