"""Roll/pitch from gravity and tilt-compensated heading on synthetic rotations with known truth."""

import itertools
import math

import numpy as np
import pytest
from tests.estimators.synthetic_attitude import (
    GRAVITY_M_S2,
    earth_field_ned,
    field_body,
    specific_force_body,
    wrapped_difference_rad,
)

from estimators.tilt_compass import (
    accel_tilt,
    tilt_compensated_heading,
    tilt_compensated_heading_seed,
)

HEADINGS_DEG = (-179.0, -135.0, -90.0, -30.0, 0.0, 45.0, 90.0, 150.0, 180.0)
HEELS_DEG = (-30.0, -15.0, -5.0, 0.0, 5.0, 15.0, 30.0)
PITCHES_DEG = (-10.0, -3.0, 0.0, 5.0, 10.0)


def test_level_at_rest_reads_zero_tilt() -> None:
    roll, pitch = accel_tilt(np.array([0.0, 0.0, -GRAVITY_M_S2]))
    assert roll == 0.0
    assert pitch == 0.0


def test_sign_conventions() -> None:
    """Bow up: the up-pointing specific force has +x. Starboard down: it has -y."""
    _, pitch = accel_tilt(
        np.array([GRAVITY_M_S2 * math.sin(0.2), 0.0, -GRAVITY_M_S2 * math.cos(0.2)])
    )
    assert pitch == pytest.approx(0.2)
    roll, _ = accel_tilt(
        np.array([0.0, -GRAVITY_M_S2 * math.sin(0.3), -GRAVITY_M_S2 * math.cos(0.3)])
    )
    assert roll == pytest.approx(0.3)


@pytest.mark.parametrize("yaw_deg", (0.0, 120.0, -60.0))
def test_accel_tilt_recovers_known_rotations(yaw_deg: float) -> None:
    for roll_deg in (-170.0, -60.0, -20.0, 0.0, 7.0, 45.0, 120.0):
        for pitch_deg in (-80.0, -30.0, -5.0, 0.0, 12.0, 60.0, 85.0):
            force = specific_force_body(
                math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg)
            )
            roll, pitch = accel_tilt(force)
            assert math.degrees(roll) == pytest.approx(roll_deg, abs=1e-9)
            assert math.degrees(pitch) == pytest.approx(pitch_deg, abs=1e-9)


def test_accel_tilt_is_independent_of_gravity_magnitude() -> None:
    force = specific_force_body(0.2, -0.1, 1.0)
    assert accel_tilt(force * 0.5) == pytest.approx(accel_tilt(force), abs=1e-12)


def test_exact_heading_on_synthetic_rotations_with_60_deg_dip() -> None:
    field_ned = earth_field_ned(dip_rad=math.radians(60.0))
    for yaw_deg in HEADINGS_DEG:
        for heel_deg in HEELS_DEG:
            for pitch_deg in PITCHES_DEG:
                roll, pitch, yaw = (math.radians(a) for a in (heel_deg, pitch_deg, yaw_deg))
                heading = tilt_compensated_heading(
                    field_body(field_ned, roll, pitch, yaw), roll, pitch
                )
                assert -math.pi < heading <= math.pi
                assert abs(wrapped_difference_rad(heading, yaw)) < 1e-9


def test_heading_level_examples_by_hand() -> None:
    """Level, field north and down: bow north reads 0; bow east sees the field on its left (-y)."""
    assert tilt_compensated_heading(np.array([20e-6, 0.0, 40e-6]), 0.0, 0.0) == 0.0
    assert tilt_compensated_heading(np.array([0.0, -20e-6, 40e-6]), 0.0, 0.0) == pytest.approx(
        math.pi / 2
    )
    assert tilt_compensated_heading(np.array([-20e-6, -1e-30, 40e-6]), 0.0, 0.0) == pytest.approx(
        math.pi
    )


def test_untilted_heading_is_wrong_when_heeled() -> None:
    """Why tilt compensation matters at 60 deg dip: 10 deg of heel moves a level reading ~17 deg."""
    field_ned = earth_field_ned(dip_rad=math.radians(60.0))
    roll, yaw = math.radians(10.0), 0.0  # bow north: heel swings the dip into y
    field = field_body(field_ned, roll, 0.0, yaw)
    assert abs(
        wrapped_difference_rad(tilt_compensated_heading(field, 0.0, 0.0), yaw)
    ) > math.radians(15.0)
    assert abs(wrapped_difference_rad(tilt_compensated_heading(field, roll, 0.0), yaw)) < 1e-9


def _worst_seed_error_deg(heel_deg: float, pitch_deg: float) -> float:
    field_ned = earth_field_ned(dip_rad=math.radians(60.0))
    roll, pitch = math.radians(heel_deg), math.radians(pitch_deg)
    errors = []
    for yaw_deg in np.arange(-180.0, 180.0, 5.0):
        yaw = math.radians(yaw_deg)
        heading = tilt_compensated_heading_seed(
            field_body(field_ned, roll, pitch, yaw), roll, pitch
        )
        errors.append(abs(wrapped_difference_rad(heading, yaw)))
    return math.degrees(max(errors))


def test_seed_variant_is_exact_without_pitch_or_without_heel() -> None:
    for heel_deg in HEELS_DEG:
        assert _worst_seed_error_deg(heel_deg, 0.0) < 1e-9
    for pitch_deg in PITCHES_DEG:
        assert _worst_seed_error_deg(0.0, pitch_deg) < 1e-9


def test_seed_variant_error_grows_with_heel() -> None:
    """At 5 deg of trim the dropped cross terms cost ~0.5 deg at 5 deg heel, ~3.6 deg at 30 deg."""
    errors = [_worst_seed_error_deg(heel_deg, 5.0) for heel_deg in (5.0, 10.0, 20.0, 30.0)]
    assert all(later > earlier for earlier, later in itertools.pairwise(errors))
    assert errors[0] > 0.3
    assert errors[-1] > 3.0
