"""The seed thesis' navigator, kept faithfully as the measured baseline (NAV_TYPE = 1).

As the thesis computes it: the desired heading is the bearing from the boat to the target
taken from the raw latitude/longitude differences, atan2(dlon, dlat), with longitude not
scaled by cos(latitude); arrival is a box, |dlat| and |dlon| both within a radius in
degrees (0.00002 deg by default, about 2.2 m x 1.6 m at 44 N). There is no leg: the boat
aims at the point. These are the faults the default navigator does not have.
"""

from __future__ import annotations

import math

from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.navigation.base import Guidance
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.state import NavState

PARAMS = (
    ParamSpec("SEED_WP_BOX", ParamType.REAL32, 0.00002, 0.000001, 0.001, "deg",
              "Seed navigator: half-size of the arrival box in degrees of lat and lon"),
)


def longitude_difference_deg(boat: GeoPoint, target: GeoPoint) -> float:
    """Target minus boat longitude the short way round, in (-180, 180] degrees.

    The thesis subtracted raw longitudes, which sails round the world at the 180th meridian:
    an accident of its place, not its algorithm.
    """
    return math.remainder(target.lon_deg - boat.lon_deg, 360.0)


def seed_bearing_rad(boat: GeoPoint, target: GeoPoint) -> float:
    """The seed's bearing: atan2 of raw degree differences (no cos(latitude) on longitude)."""
    return math.atan2(longitude_difference_deg(boat, target), target.lat_deg - boat.lat_deg)


def seed_box_reached(boat: GeoPoint, target: GeoPoint, box_deg: float) -> bool:
    """The seed's arrival: both degree differences within the box."""
    return abs(target.lat_deg - boat.lat_deg) <= box_deg and abs(longitude_difference_deg(boat, target)) <= box_deg


class SeedNavigator:
    """Bearing-to-point guidance with the seed's box arrival; speed as the leg asks."""

    def __init__(self, params: ParamRegistry) -> None:
        self._params = params

    def reset(self) -> None:
        """Nothing to forget: the seed's navigator has no memory."""

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        return seed_box_reached(position, leg.target, float(self._params["SEED_WP_BOX"]))

    def guide(self, leg: Leg, nav: NavState, dt_s: float) -> Guidance:
        boat = GeoPoint(nav.lat_deg, nav.lon_deg)
        bearing = seed_bearing_rad(boat, leg.target)
        # distance for the logs only, in metres on a sphere (the seed itself had none)
        north = math.radians(leg.target.lat_deg - boat.lat_deg) * 6_371_000.0
        east = math.radians(longitude_difference_deg(boat, leg.target)) * 6_371_000.0 * math.cos(math.radians(boat.lat_deg))
        return Guidance(bearing, leg.speed_m_s, math.hypot(north, east), math.nan, bearing)
