"""Text forms of numbers in mission files: exact degrees x 1e7 and round-tripping floats."""

import math

from mission.items import DEG_E7_PER_DEG


def format_e7(value_e7: int) -> str:
    """Degrees x 1e7 as exact decimal degrees with 7 decimals: 439364450 -> ``"43.9364450"``."""
    sign = "-" if value_e7 < 0 else ""
    whole, fraction = divmod(abs(value_e7), DEG_E7_PER_DEG)
    return f"{sign}{whole}.{fraction:07d}"


def format_float(value: float) -> str:
    """The shortest text that reads back as the same float64 (``5``, ``0.15``, ``nan``)."""
    value = float(value)
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if value.is_integer() and abs(value) < 2.0**53:
        return str(int(value))
    return repr(value)
