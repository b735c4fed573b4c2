"""HilRunner in-process against scripted links and a fake clock: frames, numbering, re-sends, truth."""

import sitl.hil  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.hil import RESEND_AFTER_S, HilRunner
from sitl.scenario import Scenario
from sitl.simulation import Simulation

VEHICLE = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


class FakeClock:
    """Wall time that moves only when the runner waits or sleeps."""

    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


class ScriptedVehicle:
    """Answers each frame's last HIL_SENSOR, except for the first `silent_sends` datagrams."""

    def __init__(self, clock: FakeClock, silent_sends: int = 0) -> None:
        self.clock = clock
        self.silent_sends = silent_sends
        self.datagrams: list[bytes] = []
        self.sent_at_s: list[float] = []
        self._answer: bytes | None = None

    def send(self, datagram: bytes) -> None:
        self.datagrams.append(datagram)
        self.sent_at_s.append(self.clock.now_s)
        if len(self.datagrams) <= self.silent_sends:
            return
        sensors = [m for m in mavlink.MAVLink(None).parse_buffer(datagram) if m.get_type() == "HIL_SENSOR"]
        stamp = sensors[-1].time_usec
        stale = mavlink.MAVLink_hil_actuator_controls_message(stamp - 1, [0.0] * 16, 0, 0)
        answer = mavlink.MAVLink_hil_actuator_controls_message(stamp, [0.0, 0.0, 0.5, 0.6] + [0.0] * 12, 0, 0)
        self._answer = stale.pack(VEHICLE) + answer.pack(VEHICLE)

    def receive(self) -> bytes | None:
        answer, self._answer = self._answer, None
        return answer

    def wait(self, timeout_s: float) -> None:
        if self._answer is None:
            self.clock.now_s += timeout_s


class TruthRecorder:
    def __init__(self) -> None:
        self.buffers: list[bytes] = []

    def write(self, buf: bytes) -> None:
        self.buffers.append(buf)


def _messages(datagrams: list[bytes]) -> list[mavlink.MAVLink_message]:
    parser = mavlink.MAVLink(None)
    return [message for datagram in datagrams for message in parser.parse_buffer(datagram)]


def test_frames_carry_their_steps_numbered_on_across_datagrams() -> None:
    clock = FakeClock()
    vehicle, truth = ScriptedVehicle(clock), TruthRecorder()
    HilRunner(Simulation(Scenario.default()), vehicle, truth, 0.0, 4, clock=clock, frame_steps=3).run(max_steps=30)
    assert len(vehicle.datagrams) == 10
    sensor_stamps = [
        [m.time_usec for m in mavlink.MAVLink(None).parse_buffer(d) if m.get_type() == "HIL_SENSOR"]
        for d in vehicle.datagrams
    ]
    assert sensor_stamps == [[step * 10000 for step in range(first, first + 3)] for first in range(0, 30, 3)]
    sent = _messages(vehicle.datagrams)
    assert [m.get_seq() for m in sent] == [index % 256 for index in range(len(sent))]
    assert {(m.get_srcSystem(), m.get_srcComponent()) for m in sent} == {(4, 25)}
    states = _messages(truth.buffers)
    assert [m.get_type() for m in states[:2]] == ["HIL_STATE_QUATERNION", "SIM_STATE"]
    assert [m.get_seq() for m in states] == list(range(len(states)))
    assert [m.time_usec for m in states if m.get_type() == "HIL_STATE_QUATERNION"] == [
        step * 10000 for step in range(4, 31, 4)
    ]


def test_a_silent_vehicle_gets_the_same_frame_again_every_half_second() -> None:
    clock = FakeClock()
    vehicle = ScriptedVehicle(clock, silent_sends=3)
    HilRunner(Simulation(Scenario.default()), vehicle, None, 0.0, 1, clock=clock, frame_steps=2).run(max_steps=4)
    assert vehicle.datagrams[0] == vehicle.datagrams[1] == vehicle.datagrams[2] == vehicle.datagrams[3]
    gaps = [later - earlier for earlier, later in zip(vehicle.sent_at_s, vehicle.sent_at_s[1:4])]
    assert gaps == [RESEND_AFTER_S] * 3
    assert len(vehicle.datagrams) == 5 and vehicle.datagrams[4] != vehicle.datagrams[3]
