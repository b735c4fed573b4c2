"""MAVLink frames without pymavlink objects: byte for byte what pymavlink sends, read back robustly."""

import dataclasses
import io
import math

import pytest

import sitl.hil  # noqa: F401  (sets MAVLINK20 before pymavlink is imported)
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.gps import GpsParams
from sitl.hil import TRUTH_PERIOD_STEPS, matching_reply, sensor_payloads, truth_payloads
from sitl.hil_messages import message_from_fields
from sitl.mavlink_wire import Fields, MessageClass, Mavlink2Writer, crc16, frames_in, padded_payload
from sitl.scenario import Scenario
from sitl.simulation import Simulation

CONTROLS = mavlink.MAVLink_hil_actuator_controls_message
CONTROLS_CRC_EXTRAS = {CONTROLS.id: CONTROLS.crc_extra}


def _sent_payloads(steps: int) -> list[tuple[MessageClass, Fields]]:
    """Everything a HIL run sends in `steps` steps, with a GPS outage for the NaN fields."""
    gps = dataclasses.replace(Scenario.default().gps, lost_from_s=1.0, lost_until_s=1.5)
    sim = Simulation(dataclasses.replace(Scenario.default(), gps=gps))
    payloads = []
    for step in range(steps):
        payloads.extend(sensor_payloads(sim))
        sim.step(math.sin(0.05 * step), 0.3 + 0.3 * math.sin(0.01 * step))
        if sim.step_index % TRUTH_PERIOD_STEPS == 0:
            payloads.extend(truth_payloads(sim))
    return payloads


def _pymavlink_sent(payloads: list[tuple[MessageClass, Fields]], system_id: int, component_id: int) -> list[bytes]:
    """The frames pymavlink's MAVLink.send writes for the same messages (it numbers them)."""
    sink = io.BytesIO()
    mav = mavlink.MAVLink(sink, srcSystem=system_id, srcComponent=component_id)
    frames = []
    for message_class, fields in payloads:
        start = sink.tell()
        mav.send(message_from_fields(message_class, fields))
        frames.append(sink.getvalue()[start:])
    return frames


def test_frames_are_pymavlinks_byte_for_byte_for_every_message_sent_with_wrapping_sequence() -> None:
    payloads = _sent_payloads(400)
    assert {message_class.msgname for message_class, _ in payloads} == {
        "HIL_GPS", "HIL_RC_INPUTS_RAW", "BATTERY_STATUS", "HIL_SENSOR", "HIL_STATE_QUATERNION", "SIM_STATE"
    }
    assert len(payloads) > 600, "the sequence number must wrap at least twice"
    writer = Mavlink2Writer(7, 25)
    ours = [writer.frame(message_class, fields) for message_class, fields in payloads]
    assert ours == _pymavlink_sent(payloads, 7, 25)
    assert writer.sequence == len(payloads) % 256


def test_frames_parse_back_with_pymavlink_numbered_from_zero() -> None:
    payloads = _sent_payloads(60)
    writer = Mavlink2Writer(3, 25)
    decoded = mavlink.MAVLink(None).parse_buffer(b"".join(writer.frame(c, f) for c, f in payloads))
    assert [m.get_type() for m in decoded] == [c.msgname for c, _ in payloads]
    assert [m.get_seq() for m in decoded] == [index % 256 for index in range(len(payloads))]
    assert {(m.get_srcSystem(), m.get_srcComponent()) for m in decoded} == {(3, 25)}
    sensor = next(m for m in decoded if m.get_type() == "HIL_SENSOR")
    sensor_fields = next(f for c, f in payloads if c is mavlink.MAVLink_hil_sensor_message)
    assert sensor.time_usec == 0 and sensor.zacc == pytest.approx(sensor_fields[3], rel=1e-6)


@pytest.mark.parametrize(
    "fields, payload_bytes",
    [
        ((0,) * 14, 1),  # all zero: MAVLink 2 keeps one byte
        ((0,) * 13 + (254,), 33),  # only the last byte set: nothing to cut
        ((5,) + (0,) * 13, 1),  # trailing zeros cut back to the first byte
        ((1500,) + (0,) * 13, 2),
    ],
)
def test_trailing_zero_bytes_are_cut_as_pymavlink_cuts_them(fields: Fields, payload_bytes: int) -> None:
    message_class = mavlink.MAVLink_hil_rc_inputs_raw_message
    frame = Mavlink2Writer(1, 25).frame(message_class, fields)
    assert frame == _pymavlink_sent([(message_class, fields)], 1, 25)[0]
    assert frame[1] == payload_bytes and len(frame) == 10 + payload_bytes + 2


def _controls_frame(stamp: int, rudder: float = 0.25, throttle: float = 0.5, seq: int = 0) -> bytes:
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.seq = seq
    return CONTROLS(stamp, [0.0, 0.0, rudder, throttle] + [0.0] * 12, 0, 0).pack(mav)


def test_reader_finds_intact_frames_between_noise() -> None:
    first, second = _controls_frame(10000), _controls_frame(20000, seq=1)
    data = b"\x00\xfd\x09junk" + first + b"\xfe\x05\xfd" + second + b"\xfd\x51"
    frames = frames_in(data, CONTROLS_CRC_EXTRAS)
    assert [message_id for message_id, _, _ in frames] == [CONTROLS.id, CONTROLS.id]
    assert [frame[10:-2] for frame in (first, second)] == [payload for _, payload, _ in frames]
    assert [first, second] == [frame for _, _, frame in frames]


def test_reader_skips_a_bad_checksum_a_cut_frame_an_unknown_id_and_unknown_flags() -> None:
    good = _controls_frame(30000)
    bad_crc = good[:-1] + bytes((good[-1] ^ 0xFF,))
    unknown_flags = bytes((good[0], good[1], 0x02)) + good[3:]
    heartbeat = mavlink.MAVLink_heartbeat_message(0, 0, 0, 0, 0, 3).pack(mavlink.MAVLink(None))
    assert frames_in(bad_crc + unknown_flags + heartbeat + good[:-5], CONTROLS_CRC_EXTRAS) == []
    assert frames_in(bad_crc + good, CONTROLS_CRC_EXTRAS) == [(CONTROLS.id, good[10:-2], good)]


def test_reader_takes_mavlink1_and_signed_frames() -> None:
    message = CONTROLS(40000, [0.0, 0.0, -0.5, 0.75] + [0.0] * 12, 0, 0)
    version1 = message.pack(mavlink.MAVLink(None, 1, 1), force_mavlink1=True)
    signer = mavlink.MAVLink(None, 1, 1)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.sign_outgoing = True
    signed = message.pack(signer)
    assert signed[2] & 0x01 and len(signed) == 10 + signed[1] + 2 + 13
    frames = frames_in(version1 + signed, CONTROLS_CRC_EXTRAS)
    assert [frame for _, _, frame in frames] == [version1, signed]
    for _, payload, _ in frames:
        assert CONTROLS.unpacker.unpack(padded_payload(CONTROLS, payload))[:6] == (40000, 0, 0.0, 0.0, -0.5, 0.75)


def test_matching_reply_takes_the_frame_with_the_stamp_and_restores_cut_zeros() -> None:
    wanted = _controls_frame(20000, rudder=-0.125, throttle=0.0)
    datagram = _controls_frame(10000, rudder=0.9) + wanted
    assert wanted[1] < CONTROLS.unpacker.size  # a cut payload
    controls, frame = matching_reply(datagram, 20000)
    assert len(controls) == 16 and frame == wanted
    assert controls[2:4] == (-0.125, 0.0) and set(controls[4:]) == {0.0}
    assert matching_reply(datagram, 30000) is None


def test_crc16_is_the_mavlink_x25_checksum() -> None:
    assert crc16(b"123456789") == 0x6F91  # CRC-16/MCRF4XX check value
