"""wrap_angle_rad: every direction maps to exactly one value in (-pi, pi]."""

import math

import pytest

from estimators.angles import wrap_angle_rad


@pytest.mark.parametrize(
    ("angle_rad", "expected_rad"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi, math.pi),
        (-3 * math.pi, math.pi),
        (1.5 * math.pi, -0.5 * math.pi),
        (-1.5 * math.pi, 0.5 * math.pi),
        (math.radians(190.0), math.radians(-170.0)),
        (math.radians(-190.0), math.radians(170.0)),
        (math.radians(720.0 + 30.0), math.radians(30.0)),
    ],
)
def test_wrap_known_values(angle_rad: float, expected_rad: float) -> None:
    assert wrap_angle_rad(angle_rad) == pytest.approx(expected_rad, abs=1e-12)


def test_wrap_keeps_direction_and_range() -> None:
    for k in range(-2000, 2001):
        angle_rad = k * 0.0173
        wrapped = wrap_angle_rad(angle_rad)
        assert -math.pi < wrapped <= math.pi
        assert math.cos(wrapped) == pytest.approx(math.cos(angle_rad), abs=1e-9)
        assert math.sin(wrapped) == pytest.approx(math.sin(angle_rad), abs=1e-9)
