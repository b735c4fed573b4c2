"""LOITER: keep station where the mode was entered (ArduPilot Rover's boat loiter)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavboat.modes.base import Mode, ModeNumber
from mavboat.navigation.station import StationKeeper
from mavboat.state import Home, Setpoint

if TYPE_CHECKING:
    from mavboat.vehicle import Vehicle


class LoiterMode(Mode):
    """Station keeping at the point where LOITER began."""

    number = ModeNumber.LOITER
    needs_position = True
    autonomous = True

    def __init__(self) -> None:
        self.station = StationKeeper()
        self.target: Home | None = None

    def enter(self, vehicle: "Vehicle", now_s: float) -> str | None:
        refusal = super().enter(vehicle, now_s)
        if refusal:
            return refusal
        self.station.reset()
        self.target = Home(vehicle.nav.lat_deg, vehicle.nav.lon_deg, vehicle.nav.alt_m)
        return None

    def update(self, vehicle: "Vehicle", now_s: float) -> Setpoint:
        return self.station.setpoint(self.target.lat_deg, self.target.lon_deg, vehicle.nav, vehicle.params)
