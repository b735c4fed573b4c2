"""The contract between the vehicle loop and whatever stands for the hardware."""

from __future__ import annotations

from typing import Protocol, Union

from mavboat.state import ActuatorCommand, BatteryState, GpsFix, ImuSample, RcInput

SensorEvent = Union[ImuSample, GpsFix, RcInput, BatteryState]


class Backend(Protocol):
    """Sensors in, actuators out. In lockstep SITL every ImuSample is one tick of the loop."""

    def fds(self) -> list[int]:
        """Descriptors the loop waits on for new sensor data."""
        ...

    def poll(self) -> list[SensorEvent]:
        """Every sensor event received since the last poll, oldest first, without blocking."""
        ...

    def write(self, command: ActuatorCommand, armed: bool) -> None:
        """Drive the rudder servo and the ESC (the answer that lets lockstep time advance)."""
        ...

    def close(self) -> None:
        """Release ports and sockets."""
        ...
