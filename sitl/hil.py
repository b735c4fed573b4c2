"""The simulator side of PX4's HIL MAVLink interface, in lockstep.

Per physics step k (time_usec = round(time_s x 1e6), strictly increasing from 0):
HIL_GPS when a fix is due (10 Hz), HIL_RC_INPUTS_RAW (50 Hz, when the receiver is present),
BATTERY_STATUS (10 Hz), then HIL_SENSOR last. Steps go in lockstep frames of
``frame_steps`` steps (5 by default: 50 ms; see DEFAULT_FRAME_STEPS): the frame's
messages travel in one datagram, and the simulator then waits for the
HIL_ACTUATOR_CONTROLS whose time_usec equals the frame's last HIL_SENSOR, ignoring
everything else. Time does not advance without it; the command is held for the next
``frame_steps`` steps (zero-order hold, as a servo frame holds it); the frame is sent again
after each 0.5 s of silence, so the vehicle may start before or after the simulator. controls[2] is the
rudder (-1..1, + turns to starboard), controls[3] the throttle (0..1). Every fourth step
(25 Hz) yields HIL_STATE_QUATERNION and SIM_STATE for the optional truth endpoint; a frame's
truth goes in one datagram just before the frame's own datagram, so a truth sample is at
most one frame late. With a ``SimulatorLog`` every HIL frame sent, every answer taken and
every truth sample is also logged, stamped with its step's simulation time (sitl.tlog).

The vehicle link is a bare UDP socket (sitl.udp_link: udpout or udpin URLs) and the
truth link any pymavlink connection. Frames are written by sitl.mavlink_wire, byte for
byte as pymavlink packs them, each link numbering its frames 0..255 as MAVLink.send does
(a re-sent frame repeats its numbers).

Pacing (speedup X > 0) holds sim time / X against wall time from one origin, so it does
not drift; the origin is set at the first answered step and again after the vehicle has
stalled (a re-send), so that a pause is not followed by a burst.
"""

import math
import os
import time
from collections.abc import Callable, Sequence
from typing import Protocol

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402  (MAVLINK20 must be set first)
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

from sitl import hil_messages  # noqa: E402
from sitl.mavlink_wire import Fields, MessageClass, Mavlink2Writer, frames_in, padded_payload  # noqa: E402
from sitl.simulation import GPS_PERIOD_STEPS, Simulation  # noqa: E402
from sitl.tlog import LINK_HIL, LINK_TRUTH, LINK_VEHICLE, SimulatorLog  # noqa: E402

SITL_COMPONENT_ID = mavlink.MAV_COMP_ID_USER1
"""The simulator's MAVLink component id (25)."""
RESEND_AFTER_S = 0.5
"""Wall time without the matching HIL_ACTUATOR_CONTROLS before the step is sent again."""
RC_PERIOD_STEPS = 2
"""HIL_RC_INPUTS_RAW every 2 steps (50 Hz)."""
BATTERY_PERIOD_STEPS = GPS_PERIOD_STEPS
"""BATTERY_STATUS every 10 steps (10 Hz)."""
DEFAULT_FRAME_STEPS = 5
"""Physics steps per lockstep frame: 5 x 10 ms. Each frame costs both processes a switch and a
cache refill, so 50 ms frames run the closed loop ~1.3x faster than 20 ms ones and halve the
vehicle's wake-ups at real time; the Lake Vicchio mission sails the same at 10, 20 and 50 ms
(benchmarks/mission.py --frame-steps), the boat's yaw lag (Nomoto T 0.28 s) being far longer
than the extra 30 ms the held command adds. The vehicle still runs its 50 Hz control loop on
every IMU sample; the simulator applies the last command of each frame."""
TRUTH_PERIOD_STEPS = 4
"""HIL_STATE_QUATERNION and SIM_STATE every 4 steps (25 Hz; the brief asks for 20 Hz or more)."""
RUDDER_CONTROL_INDEX = 2
THROTTLE_CONTROL_INDEX = 3

Payload = tuple[MessageClass, Fields]
"""One message to send: its pymavlink class and its payload fields (wire order, flat)."""
_ACTUATOR_CONTROLS = mavlink.MAVLink_hil_actuator_controls_message
_ACTUATOR_CONTROLS_CRC_EXTRAS = {_ACTUATOR_CONTROLS.id: _ACTUATOR_CONTROLS.crc_extra}
# HIL_ACTUATOR_CONTROLS in wire order: time_usec, flags, controls[16], mode.
_ACTUATOR_TIME_USEC = 0
_ACTUATOR_CONTROLS_FIELDS = slice(2, 18)


class StopRequested(Exception):
    """Raised (from a signal handler) to end the loop cleanly."""


class VehicleLink(Protocol):
    """Whole datagrams to and from the vehicle (sitl.udp_link.UdpLink on a real run)."""

    def send(self, datagram: bytes) -> None:
        """Send one datagram (dropped if it cannot go)."""

    def receive(self) -> bytes | None:
        """The next waiting datagram, or None."""

    def wait(self, timeout_s: float) -> None:
        """Block until a datagram waits or timeout_s has passed."""


class TruthLink(Protocol):
    """Where ground truth goes: any pymavlink connection (its write takes raw bytes)."""

    def write(self, buf: bytes) -> object:
        """Send raw bytes."""


def time_usec(time_s: float) -> int:
    """Simulation time in whole microseconds, the HIL messages' time_usec."""
    return round(time_s * 1e6)


def sensor_payloads(sim: Simulation) -> list[Payload]:
    """The messages for the vehicle at the current step, in sending order (HIL_SENSOR last)."""
    stamp = time_usec(sim.time_s)
    step = sim.step_index
    payloads: list[Payload] = []
    gps = sim.gps()
    if gps is not None:
        payloads.append((mavlink.MAVLink_hil_gps_message, hil_messages.hil_gps_fields(gps, stamp)))
    if step % RC_PERIOD_STEPS == 0:
        rc = sim.rc()
        if rc is not None:
            rc_fields = hil_messages.hil_rc_inputs_raw_fields(rc, stamp)
            payloads.append((mavlink.MAVLink_hil_rc_inputs_raw_message, rc_fields))
    if step % BATTERY_PERIOD_STEPS == 0:
        payloads.append((mavlink.MAVLink_battery_status_message, hil_messages.battery_status_fields(sim.battery())))
    payloads.append((mavlink.MAVLink_hil_sensor_message, hil_messages.hil_sensor_fields(sim.imu(), stamp)))
    return payloads


def truth_payloads(sim: Simulation) -> list[Payload]:
    """HIL_STATE_QUATERNION and SIM_STATE of the current true state."""
    truth = sim.truth()
    state_fields = hil_messages.hil_state_quaternion_fields(truth, time_usec(truth.time_s))
    return [
        (mavlink.MAVLink_hil_state_quaternion_message, state_fields),
        (mavlink.MAVLink_sim_state_message, hil_messages.sim_state_fields(truth)),
    ]


def sensor_messages(sim: Simulation) -> list[mavlink.MAVLink_message]:
    """sensor_payloads as pymavlink messages, for driving a vehicle in-process."""
    return [hil_messages.message_from_fields(message_class, fields) for message_class, fields in sensor_payloads(sim)]


def truth_messages(sim: Simulation) -> list[mavlink.MAVLink_message]:
    """truth_payloads as pymavlink messages."""
    return [hil_messages.message_from_fields(message_class, fields) for message_class, fields in truth_payloads(sim)]


def commands_from_controls(controls: Sequence[float]) -> tuple[float, float]:
    """(rudder -1..1, throttle 0..1) from HIL_ACTUATOR_CONTROLS.controls; NaN or missing -> 0."""
    return (
        _channel(controls, RUDDER_CONTROL_INDEX, -1.0),
        _channel(controls, THROTTLE_CONTROL_INDEX, 0.0),
    )


def _channel(controls: Sequence[float], index: int, low: float) -> float:
    """controls[index] clamped to low..1; 0 when missing or not finite."""
    if index >= len(controls):
        return 0.0
    value = controls[index]
    if not math.isfinite(value):
        return 0.0
    return low if value <= low else 1.0 if value > 1.0 else value


def matching_reply(datagram: bytes, stamp: int) -> tuple[tuple[float, ...], bytes] | None:
    """(controls, frame) of the first intact HIL_ACTUATOR_CONTROLS in datagram with time_usec == stamp, or None."""
    for _, payload, frame in frames_in(datagram, _ACTUATOR_CONTROLS_CRC_EXTRAS):
        fields = _ACTUATOR_CONTROLS.unpacker.unpack(padded_payload(_ACTUATOR_CONTROLS, payload))
        if fields[_ACTUATOR_TIME_USEC] == stamp:
            return fields[_ACTUATOR_CONTROLS_FIELDS], frame
    return None


class HilRunner:
    """Runs a Simulation against a vehicle over MAVLink, in lockstep, paced by speedup.

    system_id is the MAVLink system id the simulator's frames carry (component 25); ``log``,
    when given, records the run (see the module notes).
    """

    def __init__(
        self,
        sim: Simulation,
        vehicle: VehicleLink,
        truth: TruthLink | None,
        speedup: float,
        system_id: int,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
        frame_steps: int = DEFAULT_FRAME_STEPS,
        log: SimulatorLog | None = None,
    ) -> None:
        if frame_steps < 1:
            raise ValueError(f"frame_steps must be >= 1, got {frame_steps}")
        self._frame_steps = frame_steps
        self._sim = sim
        self._vehicle = vehicle
        self._vehicle_writer = Mavlink2Writer(system_id, SITL_COMPONENT_ID)
        self._truth = truth
        self._truth_writer = Mavlink2Writer(system_id, SITL_COMPONENT_ID)
        self._pending_truth: list[bytes] = []
        self._log = log
        self._speedup = speedup
        self._clock = clock
        self._sleep = sleep
        self._pace_origin_s: float | None = None

    def run(self, max_steps: int | None = None) -> None:
        """Step until max_steps (None: forever, until StopRequested), frame by frame."""
        sim = self._sim
        frame = self._vehicle_writer.frame
        log = self._log
        steps = 0
        rudder, throttle = 0.0, 0.0
        while max_steps is None or steps < max_steps:
            frames: list[bytes] = []
            for index in range(self._frame_steps):
                if index:
                    self._step(rudder, throttle)
                    steps += 1
                step_frames = [frame(message_class, fields) for message_class, fields in sensor_payloads(sim)]
                if log is not None:
                    log.record(sim.time_s, LINK_HIL, step_frames)
                frames += step_frames
            datagram = b"".join(frames)
            self._send_truth()
            self._vehicle.send(datagram)
            rudder, throttle = self._await_controls(time_usec(sim.time_s), datagram)
            self._step(rudder, throttle)
            steps += 1
            self._pace()
        self._send_truth()

    def _step(self, rudder: float, throttle: float) -> None:
        sim = self._sim
        sim.step(rudder, throttle)
        if sim.step_index % TRUTH_PERIOD_STEPS or (self._truth is None and self._log is None):
            return
        writer = self._truth_writer
        frames = [writer.frame(message_class, fields) for message_class, fields in truth_payloads(sim)]
        if self._log is not None:
            self._log.record(sim.time_s, LINK_TRUTH, frames)
        if self._truth is not None:
            self._pending_truth += frames

    def _send_truth(self) -> None:
        if self._pending_truth:
            self._truth.write(b"".join(self._pending_truth))
            self._pending_truth.clear()

    def _await_controls(self, stamp: int, datagram: bytes) -> tuple[float, float]:
        vehicle = self._vehicle
        resend_at = self._clock() + RESEND_AFTER_S
        while True:
            wait_s = resend_at - self._clock()
            if wait_s <= 0.0:
                vehicle.send(datagram)
                self._pace_origin_s = None
                resend_at = self._clock() + RESEND_AFTER_S
                continue
            vehicle.wait(wait_s)
            while (received := vehicle.receive()) is not None:
                reply = matching_reply(received, stamp)
                if reply is not None:
                    controls, frame = reply
                    if self._log is not None:
                        self._log.record(stamp * 1e-6, LINK_VEHICLE, (frame,))
                    return commands_from_controls(controls)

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
    """The truth link: a pymavlink connection (any pymavlink URL), MAVLink 2 as sysid / component 25."""
    link = mavutil.mavlink_connection(
        url, source_system=sysid, source_component=SITL_COMPONENT_ID, dialect="ardupilotmega", robust_parsing=True
    )
    link.mav.robust_parsing = True
    return link
