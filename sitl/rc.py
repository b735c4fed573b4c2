"""RC receiver: 12 channels in microseconds, scripted by the scenario.

Channel 1 is steering (1500 = centre) and channel 3 throttle read as a centre-stick throttle
(1500 = stopped, 2000 = full forward), as ArduPilot Rover reads them; every channel starts at
1500. Events set channels from their time on; the receiver can be absent or lose the link.
"""

from dataclasses import dataclass

CHANNEL_COUNT = 12
"""Channels carried by HIL_RC_INPUTS_RAW."""
CENTRE_US = 1500
RSSI_GOOD = 254
"""HIL_RC_INPUTS_RAW rssi: 0-254 (255 means unknown)."""


@dataclass(frozen=True)
class RcEvent:
    """From at_s on, the listed (channel number 1..12, pulse us) pairs hold."""

    at_s: float
    channels: tuple[tuple[int, int], ...]


@dataclass(frozen=True)
class RcParams:
    """Presence, link loss and scripted stick moves."""

    present: bool = True
    lost_after_s: float | None = None
    events: tuple[RcEvent, ...] = ()


@dataclass(frozen=True, slots=True)
class RcReading:
    """Pulse widths of channels 1..12 (us) and signal strength."""

    channels_us: tuple[int, ...]
    rssi: int


class RcReceiver:
    """Applies the scripted events as simulation time passes."""

    def __init__(self, params: RcParams) -> None:
        self._params = params
        self._pending = sorted(params.events, key=lambda event: event.at_s)
        self._channels = [CENTRE_US] * CHANNEL_COUNT
        self._reading = RcReading(tuple(self._channels), RSSI_GOOD)

    def reading(self, time_s: float) -> RcReading | None:
        """The receiver output at time_s; None when absent or after the link is lost."""
        params = self._params
        if not params.present or (params.lost_after_s is not None and time_s >= params.lost_after_s):
            return None
        if self._pending and self._pending[0].at_s <= time_s:
            while self._pending and self._pending[0].at_s <= time_s:
                for channel, pulse_us in self._pending.pop(0).channels:
                    self._channels[channel - 1] = pulse_us
            self._reading = RcReading(tuple(self._channels), RSSI_GOOD)
        return self._reading
