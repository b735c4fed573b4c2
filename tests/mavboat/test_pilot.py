"""Which stick input counts: a fresh override channel by channel, else the fresh receiver, else neutral."""

from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.pilot import NEUTRAL, PilotInput
from mavboat.state import RcInput
from mavboat.parameters import declared_params


def _pilot() -> PilotInput:
    return PilotInput(Router([], 1, 1), declared_params())


def _override(pilot: PilotInput, now_s: float, steering_us: int, throttle_us: int) -> None:
    pilot.set_time(now_s)
    pilot._on_rc_override(None, mavlink.MAVLink_rc_channels_override_message(
        1, 1, steering_us, 65535, throttle_us, 65535, 65535, 65535, 65535, 65535))


def test_override_channels_win_while_fresh_and_the_receiver_fills_the_others() -> None:
    pilot = _pilot()
    pilot.update_rc(RcInput(10.0, (1000, 1500, 1750) + (1500,) * 9))
    assert pilot.sticks(10.5) == (-1.0, 0.5, "rc")
    _override(pilot, 10.5, 2000, 65535)  # steering only: throttle stays the receiver's
    assert pilot.sticks(10.6) == (1.0, 0.5, "override")
    assert pilot.channel_us(3, 10.6) == 1750 and pilot.channel_us(1, 10.6) == 2000
    pilot.update_rc(RcInput(13.0, (1500, 1500, 1500) + (1500,) * 9))
    assert pilot.sticks(13.4) == (1.0, 0.0, "override")  # the override is 2.9 s old: still in force...
    assert pilot.sticks(13.6) == (0.0, 0.0, "rc")  # ...and past RC_OVERRIDE_TIME (3 s): the receiver again
    assert pilot.sticks(20.0) is NEUTRAL and pilot.channel_us(1, 20.0) is None  # the receiver silent too
