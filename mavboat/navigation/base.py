"""What every navigator offers: an arrival test for the sequencer and a guidance step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from mission.geodesy import GeoPoint
from mission.legs import Leg
from mavboat.navigation.current_estimate import CurrentEstimator
from mavboat.state import NavState


@dataclass(frozen=True)
class Guidance:
    """One guidance step: where to point and how fast, and the geometry behind it (for logs)."""

    heading_rad: float
    speed_m_s: float
    distance_m: float
    cross_track_m: float
    bearing_rad: float


class Navigator(Protocol):
    """A navigation law: the sequencer asks ``reached``; the mode asks ``guide``."""

    def reset(self) -> None:
        """Forget integrators and memory (a new leg or a new mode)."""
        ...

    def reached(self, leg: Leg, position: GeoPoint) -> bool:
        """True when the boat at ``position`` has arrived at ``leg.target``."""
        ...

    def guide(self, leg: Leg, nav: NavState, dt_s: float) -> Guidance:
        """Desired heading (true, rad) and speed (m/s) to follow ``leg`` from ``nav``."""
        ...


@runtime_checkable
class TurnPlanner(Protocol):
    """A navigator that plans its turn at a waypoint for the leg after it (the thesis' does not)."""

    def plan_turn(self, upcoming: GeoPoint | None) -> None:
        """The target after the current leg's, or None when there is none or it is unknown."""
        ...

    def crab_for(self, path_rad: float, speed_m_s: float) -> float:
        """Crab angle (course minus heading, rad) a course of ``path_rad`` at ``speed_m_s`` needs."""
        ...


@runtime_checkable
class LearnsCurrent(Protocol):
    """A navigator that learns the water current as it sails (mavboat's line of sight)."""

    current: CurrentEstimator
