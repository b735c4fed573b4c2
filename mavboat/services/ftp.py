"""MAVFTP: a quick NAK for every request, so that MAVProxy falls back to PARAM_REQUEST_LIST at once.

MAVProxy first asks for ``@PARAM/param.pck`` over FTP; a vehicle that stays silent costs
it about ten seconds before the fallback. mavboat has no file system to serve yet.
"""

from __future__ import annotations

from mavboat.link.endpoint import Endpoint
from mavboat.link.router import Router
from mavboat.mavlink import mavlink

_OPCODE_NAK = 129
_ERROR_UNKNOWN_COMMAND = 7
_HEADER = 12


def nak_payload(request: bytes) -> bytes:
    """The FTP payload answering ``request`` with NAK / UnknownCommand."""
    request = bytes(request).ljust(_HEADER, b"\0")
    seq = (request[0] | request[1] << 8) + 1
    reply = bytearray(251)
    reply[0] = seq & 0xFF
    reply[1] = (seq >> 8) & 0xFF
    reply[2] = request[2]  # session
    reply[3] = _OPCODE_NAK
    reply[4] = 1  # size of data
    reply[5] = request[3]  # the opcode refused
    reply[_HEADER] = _ERROR_UNKNOWN_COMMAND
    return bytes(reply)


class FtpNak:
    """Answers FILE_TRANSFER_PROTOCOL addressed to us with a NAK."""

    def __init__(self, router: Router) -> None:
        self._router = router
        router.subscribe("FILE_TRANSFER_PROTOCOL", self._handle)

    def _handle(self, ep: Endpoint, msg: mavlink.MAVLink_message) -> None:
        if not self._router.is_for_us(msg):
            return
        reply = mavlink.MAVLink_file_transfer_protocol_message(
            0, msg.get_srcSystem(), msg.get_srcComponent(), list(nak_payload(bytes(msg.payload)))
        )
        self._router.send(ep, reply)
