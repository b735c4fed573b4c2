"""Angle helpers shared by the estimators."""

import math

TWO_PI = 2.0 * math.pi


def wrap_angle_rad(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi].

    Parameters
    ----------
    angle_rad : float
        Any finite angle, radians.

    Returns
    -------
    float
        The same direction in (-pi, pi], radians; -pi maps to +pi so every
        direction has exactly one representation (the project convention).
    """
    wrapped = math.remainder(angle_rad, TWO_PI)
    return math.pi if wrapped == -math.pi else wrapped
