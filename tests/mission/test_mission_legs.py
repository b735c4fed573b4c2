"""The default arrival test: within the acceptance radius, or past the finish line."""

import pytest

from mission import commands as cmd
from mission.geodesy import GeoPoint, LocalFrame
from mission.legs import Leg, RadiusOrLineCheck, reached_radius_or_line

TARGET = GeoPoint(43.936275, 11.465941)
FRAME = LocalFrame(TARGET.lat_deg, TARGET.lon_deg)


def at(north_m: float, east_m: float) -> GeoPoint:
    """A point ``north_m``, ``east_m`` from the target."""
    return FRAME.to_latlon(north_m, east_m)


def leg_from(origin: GeoPoint, radius_m: float = 2.0) -> Leg:
    return Leg(
        seq=2,
        command=cmd.NAV_WAYPOINT,
        origin=origin,
        target=TARGET,
        acceptance_radius_m=radius_m,
        hold_time_s=0.0,
        speed_m_s=1.5,
    )


# A leg heading due east, from 30 m west of the target.
EASTBOUND = leg_from(at(0.0, -30.0))


@pytest.mark.parametrize(
    ("north_m", "east_m", "expected"),
    [
        (0.0, -30.0, False),  # at the origin
        (0.0, -2.1, False),  # just outside the radius, before the line
        (0.0, -1.9, True),  # inside the radius
        (1.4, -1.4, True),  # inside the radius (1.98 m), off the leg
        (5.0, -0.01, False),  # off to the side, not yet at the line
        (5.0, 0.0, True),  # on the finish line, 5 m off the leg
        (-12.0, 0.5, True),  # past the line, far off the leg
        (0.0, 40.0, True),  # overshot by 40 m
    ],
)
def test_radius_or_finish_line(north_m: float, east_m: float, expected: bool) -> None:
    assert reached_radius_or_line(EASTBOUND, at(north_m, east_m)) is expected


def test_the_finish_line_is_perpendicular_to_a_diagonal_leg() -> None:
    # Leg heading north-east; the line runs north-west/south-east through the target, and
    # these points lie 14 m along it, just either side.
    leg = leg_from(at(-20.0, -20.0))
    assert reached_radius_or_line(leg, at(-10.0, 10.05)) is True
    assert reached_radius_or_line(leg, at(-10.0, 9.95)) is False
    assert reached_radius_or_line(leg, at(10.05, -10.0)) is True
    assert reached_radius_or_line(leg, at(9.95, -10.0)) is False


def test_a_zero_length_leg_has_only_the_radius() -> None:
    leg = leg_from(TARGET, radius_m=3.0)
    assert reached_radius_or_line(leg, at(2.9, 0.0)) is True
    assert reached_radius_or_line(leg, at(3.1, 0.0)) is False
    assert reached_radius_or_line(leg, at(-30.0, 10.0)) is False


def test_the_default_check_object_applies_the_same_geometry() -> None:
    check = RadiusOrLineCheck()
    assert check.reached(EASTBOUND, at(0.0, -1.0)) is True
    assert check.reached(EASTBOUND, at(0.0, -10.0)) is False
