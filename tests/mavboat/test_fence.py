"""The geofence: how far outside the fence a point is, against distances worked by hand.

``Geofence.breach_m`` is the signed distance to the fence: negative inside (how far from the
nearest edge), positive outside (how far beyond it). A point must be inside every inclusion
zone (polygon or circle), in no exclusion zone, and within FENCE_RADIUS of home when that is
set; the breach is the worst of those distances. Zones are laid out in metres around a
centre with a local north/east frame, then stored as mission items in degrees x 1e7 (about
1 cm of rounding), hence the 2 cm tolerance.
"""

import math

import pytest

from mission.geodesy import GeoPoint, LocalFrame
from mission.items import Mission, MissionItem, MissionType
from mavboat.fence import Geofence
from mavboat.mavlink import mavlink

CENTRE = GeoPoint(43.936445, 11.465400)  # the seed's Home on Lake Vicchio
TOLERANCE_M = 0.02

INCLUSION_POLYGON = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
EXCLUSION_POLYGON = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
INCLUSION_CIRCLE = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
EXCLUSION_CIRCLE = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION


def at(north_m: float, east_m: float, centre: GeoPoint = CENTRE) -> GeoPoint:
    return LocalFrame(centre.lat_deg, centre.lon_deg).to_latlon(north_m, east_m)


def item(command: int, point: GeoPoint, param1: float) -> MissionItem:
    return MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=command, param1=param1,
                       x=round(point.lat_deg * 1e7), y=round(point.lon_deg * 1e7), mission_type=MissionType.FENCE)


def polygon(command: int, corners_ne, centre: GeoPoint = CENTRE) -> list[MissionItem]:
    return [item(command, at(n, e, centre), len(corners_ne)) for n, e in corners_ne]


def circle(command: int, radius_m: float, north_m: float = 0.0, east_m: float = 0.0,
           centre: GeoPoint = CENTRE) -> list[MissionItem]:
    return [item(command, at(north_m, east_m, centre), radius_m)]


def fence(*zones: list[MissionItem]) -> Geofence:
    return Geofence(Mission.numbered([i for zone in zones for i in zone], MissionType.FENCE))


def square(half_m: float) -> list[tuple[float, float]]:
    return [(half_m, -half_m), (half_m, half_m), (-half_m, half_m), (-half_m, -half_m)]


def test_inside_an_inclusion_square_the_breach_is_minus_the_distance_to_the_nearest_side():
    """A 20 m square around the centre: at the centre 10 m from every side (-10); 3 m north, -7."""
    f = fence(polygon(INCLUSION_POLYGON, square(10.0)))
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(-10.0, abs=TOLERANCE_M)
    assert f.breach_m(at(3.0, 0.0), None, 0.0) == pytest.approx(-7.0, abs=TOLERANCE_M)


def test_outside_an_inclusion_square_the_breach_is_the_distance_to_the_nearest_edge_or_corner():
    """15 m east: 5 m past the east side. (15, 15): nearest is the corner (10, 10), sqrt(50) = 7.07 m."""
    f = fence(polygon(INCLUSION_POLYGON, square(10.0)))
    assert f.breach_m(at(0.0, 15.0), None, 0.0) == pytest.approx(5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(15.0, 15.0), None, 0.0) == pytest.approx(math.sqrt(50.0), abs=TOLERANCE_M)


def test_an_exclusion_square_is_breached_inside_by_the_depth_and_clear_outside():
    """The same square as an exclusion zone: the centre is 10 m inside it (+10); 15 m east is
    5 m clear of it (-5)."""
    f = fence(polygon(EXCLUSION_POLYGON, square(10.0)))
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(10.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, 15.0), None, 0.0) == pytest.approx(-5.0, abs=TOLERANCE_M)


def test_a_concave_polygon_excludes_its_notch():
    """An L: the 20 x 20 m square with its north-east quarter cut away. (5, 5) lies in the notch,
    5 m from both inner edges: outside by 5 m. (-5, 5) is inside, 5 m from the inner and outer edges."""
    l_shape = [(10.0, -10.0), (10.0, 0.0), (0.0, 0.0), (0.0, 10.0), (-10.0, 10.0), (-10.0, -10.0)]
    f = fence(polygon(INCLUSION_POLYGON, l_shape))
    assert f.breach_m(at(5.0, 5.0), None, 0.0) == pytest.approx(5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(-5.0, 5.0), None, 0.0) == pytest.approx(-5.0, abs=TOLERANCE_M)


def test_an_inclusion_circle_is_breached_beyond_its_radius():
    """Radius 20 m: the centre -20, 25 m north +5, 12 m west -8."""
    f = fence(circle(INCLUSION_CIRCLE, 20.0))
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(-20.0, abs=TOLERANCE_M)
    assert f.breach_m(at(25.0, 0.0), None, 0.0) == pytest.approx(5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, -12.0), None, 0.0) == pytest.approx(-8.0, abs=TOLERANCE_M)


def test_an_exclusion_circle_is_breached_within_its_radius():
    """Radius 5 m around a rock 10 m north: on the rock +5, at the centre 5 m clear (-5)."""
    f = fence(circle(EXCLUSION_CIRCLE, 5.0, north_m=10.0))
    assert f.breach_m(at(10.0, 0.0), None, 0.0) == pytest.approx(5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(-5.0, abs=TOLERANCE_M)


def test_the_breach_is_the_worst_of_all_zones():
    """Inclusion circle of 50 m with an exclusion circle of 5 m at its centre: at the centre +5
    (the exclusion), 30 m out max(-20, -25) = -20, 60 m out +10 (the inclusion)."""
    f = fence(circle(INCLUSION_CIRCLE, 50.0), circle(EXCLUSION_CIRCLE, 5.0))
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(30.0, 0.0), None, 0.0) == pytest.approx(-20.0, abs=TOLERANCE_M)
    assert f.breach_m(at(60.0, 0.0), None, 0.0) == pytest.approx(10.0, abs=TOLERANCE_M)


def test_with_two_inclusion_zones_the_boat_must_be_inside_both():
    """Two inclusion circles of 20 m, centres 30 m apart: inside their overlap at the midpoint
    (15 m from each centre, -5); at one centre it is 10 m outside the other (+10)."""
    f = fence(circle(INCLUSION_CIRCLE, 20.0), circle(INCLUSION_CIRCLE, 20.0, east_m=30.0))
    assert f.breach_m(at(0.0, 15.0), None, 0.0) == pytest.approx(-5.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, 0.0), None, 0.0) == pytest.approx(10.0, abs=TOLERANCE_M)


def test_one_fence_list_holds_several_polygons_counted_by_param1():
    """A 3-vertex exclusion triangle follows a 4-vertex inclusion square in one list: two zones."""
    triangle = [(2.0, -2.0), (2.0, 2.0), (-2.0, 0.0)]
    f = fence(polygon(INCLUSION_POLYGON, square(10.0)), polygon(EXCLUSION_POLYGON, triangle))
    assert [(zone.inclusion, len(zone.vertices)) for zone in f.zones] == [(True, 4), (False, 3)]
    assert f.breach_m(at(1.0, 0.0), None, 0.0) > 0.0  # inside the triangle
    assert f.breach_m(at(-6.0, 0.0), None, 0.0) == pytest.approx(-4.0, abs=TOLERANCE_M)  # 4 m from the south side


def test_fence_radius_limits_the_distance_from_home():
    """FENCE_RADIUS = 100 m around home: 120 m away is +20, 80 m away -20."""
    f = fence()
    assert f.breach_m(at(120.0, 0.0), CENTRE, 100.0) == pytest.approx(20.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, -80.0), CENTRE, 100.0) == pytest.approx(-20.0, abs=TOLERANCE_M)


def test_fence_radius_and_zones_together_give_the_worse_of_the_two():
    """Square of 20 m and FENCE_RADIUS 8 m: at 9 m east the square is 1 m away (-1) but home is
    1 m too far (+1): +1. At the centre: max(-10, -8) = -8."""
    f = fence(polygon(INCLUSION_POLYGON, square(10.0)))
    assert f.breach_m(at(0.0, 9.0), CENTRE, 8.0) == pytest.approx(1.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, 0.0), CENTRE, 8.0) == pytest.approx(-8.0, abs=TOLERANCE_M)


def test_no_zones_and_no_radius_is_no_fence():
    """Nothing to breach: -inf; FENCE_RADIUS without a home is no limit either; 0 is no limit."""
    f = fence()
    assert f.breach_m(at(5000.0, 0.0), None, 0.0) == -math.inf
    assert f.breach_m(at(5000.0, 0.0), None, 100.0) == -math.inf
    assert f.breach_m(at(5000.0, 0.0), CENTRE, 0.0) == -math.inf


def test_south_of_the_equator_a_square_fence_measures_the_same():
    sydney = GeoPoint(-33.87, 151.21)
    f = fence(polygon(INCLUSION_POLYGON, square(10.0), sydney))
    assert f.breach_m(at(0.0, 0.0, sydney), None, 0.0) == pytest.approx(-10.0, abs=TOLERANCE_M)
    assert f.breach_m(at(-14.0, 0.0, sydney), None, 0.0) == pytest.approx(4.0, abs=TOLERANCE_M)


def test_a_square_fence_across_the_antimeridian_measures_the_same():
    """Centred on 180 deg at 16.8 S (Fiji): half its vertices at 179.9999 E, half at 179.9999 W."""
    fiji = GeoPoint(-16.8, 180.0)
    f = fence(polygon(INCLUSION_POLYGON, square(10.0), fiji))
    assert f.breach_m(at(0.0, 0.0, fiji), None, 0.0) == pytest.approx(-10.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, 7.0, fiji), None, 0.0) == pytest.approx(-3.0, abs=TOLERANCE_M)
    assert f.breach_m(at(0.0, -16.0, fiji), None, 0.0) == pytest.approx(6.0, abs=TOLERANCE_M)


def test_fence_radius_around_a_home_on_the_antimeridian():
    home = GeoPoint(-16.8, 179.99995)
    assert fence().breach_m(at(0.0, 110.0, home), home, 100.0) == pytest.approx(10.0, abs=TOLERANCE_M)
