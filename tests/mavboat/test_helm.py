"""The helm: control runs only when it may move the boat, so nothing winds up while disarmed."""

from mavboat.closed_loop import ClosedLoop
from mavboat.modes import ModeNumber


def test_controllers_do_not_wind_up_while_disarmed(tmp_path):
    loop = ClosedLoop(tmp_path)
    try:
        loop.wait_ready()
        assert loop.vehicle.modes.set_mode(ModeNumber.GUIDED, "test") is None  # QGC's start-mission path
        target = loop.vehicle.state.nav
        loop.vehicle.nav_commands.go_to(target.lat_deg + 0.0003, target.lon_deg + 0.00002, None)
        loop.run(20.0)
        # Each disarmed step starts from a reset controller: its integral term is one step's worth
        # (gain x error x dt; the heading gains scaled by at most 4 at low speed), never 20 s of error.
        helm, params = loop.vehicle.helm, loop.vehicle.params
        dt = helm.control_dt_s
        steering, speed = helm.steering_terms, helm.speed_terms
        assert abs(steering.i) <= 4 * params["STR_ANG_I"] * abs(steering.error) * dt + 1e-12
        assert abs(speed.i) <= params["SPEED_I"] * abs(speed.error) * dt + 1e-12
        assert helm.setpoint.speed_m_s > 0.5  # the boat was asked to move all along
        # ... and the speed set point ramps again at every step from the speed the boat has (a
        # few cm/s of drift): one step of SPEED_ACCEL above it, never 20 s of ramp
        assert 0.0 < speed.setpoint <= max(speed.measurement, 0.0) + params["SPEED_ACCEL"] * dt + 1e-9
    finally:
        loop.close()
