"""A short square mission sailed in the closed loop at every place of the matrix, judged by the truth.

The simulator's truth (its own geodesy) against the mission's points by Vincenty's geodesics:
each corner reached in order, the true boat inside the acceptance radius plus the GPS's own
error at that instant, the true track close to each leg, the boat back home at the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

from mission.geodesy import GeoPoint, bearing_rad, distance_m
from mission.legs import Leg
from mavboat.modes import ModeNumber
from mavboat.closed_loop import ClosedLoop
from tests.places.places import ACCEPTANCE_RADIUS_M, PLACES, UTQIAGVIK, Place

FRAME_STEPS = 5
"""As ``mavboat sitl`` runs by default: 50 ms lockstep frames."""
MISSION_LIMIT_S = 240.0
GPS_SLACK_M = 1.0
"""Beyond the GPS's true slow error: its white noise (0.3 m) and latency (0.15 s at 1.7 m/s)."""
CROSS_TRACK_RMS_M = 2.5
CROSS_TRACK_MAX_M = 5.0
"""The true track against the legs: the boat follows its GPS, whose slow error is ~2 m (at Lake
Vicchio, the seed's home, this square is sailed with 1.6 m RMS, 3.5 m at worst)."""
HOME_M = 8.0
"""Station keeping at home afterwards (LOIT_RADIUS, GPS error)."""


@dataclass
class Voyage:
    """What the truth showed, sampled once a lockstep frame."""

    reached: list[tuple[int, GeoPoint, float]] = field(default_factory=list)
    """(seq, true position, true GPS error in m) at each 'Reached waypoint' announcement."""
    cross_track_m: list[float] = field(default_factory=list)
    closest_m: dict[int, float] = field(default_factory=dict)
    final: GeoPoint | None = None
    mode: ModeNumber | None = None


def _cross_track_m(leg: Leg, position: GeoPoint) -> float:
    """Signed distance from the leg's line, by geodesics: distance from its origin times the
    sine of the angle between the leg and the line to the boat."""
    angle = bearing_rad(leg.origin, position) - bearing_rad(leg.origin, leg.target)
    return distance_m(leg.origin, position) * math.sin(angle)


def sail(place: Place, state_dir) -> Voyage:
    """Sail ``place``'s square from its home in the closed loop until AUTO ends."""
    loop = ClosedLoop(state_dir, scenario=place.scenario(), frame_steps=FRAME_STEPS)
    voyage = Voyage()
    announced = 0

    def observe(each: ClosedLoop) -> None:
        nonlocal announced
        if each.sim.step_index % FRAME_STEPS:
            return
        truth = each.sim.truth()
        here = GeoPoint(truth.lat_deg, truth.lon_deg)
        gps_error_m = math.hypot(*truth.gps_error_ned_m[:2])
        for _, text in each.announced[announced:]:
            if text.startswith("Reached waypoint #"):
                voyage.reached.append((int(text.split("#")[1].split(".")[0]), here, gps_error_m))
        announced = len(each.announced)
        out = each.vehicle.missions.last
        if each.vehicle.state.mode.number == ModeNumber.AUTO and out is not None and out.leg is not None:
            leg = out.leg
            voyage.closest_m[leg.seq] = min(voyage.closest_m.get(leg.seq, math.inf), distance_m(here, leg.target))
            if distance_m(leg.origin, here) > 0.5:
                voyage.cross_track_m.append(_cross_track_m(leg, here))

    try:
        loop.vehicle.mission_service.replace(place.mission())
        loop.wait_ready()
        loop.arm()
        assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
        loop.observers.append(observe)
        loop.run(MISSION_LIMIT_S, until=lambda each: each.vehicle.state.mode.number != ModeNumber.AUTO)
        loop.run(5.0)
        truth = loop.sim.truth()
        voyage.final = GeoPoint(truth.lat_deg, truth.lon_deg)
        voyage.mode = loop.vehicle.state.mode.number
    finally:
        loop.close()
    return voyage


@pytest.mark.parametrize("place", PLACES, ids=[place.name for place in PLACES])
def test_the_square_is_sailed_in_order_through_every_corner_and_home(place: Place, tmp_path):
    voyage = sail(place, tmp_path)
    corners = place.square()
    assert [seq for seq, _, _ in voyage.reached] == [1, 2, 3, 4], voyage.reached  # 4: the return home
    for (seq, where, gps_error_m), corner in zip(voyage.reached, corners):
        assert distance_m(where, corner) < ACCEPTANCE_RADIUS_M + gps_error_m + GPS_SLACK_M, (seq, where)
        assert voyage.closest_m[seq] < ACCEPTANCE_RADIUS_M + gps_error_m + GPS_SLACK_M
    rms = math.sqrt(sum(x * x for x in voyage.cross_track_m) / len(voyage.cross_track_m))
    assert rms < CROSS_TRACK_RMS_M, rms
    assert max(map(abs, voyage.cross_track_m)) < CROSS_TRACK_MAX_M
    assert voyage.mode == ModeNumber.LOITER
    assert distance_m(voyage.final, place.home) < HOME_M
