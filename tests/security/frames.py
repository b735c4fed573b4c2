"""Frames a ground station (honest or not) sends: signed with a key, with a wrong key, MAVLink 1, raw."""

from __future__ import annotations

from pymavlink.dialects.v10 import ardupilotmega as mavlink1

from mavboat.link.signature import timestamp_now
from mavboat.mavlink import mavlink

GCS_SYSID, GCS_COMPID = 255, 190


class Sender:
    """Packs messages as one ground station: unsigned, or signed with ``key`` from ``timestamp``.

    ``follows``: the MAVLink object of the ground station this one speaks as, whose frame
    numbers it continues (a frame numbered as one already sent is dropped as a repeat).
    """

    def __init__(self, key: bytes | None = None, link_id: int = 0, timestamp: int | None = None,
                 sysid: int = GCS_SYSID, compid: int = GCS_COMPID, follows: mavlink.MAVLink | None = None) -> None:
        self.follows = follows
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = link_id
            self.mav.signing.timestamp = timestamp_now() if timestamp is None else timestamp

    def frame(self, msg: mavlink.MAVLink_message) -> bytes:
        """The frame of ``msg`` (the signing timestamp moves on by one per frame)."""
        if self.follows is not None:
            self.mav.seq = self.follows.seq
        frame = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) & 0xFF  # as MAVLink.send numbers its frames
        if self.follows is not None:
            self.follows.seq = self.mav.seq
        return frame


def mavlink1_frame(command: int, *params: float) -> bytes:
    """A MAVLink 1 COMMAND_LONG from a ground station of its own (MAVLink 1 cannot be signed)."""
    mav = mavlink1.MAVLink(None, srcSystem=GCS_SYSID - 1, srcComponent=GCS_COMPID)
    values = list(params) + [0.0] * (7 - len(params))
    return bytes(mavlink1.MAVLink_command_long_message(1, 1, command, 0, *values).pack(mav))


def command_long(command: int, *params: float) -> mavlink.MAVLink_message:
    """COMMAND_LONG to the boat (missing params are 0)."""
    values = list(params) + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(1, 1, command, 0, *values)


def arm() -> mavlink.MAVLink_message:
    """COMPONENT_ARM_DISARM with param1 = 1."""
    return command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)


def set_mode(number: int) -> mavlink.MAVLink_message:
    """DO_SET_MODE to the Rover mode ``number``."""
    return command_long(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)


def setup_signing(key: bytes, timestamp: int | None = None) -> mavlink.MAVLink_message:
    """SETUP_SIGNING to the boat (a zero key clears it)."""
    return mavlink.MAVLink_setup_signing_message(1, 1, list(key), timestamp_now() if timestamp is None else timestamp)
