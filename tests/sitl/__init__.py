"""Tests of the sitl package: physics, sensors, scenarios and the HIL process."""
