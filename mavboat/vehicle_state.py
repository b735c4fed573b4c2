"""What the vehicle knows at this instant, in one record that the loop's parts share.

Each field has one writer: the loop takes the sensor events (``gps``, ``battery``,
``last_imu``) and the estimate (``nav``), the arming module ``armed`` and ``health``, the
mode switch ``mode``, the home keeper ``home``, the helm ``actuators``. Everything else
only reads it, through the narrow context each part is given.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from mission.geodesy import GeoPoint
from mavboat.state import ActuatorCommand, BatteryState, GpsFix, Home, ImuSample, NavState, SensorHealth

if TYPE_CHECKING:
    from mavboat.modes.base import Mode


@dataclass
class VehicleState:
    """The vehicle's current state (SI units, as the records it holds)."""

    mode: "Mode | None" = None
    """The mode in force; None only while the vehicle is being built."""
    armed: bool = False
    home: Home | None = None
    home_set_explicitly: bool = False
    """True once a ground station or a mission placed home: arming then leaves it where it is."""
    gps: GpsFix | None = None
    battery: BatteryState | None = None
    nav: NavState | None = None
    last_imu: ImuSample | None = None
    health: SensorHealth = field(default_factory=SensorHealth)
    actuators: ActuatorCommand = field(default_factory=ActuatorCommand.safe)

    @property
    def position_ok(self) -> bool:
        """True while the position estimate can be trusted."""
        return self.nav is not None and self.nav.position_ok

    @property
    def position(self) -> GeoPoint:
        """The estimated position (only meaningful while ``position_ok``)."""
        return GeoPoint(self.nav.lat_deg, self.nav.lon_deg)

    @property
    def home_point(self) -> GeoPoint | None:
        """Home as a point, or None before it is known."""
        return GeoPoint(self.home.lat_deg, self.home.lon_deg) if self.home is not None else None
