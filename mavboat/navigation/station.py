"""Station keeping, as ArduPilot Rover's LOITER does it for boats.

Inside LOIT_RADIUS of the target the boat drifts (motor off, rudder centred); once beyond
it, it turns towards the target and drives back at (distance - LOIT_RADIUS / 2) *
LOIT_SPEED_GAIN, at most WP_SPEED, slowed by up to half for a large heading error, until it
is within half the radius (hysteresis against GPS noise at the edge). Used by LOITER, by RTL and GUIDED at their target, and by AUTO during a hold.
"""

from __future__ import annotations

import math

from mission.geodesy import LocalFrame, wrap_pi
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState, Setpoint

PARAMS = (
    ParamSpec("LOIT_RADIUS", ParamType.REAL32, 2.0, 0.5, 50.0, "m", "Station keeping: drift freely within this distance"),
    ParamSpec("LOIT_SPEED_GAIN", ParamType.REAL32, 0.5, 0.0, 5.0, "1/s", "Station keeping: return speed per metre outside the radius"),
)

DRIFT = Setpoint(rudder=0.0, throttle=0.0)
RESUME_DRIFT_SHARE = 0.5


class StationKeeper:
    """Keeps the boat near a point, with hysteresis so GPS noise at the radius does not toggle it.

    It starts driving back once the boat is beyond LOIT_RADIUS and stops (drifts) once it is
    within half of it; in between it keeps doing what it was doing.
    """

    def __init__(self) -> None:
        self.returning = False

    def reset(self) -> None:
        """Forget whether it was returning (a new target)."""
        self.returning = False

    def setpoint(self, target_lat_deg: float, target_lon_deg: float, nav: NavState, params: ParamRegistry) -> Setpoint:
        """Set point that keeps the boat within LOIT_RADIUS of the target."""
        frame = LocalFrame(nav.lat_deg, nav.lon_deg)
        north_m, east_m = frame.to_ne(target_lat_deg, target_lon_deg)
        distance = math.hypot(north_m, east_m)
        radius = float(params["LOIT_RADIUS"])
        if distance > radius:
            self.returning = True
        elif distance <= RESUME_DRIFT_SHARE * radius:
            self.returning = False
        if not self.returning:
            return DRIFT
        bearing = math.atan2(east_m, north_m)
        speed = max(distance - RESUME_DRIFT_SHARE * radius, 0.0) * float(params["LOIT_SPEED_GAIN"])
        speed = min(speed, float(params["WP_SPEED"]))
        heading_error = abs(wrap_pi(bearing - nav.yaw_rad))
        speed *= 1.0 - 0.5 * min(heading_error, math.pi / 2) / (math.pi / 2)
        return Setpoint(heading_rad=bearing, speed_m_s=speed)
