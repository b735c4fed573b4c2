"""Hardware abstraction: sensors in, actuators out. The SITL backend speaks PX4's HIL messages; the hardware
backend drives the GPS and the IO board on their serial ports."""

from mavboat.hal.base import Backend, SensorEvent

__all__ = ["Backend", "SensorEvent"]
