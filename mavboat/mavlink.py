"""The one place that picks the MAVLink dialect: ArduPilot's, in MAVLink 2 framing."""

from __future__ import annotations

import mavboat  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = ["mavlink", "mavutil", "DIALECT"]

DIALECT = "ardupilotmega"
