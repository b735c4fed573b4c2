"""The pilot's sticks: the RC receiver, or the ground station's MANUAL_CONTROL / RC override.

Read as ArduPilot Rover reads them: steering on channel 1 (MANUAL_CONTROL.y), throttle on
channel 3 (MANUAL_CONTROL.z), 1500 us centre, a centre-stick throttle whose lower half is
reverse. The boat's ESC is forward-only, so the lower half means stopped. A ground-station
override wins while it is fresh (RC_OVERRIDE_TIME, 3 s as in ArduPilot).
"""

from __future__ import annotations

from typing import NamedTuple

from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.params import ParamSpec, ParamType
from mavboat.state import RcInput

PARAMS = (
    ParamSpec("RC_OVERRIDE_TIME", ParamType.REAL32, 3.0, 0.5, 30.0, "s",
              "How long a ground-station stick input or RC override stays in force"),
    ParamSpec("RC_TIMEOUT", ParamType.REAL32, 1.0, 0.1, 10.0, "s",
              "RC receiver silence after which its sticks are ignored"),
)

STEERING_CHANNEL = 1
THROTTLE_CHANNEL = 3
PWM_CENTRE_US = 1500
PWM_HALF_RANGE_US = 500
_OVERRIDE_IGNORE = 65535
_OVERRIDE_RELEASE = 0


class Sticks(NamedTuple):
    """Normalised pilot demand: steering -1..1 (+ starboard), throttle 0..1, and where it came from."""

    steering: float
    throttle: float
    source: str


NEUTRAL = Sticks(0.0, 0.0, "none")


def pwm_to_unit(pwm_us: float) -> float:
    """A servo pulse as -1..1 around 1500 us."""
    return max(-1.0, min(1.0, (pwm_us - PWM_CENTRE_US) / PWM_HALF_RANGE_US))


def _channel(channel: int, override: dict[int, int] | None, rc_channels_us: tuple[int, ...]) -> int | None:
    """Channel ``channel`` from the fresh override (None: none), else from the fresh receiver channels."""
    if override is not None and channel in override:
        return override[channel]
    if channel <= len(rc_channels_us):
        return rc_channels_us[channel - 1]
    return None


class PilotInput:
    """Holds the latest sticks from each source and says which one counts now."""

    def __init__(self, router: Router, params) -> None:
        self._router = router
        self._params = params
        self._rc: RcInput | None = None
        self._override: dict[int, int] = {}
        self._override_time_s: float | None = None
        self._manual: tuple[float, float] | None = None
        self._manual_time_s: float | None = None
        self._now_s = 0.0
        router.subscribe("MANUAL_CONTROL", self._on_manual_control)
        router.subscribe("RC_CHANNELS_OVERRIDE", self._on_rc_override)

    def set_time(self, now_s: float) -> None:
        """Timestamp for messages that arrive before the next tick."""
        self._now_s = now_s

    def update_rc(self, rc: RcInput | None) -> None:
        """The receiver's latest frame (None when the receiver says nothing)."""
        if rc is not None:
            self._rc = rc

    @property
    def rc(self) -> RcInput | None:
        """The last receiver frame, however old."""
        return self._rc

    def rc_fresh(self, now_s: float) -> bool:
        """True while the receiver is talking."""
        return self._rc is not None and now_s - self._rc.time_s <= self._params["RC_TIMEOUT"]

    def clear_overrides(self) -> None:
        """Forget ground-station sticks (failsafes do this, as ArduPilot does)."""
        self._override.clear()
        self._manual = None

    def channel_us(self, channel: int, now_s: float) -> int | None:
        """Channel value after overrides, or None when neither source has it fresh."""
        override = self._override if self._override_fresh(now_s) else None
        return _channel(channel, override, self._rc.channels_us if self.rc_fresh(now_s) else ())

    def sticks(self, now_s: float) -> Sticks:
        """The demand that counts now: fresh MANUAL_CONTROL, else overrides, else RC, else neutral."""
        timeout = self._params["RC_OVERRIDE_TIME"]
        if self._manual is not None and self._manual_time_s is not None and now_s - self._manual_time_s <= timeout:
            steering, throttle = self._manual
            return Sticks(steering, throttle, "gcs")
        override = self._override if self._override_fresh(now_s) else None
        rc = self._rc.channels_us if self.rc_fresh(now_s) else ()
        steering_us = _channel(STEERING_CHANNEL, override, rc)
        throttle_us = _channel(THROTTLE_CHANNEL, override, rc)
        if steering_us is None and throttle_us is None:
            return NEUTRAL
        source = "override" if override is not None else "rc"
        steering = pwm_to_unit(steering_us) if steering_us else 0.0
        throttle = max(0.0, pwm_to_unit(throttle_us)) if throttle_us else 0.0
        return Sticks(steering, throttle, source)

    def _override_fresh(self, now_s: float) -> bool:
        return (
            bool(self._override)
            and self._override_time_s is not None
            and now_s - self._override_time_s <= self._params["RC_OVERRIDE_TIME"]
        )

    def _on_manual_control(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if msg.target not in (0, self._router.sysid):
            return
        steering = max(-1.0, min(1.0, msg.y / 1000.0))
        throttle = max(0.0, min(1.0, msg.z / 1000.0))
        self._manual = (steering, throttle)
        self._manual_time_s = self._now_s

    def _on_rc_override(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        for channel in range(1, 9):
            value = getattr(msg, f"chan{channel}_raw")
            if value == _OVERRIDE_IGNORE:
                continue
            if value == _OVERRIDE_RELEASE:
                self._override.pop(channel, None)
            else:
                self._override[channel] = value
        self._override_time_s = self._now_s
