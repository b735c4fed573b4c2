"""Onboard compass calibration driven through MAVLink: circles on the water under strong iron."""

import dataclasses
import math

import numpy as np
import pytest

from estimators.compass_correction import CompassCorrection
from estimators.tilt_compass import tilt_compensated_heading_xyz
from mavboat.closed_loop import ClosedLoop
from mavboat.mavlink import mavlink
from sitl.frames import body_to_ned_matrix, ned_to_body
from sitl.rc import RcEvent, RcParams
from sitl.scenario import Scenario

MILLIGAUSS_T = 1e-7
CIRCLING = RcParams(present=True, events=(RcEvent(0.0, ((1, 1900), (3, 1700))),))
"""The sticks held from the start: rudder hard to starboard, some throttle (a circle in about 20 s)."""
IRON = dataclasses.replace(Scenario.default(), rc=CIRCLING, mag=dataclasses.replace(
    Scenario.default().mag, hard_iron_t=(120e-7, -80e-7, 250e-7), motor_t_per_a=(0.0, 0.0, 0.0),
    soft_iron=((1.04, 0.03, -0.02), (0.03, 0.97, 0.01), (-0.02, 0.01, 1.01))))


def command(loop: ClosedLoop, number: int, *params: float) -> None:
    values = list(params) + [0.0] * (7 - len(params))
    loop.gcs_send(mavlink.MAVLink_command_long_message(1, 1, number, 0, *values))


def iron_heading_errors_deg(loop: ClosedLoop, seconds: float) -> np.ndarray:
    """Circling on: the heading of the corrected compass against the heading of the Earth's field alone,
    both derotated by the true roll and pitch: the error the iron leaves (the field through the
    scenario's iron without the sensor's noise, which is no calibration's to remove)."""
    params = loop.vehicle.params
    correction = CompassCorrection(
        tuple(params[f"COMPASS_OFS_{a}"] * MILLIGAUSS_T for a in "XYZ"),
        tuple(params[f"COMPASS_DIA_{a}"] for a in "XYZ"), tuple(params[f"COMPASS_ODI_{a}"] for a in "XYZ"))
    errors = []

    def observe(l: ClosedLoop) -> None:
        truth = l.sim.truth()
        clean = ned_to_body(body_to_ned_matrix(truth.roll_rad, truth.pitch_rad, truth.yaw_rad), l.sim.earth_field_ned_t)
        distorted = tuple(sum(row[i] * clean[i] for i in range(3)) + offset
                          for row, offset in zip(IRON.mag.soft_iron, IRON.mag.hard_iron_t))
        corrected = correction.apply(distorted, 0.0)
        errors.append(math.degrees(math.remainder(
            tilt_compensated_heading_xyz(*corrected, truth.roll_rad, truth.pitch_rad)
            - tilt_compensated_heading_xyz(*clean, truth.roll_rad, truth.pitch_rad), 2 * math.pi)))

    loop.observers.append(observe)
    loop.run(seconds)
    loop.observers.remove(observe)
    return np.array(errors)


def test_two_circles_driven_through_mavlink_calibrate_the_compass_to_half_a_degree(tmp_path):
    """DO_START_MAG_CAL, MAG_CAL_PROGRESS rising, MAG_CAL_REPORT with success and a fitness of a
    few mGauss, DO_ACCEPT_MAG_CAL saving COMPASS_OFS/DIA/ODI: the iron's heading error, tens of
    degrees before, is under 0.5 deg RMS after."""
    loop = ClosedLoop(tmp_path, scenario=IRON)
    sent = []
    loop.vehicle.router.taps.append(
        lambda direction, ep, msg, frame: sent.append(msg) if direction == "out" and msg.get_type().startswith("MAG_CAL") else None)
    loop.run(3.0)
    assert loop.vehicle.arming.arm(force=True) is None  # an uncalibrated compass fails the checks
    loop.run(5.0)
    before = iron_heading_errors_deg(loop, 10.0)
    command(loop, mavlink.MAV_CMD_DO_START_MAG_CAL, 0, 0, 0)
    loop.run(60.0, until=lambda l: l.vehicle.mag_cal.status != mavlink.MAG_CAL_RUNNING_STEP_ONE)
    progress = [m.completion_pct for m in sent if m.get_type() == "MAG_CAL_PROGRESS"]
    (report,) = [m for m in sent if m.get_type() == "MAG_CAL_REPORT"]
    assert progress[0] < 50 < progress[-1] and progress == sorted(progress)
    assert report.cal_status == mavlink.MAG_CAL_SUCCESS and not report.autosaved
    assert 0.0 < report.fitness < loop.vehicle.params["COMPASS_CAL_FIT"]
    assert loop.vehicle.params["COMPASS_OFS_X"] == 0.0  # not saved before it is accepted
    command(loop, mavlink.MAV_CMD_DO_ACCEPT_MAG_CAL)
    assert loop.vehicle.params["COMPASS_OFS_X"] == pytest.approx(report.ofs_x, abs=1e-3)
    assert loop.vehicle.params["COMPASS_DIA_Z"] == 1.0
    after = iron_heading_errors_deg(loop, 20.0)
    loop.close()
    assert np.sqrt(np.mean(before ** 2)) > 10.0
    assert np.sqrt(np.mean(after ** 2)) < 0.5


def test_nothing_to_accept_is_refused_and_a_cancel_stops_the_collection(tmp_path):
    loop = ClosedLoop(tmp_path, scenario=IRON)
    acks = []
    loop.vehicle.router.taps.append(
        lambda direction, ep, msg, frame: acks.append(msg.result) if direction == "out" and msg.get_type() == "COMMAND_ACK" else None)
    loop.run(1.0)
    command(loop, mavlink.MAV_CMD_DO_ACCEPT_MAG_CAL)
    command(loop, mavlink.MAV_CMD_DO_START_MAG_CAL, 0)
    assert loop.vehicle.mag_cal.status == mavlink.MAG_CAL_RUNNING_STEP_ONE
    command(loop, mavlink.MAV_CMD_DO_CANCEL_MAG_CAL)
    loop.close()
    assert loop.vehicle.mag_cal.status == mavlink.MAG_CAL_NOT_STARTED
    assert acks == [mavlink.MAV_RESULT_FAILED, mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_ACCEPTED]
