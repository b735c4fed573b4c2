"""One lockstep frame, one pass of the tasks: every IMU sample estimated, control at the newest one."""

import math

from mavboat.modes import ModeNumber
from mission.lake_vicchio import lake_vicchio_mission
from mavboat.closed_loop import ClosedLoop

_M_PER_DEG = 111_320.0  # near enough over a lake, for distances between two tracks


def _control_times(loop: ClosedLoop) -> list[float]:
    times: list[float] = []
    loop.vehicle.recorders.append(lambda vehicle, now_s: times.append(now_s))
    return times


def _count_imu_samples(loop: ClosedLoop) -> list[float]:
    seen: list[float] = []
    estimator = loop.vehicle.algorithms.estimator
    take = estimator.on_imu

    def counted(sample):
        seen.append(sample.time_s)
        return take(sample)

    estimator.on_imu = counted
    return seen


def test_a_five_step_frame_runs_control_once_at_its_newest_sample(tmp_path):
    loop = ClosedLoop(tmp_path, frame_steps=5)
    control_times = _control_times(loop)
    samples = _count_imu_samples(loop)
    loop.run(3.0)
    loop.close()
    assert len(samples) == 300  # every 10 ms sample reached the estimator, none twice
    assert len(set(samples)) == 300
    # one control step per 50 ms frame, each at the frame's last sample (0.05, 0.10, ...)
    assert len(control_times) == 60
    frame_ends = sorted(samples)[4::5]
    assert all(math.isclose(c, e, abs_tol=1e-9) for c, e in zip(control_times, frame_ends))


def test_one_sample_frames_run_control_at_its_own_fifty_hertz(tmp_path):
    loop = ClosedLoop(tmp_path, frame_steps=1)
    control_times = _control_times(loop)
    loop.run(3.0)
    loop.close()
    assert len(control_times) == 150
    steps = [b - a for a, b in zip(control_times, control_times[1:])]
    assert all(math.isclose(step, 0.02, abs_tol=1e-9) for step in steps)


def _sail(tmp_path, frame_steps: int, seconds: float) -> list[tuple[float, float]]:
    loop = ClosedLoop(tmp_path, frame_steps=frame_steps)
    loop.vehicle.mission_service.replace(lake_vicchio_mission())
    loop.wait_ready()
    loop.arm()
    assert loop.vehicle.modes.set_mode(ModeNumber.AUTO, "test") is None
    track: list[tuple[float, float]] = []

    def observe(each: ClosedLoop) -> None:
        if each.sim.step_index % 100 == 0:
            truth = each.sim.truth()
            track.append((truth.lat_deg * _M_PER_DEG, truth.lon_deg * _M_PER_DEG * math.cos(math.radians(truth.lat_deg))))

    loop.observers.append(observe)
    loop.run(seconds)
    loop.close()
    return track


def test_the_boat_sails_the_same_track_with_five_step_frames(tmp_path):
    """Control at 20 Hz, once a frame, follows the track that 50 Hz control follows (within 0.6 m).

    The two boats sail the same lines; what separates them is timing along them: each leg begins
    at the control step that sees the hold end and the speed set point ramps from there
    (SPEED_ACCEL), so a 20 Hz boat can run up to about 0.35 s (0.5 m at 5 km/h) behind or ahead
    of a 50 Hz one along a leg, and they meet again at every hold."""
    fine = _sail(tmp_path / "fine", 1, 60.0)
    coarse = _sail(tmp_path / "coarse", 5, 60.0)
    assert len(fine) == len(coarse) >= 50
    start = fine[0]
    travelled = math.dist(start, fine[-1])
    assert travelled > 30.0  # it did sail
    apart = max(math.dist(a, b) for a, b in zip(fine, coarse))
    assert apart < 0.6, apart
