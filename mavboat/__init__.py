"""mavboat: a MAVLink autopilot for small autonomous sport-fishing boats.

MAVLink 2 is selected here, before anything imports pymavlink, so that every
module of the vehicle speaks version 2 framing.
"""

import os

os.environ.setdefault("MAVLINK20", "1")

__version__ = "0.1.0"
