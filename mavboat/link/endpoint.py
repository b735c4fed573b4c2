"""One MAVLink endpoint: a pymavlink connection string, opened, read without blocking.

Accepted forms: ``udpout:HOST:PORT``, ``udpin:HOST:PORT``, ``tcpin:HOST:PORT``,
``tcp:HOST:PORT``, the ``scheme://host:port`` spelling MAVSDK uses, and a serial
device as ``/dev/ttyUSB0`` or ``/dev/ttyUSB0,57600`` (57600 baud by default).
"""

from __future__ import annotations

import errno
import ipaddress
import logging
from dataclasses import dataclass, field

from mavboat.link.wire import FrameEncoder
from mavboat.mavlink import DIALECT, mavlink, mavutil

logger = logging.getLogger(__name__)

_NETWORK_SCHEMES = ("udpout", "udpin", "udp", "tcpin", "tcp", "udpbcast")
DEFAULT_SERIAL_BAUD = 57600
MESSAGES_PER_RECEIVE = 16
"""Upper bound on one drain (the router reads again while its time budget lasts; the rest waits)."""
# Frames held for one write are sent once they reach this many bytes: a datagram stays
# within one Ethernet or Wi-Fi frame (1500 bytes less the IP and UDP headers).
MAX_WRITE_BYTES = 1400


class LinkError(Exception):
    """An endpoint that cannot be opened; the message names the endpoint and why."""


def normalise_url(url: str) -> str:
    """Return the pymavlink spelling of ``url`` (``udpin://h:p`` becomes ``udpin:h:p``)."""
    url = url.strip()
    for scheme in _NETWORK_SCHEMES:
        prefix = scheme + "://"
        if url.startswith(prefix):
            return scheme + ":" + url[len(prefix):]
    return url


def is_serial_url(url: str) -> bool:
    """True for a serial device: an absolute path (``/dev/ttyUSB0``, a ``/dev/serial/by-id`` link) or ``COMn``."""
    return url.startswith("/") or url.upper().startswith("COM")


def _check_url(url: str, allow_any_port: bool = False) -> tuple[str, int | None]:
    """Validate ``url``; return (device, baud) where baud is set for serial ports."""
    scheme, _, rest = url.partition(":")
    if scheme in _NETWORK_SCHEMES:
        host, _, port = rest.rpartition(":")
        lowest = 0 if allow_any_port else 1
        if not host or not port.isdigit() or not lowest <= int(port) < 65536:
            raise LinkError(f"{url}: expected {scheme}:HOST:PORT with a port 1-65535")
        return url, None
    if is_serial_url(url):
        device, _, baud = url.partition(",")
        if baud and not baud.isdigit():
            raise LinkError(f"{url}: baud rate must be a whole number")
        return device, int(baud) if baud else DEFAULT_SERIAL_BAUD
    raise LinkError(
        f"{url}: not a connection string (use udpout:HOST:PORT, udpin:HOST:PORT, "
        "tcpin:HOST:PORT or a serial device such as /dev/ttyUSB0,57600)"
    )


def _is_loopback_host(host: str) -> bool:
    """True for 127.0.0.0/8 and ::1 (written as addresses, or as localhost)."""
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _keep_nothing(msg: mavlink.MAVLink_message) -> None:
    """What the vehicle's links remember of a message after parsing it: nothing."""


@dataclass
class LinkStats:
    """Counters a link keeps for SYS_STATUS and for the logs."""

    received: int = 0
    sent: int = 0
    bad: int = 0


@dataclass
class Endpoint:
    """An open MAVLink connection with its own sequence numbers and stream rates.

    Frames to send are queued (``queue``) and written together (``flush``): the vehicle
    sends what one loop pass produced in one write, so one datagram on UDP, as ArduPilot
    does; every MAVLink parser takes several frames from one datagram.
    """

    url: str
    conn: mavutil.mavfile
    index: int
    encoder: FrameEncoder
    stats: LinkStats = field(default_factory=LinkStats)
    # message name -> interval in seconds (0 disables) as asked by this link's ground station
    stream_intervals_s: dict[str, float] = field(default_factory=dict)
    backlog: bool = False
    """True when the last ``receive`` stopped at its limit: more may be waiting."""
    _outbox: bytearray = field(default_factory=bytearray, repr=False)

    def __post_init__(self) -> None:
        # pymavlink's per-sender bookkeeping (the last message of every type from every system
        # id, a sequence count per system and component) is read by nothing in mavboat, and a
        # flood of made-up ids grew it to tens of megabytes: whole seconds of garbage collection.
        self.conn.post_message = _keep_nothing

    @classmethod
    def open(cls, url: str, sysid: int, compid: int, index: int, allow_any_port: bool = False) -> "Endpoint":
        """Open ``url``; raise LinkError naming the problem (bad string, port in use, no device).

        ``allow_any_port`` admits port 0 (the system picks a free one), for internal links.
        """
        url = normalise_url(url)
        device, baud = _check_url(url, allow_any_port)
        try:
            if baud is None:
                conn = mavutil.mavlink_connection(
                    device, source_system=sysid, source_component=compid, dialect=DIALECT
                )
            else:
                conn = mavutil.mavlink_connection(
                    device, baud=baud, source_system=sysid, source_component=compid, dialect=DIALECT
                )
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise LinkError(f"{url}: port already in use") from None
            if exc.errno == errno.EADDRNOTAVAIL:
                raise LinkError(f"{url}: address not available on this machine") from None
            raise LinkError(f"{url}: {exc.strerror or exc}") from None
        except Exception as exc:  # pyserial and socket.gaierror land here
            raise LinkError(f"{url}: {exc}") from None
        conn.mav.robust_parsing = True
        host = url.split(":")[1] if url.startswith("udpout:") else ""  # a serial device has no host
        if host and _is_loopback_host(host):
            try:  # bound to loopback, only this machine can answer on it
                conn.port.bind((host, 0))
            except OSError as exc:
                logger.debug("%s: not bound to loopback: %s", url, exc)
        return cls(url=url, conn=conn, index=index, encoder=FrameEncoder(sysid, compid))

    @property
    def is_loopback(self) -> bool:
        """True when only this machine can reach the link: its socket is bound to 127.0.0.1 or ::1."""
        sock = getattr(self.conn, "port", None)
        try:
            return sock is not None and _is_loopback_host(sock.getsockname()[0])
        except (OSError, AttributeError, TypeError, IndexError):
            return False

    @property
    def fd(self) -> int | None:
        """File descriptor to wait on, when the connection has one."""
        fd = getattr(self.conn, "fd", None)
        return fd if isinstance(fd, int) and fd >= 0 else None

    @property
    def local_port(self) -> int | None:
        """The UDP/TCP port this end is bound to, when it is bound."""
        sock = getattr(self.conn, "port", None)
        try:
            return sock.getsockname()[1] if sock is not None else None
        except (OSError, AttributeError, TypeError, IndexError):
            return None

    def queue(self, frame: bytes) -> None:
        """Hold ``frame`` (one whole MAVLink frame) for the next write."""
        outbox = self._outbox
        if len(outbox) + len(frame) > MAX_WRITE_BYTES:
            self.flush()
        outbox += frame
        self.stats.sent += 1

    def flush(self) -> None:
        """Write the queued frames, if any."""
        if not self._outbox:
            return
        data = bytes(self._outbox)
        self._outbox.clear()
        try:
            self.conn.write(data)
        except OSError as exc:
            # A ground station that went away (ECONNREFUSED on UDP) must not stop the boat.
            logger.debug("send on %s failed: %s", self.url, exc)

    def receive(self, limit: int = MESSAGES_PER_RECEIVE) -> list[mavlink.MAVLink_message]:
        """The messages waiting on the link, up to ``limit``, without blocking; malformed bytes are counted, not raised.

        Each undecodable run and each message counts against ``limit``; ``backlog`` says
        whether the drain stopped at it (more may be waiting, already read from the socket).
        """
        messages = []
        self.backlog = True
        for _ in range(limit):
            try:
                msg = self.conn.recv_msg()
            except OSError as exc:
                logger.debug("receive on %s failed: %s", self.url, exc)
                self.backlog = False
                break
            except Exception as exc:  # a decoder fault on hostile input must not end the loop
                self.stats.bad += 1
                logger.debug("undecodable data on %s: %s", self.url, exc)
                continue
            if msg is None:
                self.backlog = False
                break
            if msg.get_type() == "BAD_DATA":
                self.stats.bad += 1
                continue
            self.stats.received += 1
            messages.append(msg)
        return messages

    def close(self) -> None:
        """Send what is queued, then release the socket or port."""
        try:
            self.flush()
            self.conn.close()
        except Exception:  # closing a half-open serial port can raise; nothing to keep
            pass
