"""The geofence in force, asked by the modes, the failsafes and the pre-arm checks.

``mavboat.fence`` is the geometry; this holds the FENCE list accepted last (rebuilt on every
upload) with FENCE_ENABLE and FENCE_RADIUS about the current home.
"""

from __future__ import annotations

from mission.geodesy import GeoPoint
from mission.items import Mission
from mavboat.fence import Geofence
from mavboat.params import ParamRegistry
from mavboat.vehicle_state import VehicleState


class FenceCheck:
    """How far outside the fence a point is, and whether an enabled fence excludes it."""

    def __init__(self, params: ParamRegistry, state: VehicleState, fence: Mission) -> None:
        self._params = params
        self._state = state
        self.geofence = Geofence(fence)

    def load(self, fence: Mission) -> None:
        """Take a newly accepted FENCE list."""
        self.geofence = Geofence(fence)

    def breach_m(self, point: GeoPoint) -> float:
        """How far outside the fence (and FENCE_RADIUS about home) ``point`` is; <= 0 inside."""
        return self.geofence.breach_m(point, self._state.home_point, float(self._params["FENCE_RADIUS"]))

    def excludes(self, point: GeoPoint) -> bool:
        """True when an enabled fence excludes ``point`` (targets get no margin)."""
        return bool(self._params["FENCE_ENABLE"]) and self.breach_m(point) > 0.0
