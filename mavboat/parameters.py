"""Every parameter the vehicle declares, gathered from the modules that own them.

Each module lists its own ``PARAMS`` (name, type, default, range, units, description);
this module adds the vehicle-wide ones and builds the registry, for the vehicle, the
``params`` and ``replay`` commands and the generated parameter reference.
"""

from __future__ import annotations

from mavboat import algorithms, arming, estimation, estimation_fused, failsafe, fence, mission_runner, pilot
from mavboat.control import speed, steering
from mavboat.navigation import line_of_sight, seed, station
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.services import mag_cal, nav_commands, signing_service

VEHICLE_PARAMS = (
    ParamSpec("SYSID_MYGCS", ParamType.INT16, 0, 0, 255, "",
              "System id of the ground station whose heartbeats keep the link alive; 0 = any ground station"),
    ParamSpec("INITIAL_MODE", ParamType.INT8, 0, 0, 15, "", "Mode at start (Rover numbers: 0 MANUAL, 4 HOLD)"),
)

PARAM_GROUPS = (VEHICLE_PARAMS, algorithms.PARAMS, arming.PARAMS, pilot.PARAMS, estimation.PARAMS, estimation_fused.PARAMS, mission_runner.PARAMS, station.PARAMS,
                line_of_sight.PARAMS, seed.PARAMS, steering.PARAMS, speed.PARAMS, nav_commands.PARAMS,
                failsafe.PARAMS, fence.PARAMS, signing_service.PARAMS, mag_cal.PARAMS)


def declared_params() -> ParamRegistry:
    """A registry holding every parameter of the vehicle at its default."""
    registry = ParamRegistry()
    for module_params in PARAM_GROUPS:
        registry.declare_all(module_params)
    return registry
