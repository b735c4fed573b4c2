"""6S LiPo battery: open-circuit voltage against charge, internal-resistance sag, coulomb count.

The seed boat carries two 6S 3000 mAh 20 C packs in parallel. Terminal voltage is
V = cells x OCV(state of charge) - I R_internal; charge falls by I dt / capacity. Below
0 % the table's last point holds: protecting the pack is the autopilot's battery failsafe.
"""

import bisect
from dataclasses import dataclass

CELL_OCV_TABLE: tuple[tuple[float, float], ...] = (
    (0.00, 3.27),
    (0.05, 3.61),
    (0.10, 3.69),
    (0.15, 3.71),
    (0.20, 3.73),
    (0.30, 3.77),
    (0.40, 3.80),
    (0.50, 3.84),
    (0.60, 3.87),
    (0.70, 3.95),
    (0.80, 4.02),
    (0.90, 4.11),
    (1.00, 4.20),
)
"""(state of charge, resting cell voltage V): the resting-voltage chart widely published for
LiPo cells [mem], 4.20 V full to 3.27 V empty, flat near 3.8 V in mid charge."""

_CHARGES = tuple(charge for charge, _ in CELL_OCV_TABLE)
_VOLTAGES = tuple(volts for _, volts in CELL_OCV_TABLE)


@dataclass(frozen=True)
class BatteryParams:
    """Pack constants (SI except the customary mAh)."""

    cells_in_series: int = 6
    """6S (the seed's ESC takes up to 22.2 V nominal)."""
    capacity_mah: float = 6000.0
    """Two 3000 mAh packs in parallel (seed)."""
    internal_resistance_ohm: float = 0.030
    """About 8 mOhm per cell for a 3000 mAh 20 C LiPo [mem]: 48 mOhm per pack, 24 mOhm for
    two in parallel, plus about 6 mOhm of leads and connectors."""


@dataclass(frozen=True, slots=True)
class BatteryReading:
    """What a battery monitor reports."""

    voltage_v: float
    """Terminal voltage under the present load."""
    current_a: float
    """Current drawn (positive when discharging)."""
    consumed_mah: float
    """Charge drawn since start."""
    energy_consumed_j: float
    """Energy drawn since start."""
    remaining: float
    """State of charge, 0..1."""


def cell_open_circuit_voltage_v(state_of_charge: float) -> float:
    """Resting cell voltage (V) at a state of charge 0..1, linear between table points."""
    charge = min(1.0, max(0.0, state_of_charge))
    index = min(bisect.bisect_right(_CHARGES, charge), len(_CHARGES) - 1)
    low_charge, high_charge = _CHARGES[index - 1], _CHARGES[index]
    low_volts, high_volts = _VOLTAGES[index - 1], _VOLTAGES[index]
    return low_volts + (high_volts - low_volts) * (charge - low_charge) / (high_charge - low_charge)


class Battery:
    """The pack's charge state, integrated from the current drawn."""

    def __init__(self, params: BatteryParams, initial_charge: float) -> None:
        if not 0.0 <= initial_charge <= 1.0:
            raise ValueError(f"initial charge must lie in 0..1, got {initial_charge}")
        self._params = params
        self._initial_charge = initial_charge
        self._charge = initial_charge
        self._consumed_mah = 0.0
        self._current_a = 0.0
        self._energy_j = 0.0
        self._voltage_v = self._terminal_voltage_v(0.0)

    def _terminal_voltage_v(self, current_a: float) -> float:
        params = self._params
        open_circuit_v = params.cells_in_series * cell_open_circuit_voltage_v(self._charge)
        return open_circuit_v - current_a * params.internal_resistance_ohm

    @property
    def voltage_v(self) -> float:
        """Terminal voltage at the last current drawn (V)."""
        return self._voltage_v

    def step(self, current_a: float, dt_s: float) -> None:
        """Draw current_a amperes for dt_s seconds."""
        self._current_a = current_a
        self._voltage_v = self._terminal_voltage_v(current_a)
        self._energy_j += self._voltage_v * current_a * dt_s
        self._consumed_mah += current_a * dt_s / 3.6
        self._charge = max(0.0, self._initial_charge - self._consumed_mah / self._params.capacity_mah)

    def reading(self) -> BatteryReading:
        """The monitor's view of the pack now."""
        return BatteryReading(
            voltage_v=self._voltage_v,
            current_a=self._current_a,
            consumed_mah=self._consumed_mah,
            energy_consumed_j=self._energy_j,
            remaining=self._charge,
        )
