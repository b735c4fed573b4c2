"""Drive the tuning run over MAVLink: MANUAL, the plan's sticks as RC_CHANNELS_OVERRIDE.

AUTO and GUIDED steer by heading and speed; identifying the hull needs the rudder and the
throttle themselves, which only MANUAL passes through. The ground station's override of
channels 1 (steering) and 3 (throttle) is re-sent on every change and at least once a
second, inside RC_OVERRIDE_TIME (3 s), so a lost link stops the run as a lost pilot would.
The pilot keeps command: a mode change or a disarm stops the script and releases the sticks.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.pilot import PWM_CENTRE_US, PWM_HALF_RANGE_US
from mavboat.tuning.plan import Hold, TuningPlan, command_at, duration_s, schedule

REFRESH_S = 1.0
"""Longest gap between two overrides (RC_OVERRIDE_TIME is 3 s by default)."""
_IGNORE = 65535
_RELEASE = 0


def stick_pwm(rudder: float, throttle: float) -> tuple[int, int]:
    """(channel 1, channel 3) pulses in us: rudder -1..1 about centre, forward throttle 0..1 above it."""
    steering = PWM_CENTRE_US + round(PWM_HALF_RANGE_US * max(-1.0, min(1.0, rudder)))
    forward = PWM_CENTRE_US + round(PWM_HALF_RANGE_US * max(0.0, min(1.0, throttle)))
    return steering, forward


def override_message(target_system: int, steering_us: int, throttle_us: int) -> mavlink.MAVLink_message:
    """RC_CHANNELS_OVERRIDE of channels 1 and 3, the others left to the receiver."""
    channels = [_IGNORE] * 8
    channels[0], channels[2] = steering_us, throttle_us
    return mavlink.MAVLink_rc_channels_override_message(target_system, 1, *channels)


def release_message(target_system: int) -> mavlink.MAVLink_message:
    """RC_CHANNELS_OVERRIDE that hands channels 1 and 3 back to the receiver."""
    channels = [_IGNORE] * 8
    channels[0] = channels[2] = _RELEASE
    return mavlink.MAVLink_rc_channels_override_message(target_system, 1, *channels)


def mode_message(target_system: int, mode: ModeNumber) -> mavlink.MAVLink_message:
    """COMMAND_LONG DO_SET_MODE to a Rover custom mode."""
    return mavlink.MAVLink_command_long_message(
        target_system, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        int(mode), 0, 0, 0, 0, 0)


class TuningDriver:
    """What to send, and when, for the plan ``elapsed_s`` after its start; transport-free."""

    def __init__(self, plan: TuningPlan, target_system: int = 1) -> None:
        self.plan = plan
        self.holds = schedule(plan)
        self.duration_s = duration_s(plan)
        self._target = target_system
        self._sent: tuple[int, int] | None = None
        self._sent_at_s = -REFRESH_S

    def start_messages(self) -> list[mavlink.MAVLink_message]:
        """Sticks neutral, then MANUAL."""
        return [override_message(self._target, *stick_pwm(0.0, 0.0)), mode_message(self._target, ModeNumber.MANUAL)]

    def messages(self, elapsed_s: float) -> list[mavlink.MAVLink_message]:
        """The override due now: on a change of the sticks or REFRESH_S after the last one."""
        hold: Hold | None = command_at(self.holds, elapsed_s)
        pulses = stick_pwm(0.0, 0.0) if hold is None else stick_pwm(hold.rudder, hold.throttle)
        if pulses == self._sent and elapsed_s - self._sent_at_s < REFRESH_S:
            return []
        self._sent, self._sent_at_s = pulses, elapsed_s
        return [override_message(self._target, *pulses)]

    def finished(self, elapsed_s: float) -> bool:
        """True once the whole plan has run."""
        return elapsed_s >= self.duration_s

    def stop_messages(self) -> list[mavlink.MAVLink_message]:
        """Motor stopped, sticks released, HOLD."""
        return [override_message(self._target, *stick_pwm(0.0, 0.0)), release_message(self._target),
                mode_message(self._target, ModeNumber.HOLD)]


class TuningAborted(RuntimeError):
    """The pilot took the boat back (mode change, disarm) or the link went quiet."""


def run_over_mavlink(url: str, plan: TuningPlan, say: Callable[[str], None] = print,
                     arm_timeout_s: float = 120.0) -> float:
    """Fly ``plan`` on the boat at ``url`` (a pymavlink connection string); the seconds it took.

    Waits for the boat's heartbeat, switches it to MANUAL and waits for the pilot to arm it;
    stops (sticks released, HOLD) at the end, on a mode change or disarm, or after 3 s
    without a heartbeat, raising TuningAborted for the last three.
    """
    from mavboat.mavlink import DIALECT, mavutil

    link = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect=DIALECT)
    try:
        target = _vehicle_system(link, 10.0)
        if target is None:
            raise TuningAborted(f"{url}: no heartbeat from a vehicle within 10 s")
        link.target_system = target
        driver = TuningDriver(plan, target)
        for message in driver.start_messages():
            link.mav.send(message)
        say(f"MANUAL: the run takes {driver.duration_s:.0f} s in straight lines; arm the boat to start")
        _wait_armed(link, arm_timeout_s)
        return fly(link, driver, say)
    finally:
        link.close()


def _vehicle_system(link, timeout_s: float) -> int | None:
    """The system id of the first vehicle heard (another ground station's heartbeat is not one)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        heartbeat = link.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        if heartbeat is not None and heartbeat.type != mavlink.MAV_TYPE_GCS:
            return heartbeat.get_srcSystem()
    return None


def _wait_armed(link, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        heartbeat = link.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
        if heartbeat is not None and heartbeat.get_srcSystem() == link.target_system and _armed(heartbeat):
            return
    raise TuningAborted(f"the boat was not armed within {timeout_s:.0f} s")


def _armed(heartbeat) -> bool:
    return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def fly(link, driver: TuningDriver, say: Callable[[str], None]) -> float:
    """Send the plan's sticks in real time on ``link`` until done; stop messages however it ends."""
    start = time.monotonic()
    last_heartbeat = start
    try:
        while not driver.finished(elapsed := time.monotonic() - start):
            for message in driver.messages(elapsed):
                link.mav.send(message)
            heartbeat = link.recv_match(type="HEARTBEAT", blocking=True, timeout=0.05)
            now = time.monotonic()
            if heartbeat is not None and heartbeat.get_srcSystem() == link.target_system:
                last_heartbeat = now
                if heartbeat.custom_mode != ModeNumber.MANUAL or not _armed(heartbeat):
                    raise TuningAborted("the boat left MANUAL or was disarmed: tuning run stopped")
            if now - last_heartbeat > 3.0:
                raise TuningAborted("no heartbeat from the boat for 3 s: tuning run stopped")
        say(f"tuning run done in {time.monotonic() - start:.0f} s; analyse its log with 'mavboat tune LOG'")
        return time.monotonic() - start
    finally:
        for message in driver.stop_messages():
            link.mav.send(message)
