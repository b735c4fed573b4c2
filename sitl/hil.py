"""The simulator side of PX4's HIL MAVLink interface, in lockstep.

Per physics step k (time_usec = round(time_s x 1e6), strictly increasing from 0):
HIL_GPS when a fix is due (10 Hz), HIL_RC_INPUTS_RAW (50 Hz, when the receiver is present),
BATTERY_STATUS (10 Hz), then HIL_SENSOR last. Steps go in lockstep frames of
``frame_steps`` steps (2 by default: 20 ms, the vehicle's control period): the frame's
messages travel in one datagram, and the simulator then waits for the
HIL_ACTUATOR_CONTROLS whose time_usec equals the frame's last HIL_SENSOR, ignoring
everything else. Time does not advance without it; the command is held for the next
``frame_steps`` steps (zero-order hold, as a servo frame holds it); the frame is sent again
after each 0.5 s of silence, so the vehicle may start before or after the simulator. controls[2] is the
rudder (-1..1, + turns to starboard), controls[3] the throttle (0..1). After the step,
HIL_STATE_QUATERNION and SIM_STATE go to the optional truth endpoint at 25 Hz.

Pacing (speedup X > 0) holds sim time / X against wall time from one origin, so it does
not drift; the origin is set at the first answered step and again after the vehicle has
stalled (a re-send), so that a pause is not followed by a burst.
"""

import math
import os
import time
from collections.abc import Callable

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402  (MAVLINK20 must be set first)
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from sitl import hil_messages  # noqa: E402
from sitl.simulation import GPS_PERIOD_STEPS, Simulation  # noqa: E402

SITL_COMPONENT_ID = mavlink.MAV_COMP_ID_USER1
"""The simulator's MAVLink component id (25)."""
RESEND_AFTER_S = 0.5
"""Wall time without the matching HIL_ACTUATOR_CONTROLS before the step is sent again."""
RC_PERIOD_STEPS = 2
"""HIL_RC_INPUTS_RAW every 2 steps (50 Hz)."""
BATTERY_PERIOD_STEPS = GPS_PERIOD_STEPS
"""BATTERY_STATUS every 10 steps (10 Hz)."""
DEFAULT_FRAME_STEPS = 2
"""Physics steps per lockstep frame (2 x 10 ms = the vehicle's 50 Hz control period)."""
TRUTH_PERIOD_STEPS = 4
"""HIL_STATE_QUATERNION and SIM_STATE every 4 steps (25 Hz; the brief asks for 20 Hz or more)."""
RUDDER_CONTROL_INDEX = 2
THROTTLE_CONTROL_INDEX = 3


class StopRequested(Exception):
    """Raised (from a signal handler) to end the loop cleanly."""


def time_usec(time_s: float) -> int:
    """Simulation time in whole microseconds, the HIL messages' time_usec."""
    return round(time_s * 1e6)


def sensor_messages(sim: Simulation) -> list[mavlink.MAVLink_message]:
    """The messages for the vehicle at the current step, in sending order (HIL_SENSOR last)."""
    stamp = time_usec(sim.time_s)
    messages: list[mavlink.MAVLink_message] = []
    gps = sim.gps()
    if gps is not None:
        messages.append(hil_messages.hil_gps(gps, stamp))
    if sim.step_index % RC_PERIOD_STEPS == 0:
        rc = sim.rc()
        if rc is not None:
            messages.append(hil_messages.hil_rc_inputs_raw(rc, stamp))
    if sim.step_index % BATTERY_PERIOD_STEPS == 0:
        messages.append(hil_messages.battery_status(sim.battery()))
    messages.append(hil_messages.hil_sensor(sim.imu(), stamp))
    return messages


def truth_messages(sim: Simulation) -> list[mavlink.MAVLink_message]:
    """HIL_STATE_QUATERNION and SIM_STATE of the current true state."""
    truth = sim.truth()
    return [hil_messages.hil_state_quaternion(truth, time_usec(truth.time_s)), hil_messages.sim_state(truth)]


def commands_from_controls(controls: list[float]) -> tuple[float, float]:
    """(rudder -1..1, throttle 0..1) from HIL_ACTUATOR_CONTROLS.controls; NaN or missing -> 0."""

    def channel(index: int, low: float) -> float:
        if index >= len(controls):
            return 0.0
        value = controls[index]
        if not math.isfinite(value):
            return 0.0
        return max(low, min(1.0, value))

    return channel(RUDDER_CONTROL_INDEX, -1.0), channel(THROTTLE_CONTROL_INDEX, 0.0)


class HilRunner:
    """Runs a Simulation against a vehicle over MAVLink, in lockstep, paced by speedup."""

    def __init__(
        self,
        sim: Simulation,
        vehicle: mavutil.mavfile,
        truth: mavutil.mavfile | None,
        speedup: float,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        frame_steps: int = DEFAULT_FRAME_STEPS,
    ) -> None:
        if frame_steps < 1:
            raise ValueError(f"frame_steps must be >= 1, got {frame_steps}")
        self._frame_steps = frame_steps
        self._sim = sim
        self._vehicle = vehicle
        self._truth = truth
        self._speedup = speedup
        self._clock = clock
        self._sleep = sleep
        self._pace_origin_s: float | None = None

    def run(self, max_steps: int | None = None) -> None:
        """Step until max_steps (None: forever, until StopRequested), frame by frame."""
        sim = self._sim
        steps = 0
        rudder, throttle = 0.0, 0.0
        while max_steps is None or steps < max_steps:
            messages: list[mavlink.MAVLink_message] = []
            for index in range(self._frame_steps):
                if index:
                    self._step(rudder, throttle)
                    steps += 1
                messages.extend(sensor_messages(sim))
            frame = self._pack(self._vehicle, messages)
            self._vehicle.write(frame)
            rudder, throttle = self._await_controls(time_usec(sim.time_s), frame)
            self._step(rudder, throttle)
            steps += 1
            self._pace()

    def _step(self, rudder: float, throttle: float) -> None:
        self._sim.step(rudder, throttle)
        if self._truth is not None and self._sim.step_index % TRUTH_PERIOD_STEPS == 0:
            self._truth.write(self._pack(self._truth, truth_messages(self._sim)))

    @staticmethod
    def _pack(link: mavutil.mavfile, messages: list[mavlink.MAVLink_message]) -> bytes:
        """The messages as one buffer (one datagram on UDP)."""
        return b"".join(message.pack(link.mav) for message in messages)

    def _await_controls(self, stamp: int, frame: bytes) -> tuple[float, float]:
        vehicle = self._vehicle
        resend_at = self._clock() + RESEND_AFTER_S
        while True:
            try:
                message = vehicle.recv_msg()
            except OSError:
                message = None
                self._sleep(0.01)
            if message is None:
                wait_s = resend_at - self._clock()
                if wait_s <= 0.0:
                    vehicle.write(frame)
                    self._pace_origin_s = None
                    resend_at = self._clock() + RESEND_AFTER_S
                else:
                    vehicle.select(min(wait_s, 0.05))
                continue
            if message.get_type() == "HIL_ACTUATOR_CONTROLS" and message.time_usec == stamp:
                return commands_from_controls(list(message.controls))

    def _pace(self) -> None:
        if self._speedup <= 0.0:
            return
        sim_elapsed_s = self._sim.time_s / self._speedup
        now = self._clock()
        if self._pace_origin_s is None:
            self._pace_origin_s = now - sim_elapsed_s
            return
        delay_s = self._pace_origin_s + sim_elapsed_s - now
        if delay_s > 0.0:
            self._sleep(delay_s)


def open_link(url: str, sysid: int) -> mavutil.mavfile:
    """A pymavlink connection speaking MAVLink 2 (ardupilotmega) as sysid / component 25."""
    link = mavutil.mavlink_connection(
        url, source_system=sysid, source_component=SITL_COMPONENT_ID, dialect="ardupilotmega", robust_parsing=True
    )
    link.mav.robust_parsing = True
    return link
