"""sitl: the physics process of mavboat, and the same model in-process for tests.

A Fossen-form 3-DOF model of the seed's 0.7 m catamaran (hull, propeller and ESC, rudder
and servo, 6S battery) in a scenario's current, wind and waves, with IMU, magnetometer,
GPS and RC models. ``python -m sitl`` runs it against a vehicle over PX4's HIL MAVLink
interface in lockstep (sitl.hil); ``Simulation`` steps it in-process:

    from sitl import Scenario, Simulation
    sim = Simulation(Scenario.default())
    sim.step(rudder_command, throttle_command)   # 0.01 s
    sim.imu(), sim.gps(), sim.rc(), sim.battery(), sim.truth()

``python -m sitl.identify`` measures the model (speed, turning circles, Nomoto K and T);
``python benchmarks/physics.py`` times it. This package imports nothing of mavboat, mission or
estimators: it is the hardware.
"""

from sitl.battery import BatteryReading
from sitl.gps import GpsReading
from sitl.imu import ImuReading
from sitl.rc import RcReading
from sitl.scenario import Scenario, ScenarioError, load_scenario
from sitl.simulation import Simulation, Truth

__all__ = [
    "BatteryReading",
    "GpsReading",
    "ImuReading",
    "RcReading",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "Truth",
    "load_scenario",
]
