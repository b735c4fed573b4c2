"""Hardware abstraction: sensors in, actuators out. The SITL backend speaks PX4's HIL messages."""

from mavboat.hal.base import Backend, SensorEvent

__all__ = ["Backend", "SensorEvent"]
