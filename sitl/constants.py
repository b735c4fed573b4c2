"""Physical constants shared by the physics and sensor models (SI units)."""

GRAVITY_M_S2: float = 9.80665
"""Standard gravity (CGPM 1901); the local value at 44 deg N differs by under 0.05 %."""

WATER_DENSITY_KG_M3: float = 998.2
"""Fresh water at 20 deg C: the seed boat runs on a lake."""

AIR_DENSITY_KG_M3: float = 1.225
"""ISA sea-level air density, used for windage."""
