"""The one place that chooses the algorithms: EST_TYPE picks the estimator, NAV_TYPE the
navigator with its heading and speed controllers and its way of holding at a waypoint.

Each choice is mavboat's own (0) or the thesis' (1), behind the same interfaces
(``StateEstimator``, ``Navigator``, ``HeadingControl``, ``SpeedControl``), so that a
benchmark runs both in the same scenario. A change takes effect at once while disarmed;
armed, the parameter refuses it, with the reason sent to the ground station.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Callable

from mavboat.control.base import HeadingControl, SpeedControl
from mavboat.control.speed import SeedSpeedPid, SpeedController
from mavboat.control.steering import HeadingController, SeedRudderPid
from mavboat.estimation import StateEstimator, seed_estimator
from mavboat.estimation_fused import FusedEstimator
from mavboat.navigation.base import Navigator
from mavboat.navigation.line_of_sight import LineOfSightNavigator
from mavboat.navigation.seed import SeedNavigator
from mavboat.params import ParamRegistry, ParamSpec, ParamType

MAVBOAT, SEED = 0, 1

PARAMS = (
    ParamSpec("EST_TYPE", ParamType.INT8, MAVBOAT, MAVBOAT, SEED, "",
              "State estimator: 0 = mavboat's (gyro-aided attitude with bias states, compass motor "
              "compensation, World Magnetic Model, position/velocity Kalman filter), "
              "1 = the seed thesis' baseline (its tilt projection, fixed +2 deg declination); disarmed only"),
    ParamSpec("NAV_TYPE", ParamType.INT8, MAVBOAT, MAVBOAT, SEED, "",
              "Navigation and control: 0 = line-of-sight + PID (default), 1 = the seed thesis' baseline; "
              "disarmed only"),
)


@dataclass(frozen=True)
class GuidanceControl:
    """A navigator and the controllers that follow it, chosen together by NAV_TYPE.

    ``keeps_station_at_holds``: during a hold at a waypoint the boat keeps station (mavboat)
    or stops its motor and drifts (the thesis).
    """

    navigator: Navigator
    heading: HeadingControl
    speed: SpeedControl
    keeps_station_at_holds: bool


def build_estimator(params: ParamRegistry, date: datetime | None = None) -> StateEstimator:
    """The estimator EST_TYPE selects (``date`` fixes the magnetic model's epoch; default now)."""
    if int(params["EST_TYPE"]) == SEED:
        return seed_estimator(params, date)
    return FusedEstimator(params, date)


def build_guidance_control(params: ParamRegistry) -> GuidanceControl:
    """The navigator and controllers NAV_TYPE selects."""
    if int(params["NAV_TYPE"]) == SEED:
        return GuidanceControl(SeedNavigator(params), SeedRudderPid(params), SeedSpeedPid(params),
                               keeps_station_at_holds=False)
    return GuidanceControl(LineOfSightNavigator(params), HeadingController(params), SpeedController(params),
                           keeps_station_at_holds=True)


class Algorithms:
    """The estimator and the guidance-control set in use, rebuilt when their parameter changes.

    ``is_armed`` is asked before a change: armed, the change is refused (the parameter keeps
    its value and the registry reports why).
    """

    def __init__(self, params: ParamRegistry, is_armed: Callable[[], bool]) -> None:
        self._params = params
        self.estimator: StateEstimator = build_estimator(params)
        self.guidance_control: GuidanceControl = build_guidance_control(params)
        for spec in PARAMS:
            params.guard(spec.name, lambda name, value: f"{name}: disarm to change it" if is_armed() else None)
        params.on_change(self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        if name == "EST_TYPE":
            self.estimator = build_estimator(self._params)
        elif name == "NAV_TYPE":
            self.guidance_control = build_guidance_control(self._params)
