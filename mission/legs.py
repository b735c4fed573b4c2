"""A leg of the route, and the question the sequencer asks of the navigator: "arrived?".

As ArduPilot's AP_Mission asks its mode whether a NAV command is done, the sequencer asks a
``ReachedCheck`` whether the boat has reached the target of the current leg. The default
geometry is ArduPilot Rover's (``AR_WPNav``): within the acceptance radius, or past the
finish line through the target perpendicular to the leg, so that a boat pushed off the leg
by a current does not circle the waypoint. The seed's box test can be plugged in instead.
"""

import math
from dataclasses import dataclass
from typing import Protocol

from mission.geodesy import GeoPoint, LocalFrame


@dataclass(frozen=True, kw_only=True)
class Leg:
    """The current leg: from ``origin`` to the target of NAV item ``seq``.

    Attributes
    ----------
    seq : int
        The NAV item being run.
    command : int
        Its MAV_CMD (NAV_WAYPOINT, NAV_LOITER_TIME, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH).
    origin : GeoPoint
        Where the leg starts: the previous target when the previous NAV item was reached in
        sequence, otherwise the boat's position when the leg began.
    target : GeoPoint
        The point to reach (home for NAV_RETURN_TO_LAUNCH).
    acceptance_radius_m : float
        Arrival radius in metres (NAV_WAYPOINT param2 when > 0, else WP_RADIUS).
    hold_time_s : float
        How long to stay after arrival, in seconds; ``math.inf`` for NAV_LOITER_UNLIM.
    speed_m_s : float
        Desired speed over ground in m/s (the last DO_CHANGE_SPEED, else the default).
    """

    seq: int
    command: int
    origin: GeoPoint
    target: GeoPoint
    acceptance_radius_m: float
    hold_time_s: float
    speed_m_s: float


class ReachedCheck(Protocol):
    """What the navigator answers for the sequencer: has the boat reached ``leg.target``?"""

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        """True when the boat at ``position`` counts as arrived at the end of ``leg``."""
        ...


def reached_radius_or_line(leg: Leg, position: GeoPoint) -> bool:
    """True within ``leg.acceptance_radius_m`` of the target, or past the finish line.

    The finish line passes through the target perpendicular to origin -> target; the boat is
    past it when (position - target) . (target - origin) >= 0, computed in a local
    north/east plane at the target. A zero-length leg has no line, only the radius.
    """
    frame = LocalFrame(leg.target.lat_deg, leg.target.lon_deg)
    boat_north_m, boat_east_m = frame.to_ne(position.lat_deg, position.lon_deg)
    if math.hypot(boat_north_m, boat_east_m) <= leg.acceptance_radius_m:
        return True
    origin_north_m, origin_east_m = frame.to_ne(leg.origin.lat_deg, leg.origin.lon_deg)
    if origin_north_m == 0.0 and origin_east_m == 0.0:
        return False
    # Leg direction is target - origin = -origin in this frame.
    return -(boat_north_m * origin_north_m + boat_east_m * origin_east_m) >= 0.0


class RadiusOrLineCheck:
    """The default ``ReachedCheck``: ``reached_radius_or_line``."""

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        """True within the acceptance radius of the target or past the finish line."""
        return reached_radius_or_line(leg, position)
