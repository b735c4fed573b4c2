"""The boat's hardware file (``boat.toml``): which ports, at which rates, mounted how.

Read with the standard library's tomllib and checked in full before anything opens: every
problem is one line naming the file, the key and what is wrong with it.

    [gps]
    port = "/dev/serial/by-id/usb-u-blox..."   # a symlink is followed again on each reconnect
    baud = 38400
    protocol = "nmea"                          # or "ubx"
    latency_s = 0.0                            # fix time = arrival time - latency (serial path)
    antenna_offset_m = [0.3, 0.0, -0.5]        # forward, starboard, down of the IMU

    [io]
    port = "/dev/ttyACM0"
    baud = 115200
    imu_rotation_deg = [0, 0, 180]             # roll, pitch, yaw of the board in the hull

    [[link]]
    url = "/dev/ttyUSB0,57600"                 # any pymavlink connection string, repeatable
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

GPS_PROTOCOLS = ("nmea", "ubx")
STANDARD_BAUDS = (4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
SERIAL_PREFIX = "serial:"
DEFAULT_GPS_LATENCY_S = 0.0
MAX_GPS_LATENCY_S = 1.0
MAX_ANTENNA_OFFSET_M = 20.0


class ConfigError(Exception):
    """A hardware file that cannot be used; the message names the file, the key and the problem."""


@dataclass(frozen=True)
class GpsConfig:
    """The GNSS receiver's port, framing and timing."""

    port: Path
    baud: int
    protocol: str
    latency_s: float = DEFAULT_GPS_LATENCY_S
    antenna_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Antenna position from the IMU in body axes (forward, starboard, down)."""


@dataclass(frozen=True)
class IoConfig:
    """The IO board's port and how its IMU sits in the hull."""

    port: Path
    baud: int
    imu_rotation_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Roll, pitch, yaw (applied in that order, intrinsic Z-Y-X) from the board's axes to the boat's."""


@dataclass(frozen=True)
class BoatConfig:
    """Everything ``mavboat run`` needs to know about the hardware."""

    path: Path
    gps: GpsConfig
    io: IoConfig
    links: tuple[str, ...]


def load_config(path: Path) -> BoatConfig:
    """Read and check ``path``; ConfigError naming the file and key on any problem."""
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    return parse_config(data, path)


def parse_config(data: dict[str, Any], path: Path) -> BoatConfig:
    """Check the parsed TOML ``data`` of ``path``."""
    reader = _Reader(path)
    reader.only(data, "", ("gps", "io", "link"))
    gps = reader.table(data, "gps")
    reader.only(gps, "gps", ("port", "baud", "protocol", "latency_s", "antenna_offset_m"))
    protocol = reader.text(gps, "gps.protocol", default="nmea")
    if protocol not in GPS_PROTOCOLS:
        reader.fail("gps.protocol", f"{protocol!r} is not one of {', '.join(GPS_PROTOCOLS)}")
    latency = reader.number(gps, "gps.latency_s", default=DEFAULT_GPS_LATENCY_S)
    if not 0.0 <= latency <= MAX_GPS_LATENCY_S:
        reader.fail("gps.latency_s", f"{latency} s is outside 0..{MAX_GPS_LATENCY_S}")
    offset = reader.vector(gps, "gps.antenna_offset_m", (0.0, 0.0, 0.0))
    if any(abs(v) > MAX_ANTENNA_OFFSET_M for v in offset):
        reader.fail("gps.antenna_offset_m", f"{list(offset)} m: more than {MAX_ANTENNA_OFFSET_M} m from the IMU")
    gps_config = GpsConfig(reader.port(gps, "gps.port"), reader.baud(gps, "gps.baud"), protocol, latency, offset)

    io = reader.table(data, "io")
    reader.only(io, "io", ("port", "baud", "imu_rotation_deg"))
    rotation_deg = reader.vector(io, "io.imu_rotation_deg", (0.0, 0.0, 0.0))
    if any(abs(v) > 360.0 for v in rotation_deg):
        reader.fail("io.imu_rotation_deg", f"{list(rotation_deg)}: angles are degrees within -360..360")
    rotation = tuple(math.radians(v) for v in rotation_deg)
    io_config = IoConfig(reader.port(io, "io.port"), reader.baud(io, "io.baud"), rotation)  # type: ignore[arg-type]

    links = data.get("link", [])
    if not isinstance(links, list) or not all(isinstance(link, dict) for link in links):
        reader.fail("link", "must be [[link]] tables, each with a url")
    urls = []
    for index, link in enumerate(links):
        key = f"link[{index}]"
        reader.only(link, key, ("url",))
        urls.append(link_url(reader.text(link, f"{key}.url")))
    ports = {"gps.port": gps_config.port, "io.port": io_config.port}
    if gps_config.port == io_config.port:
        reader.fail("io.port", f"{io_config.port} is also gps.port")
    for index, url in enumerate(urls):
        device = url.partition(",")[0]
        for key, port in ports.items():
            if device == str(port):
                reader.fail(f"link[{index}].url", f"{device} is also {key}")
    return BoatConfig(path, gps_config, io_config, tuple(urls))


def link_url(url: str) -> str:
    """A pymavlink connection string; ``serial:DEVICE:BAUD`` becomes pymavlink's ``DEVICE,BAUD``."""
    if url.startswith(SERIAL_PREFIX):
        device, _, baud = url[len(SERIAL_PREFIX):].rpartition(":")
        return f"{device},{baud}" if device and baud.isdigit() else url[len(SERIAL_PREFIX):]
    return url


class _Reader:
    """Typed look-ups in one file's tables, failing with the file and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, problem: str) -> None:
        raise ConfigError(f"{self.path}: {key}: {problem}")

    def only(self, table: dict[str, Any], name: str, allowed: tuple[str, ...]) -> None:
        for key in table:
            if key not in allowed:
                where = f"{name}.{key}" if name else key
                self.fail(where, f"unknown key (known: {', '.join(allowed)})")

    def table(self, data: dict[str, Any], key: str) -> dict[str, Any]:
        value = data.get(key)
        if value is None:
            self.fail(f"[{key}]", "missing table")
        if not isinstance(value, dict):
            self.fail(key, "must be a table")
        return value

    def text(self, table: dict[str, Any], key: str, default: str | None = None) -> str:
        value = table.get(key.rpartition(".")[2], default)
        if value is None:
            self.fail(key, "missing")
        if not isinstance(value, str) or not value.strip():
            self.fail(key, f"{value!r} must be a non-empty string")
        return value.strip()

    def number(self, table: dict[str, Any], key: str, default: float) -> float:
        value = table.get(key.rpartition(".")[2], default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"{value!r} must be a finite number")
        return float(value)

    def vector(self, table: dict[str, Any], key: str, default: tuple[float, float, float]) -> tuple[float, float, float]:
        value = table.get(key.rpartition(".")[2], list(default))
        if (not isinstance(value, list) or len(value) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)):
            self.fail(key, f"{value!r} must be three finite numbers")
        return (float(value[0]), float(value[1]), float(value[2]))

    def port(self, table: dict[str, Any], key: str) -> Path:
        text = self.text(table, key)
        if not text.startswith("/"):
            self.fail(key, f"{text!r} must be an absolute device path such as /dev/ttyUSB0")
        return Path(text)

    def baud(self, table: dict[str, Any], key: str) -> int:
        value = table.get(key.rpartition(".")[2])
        if value is None:
            self.fail(key, "missing")
        if isinstance(value, bool) or not isinstance(value, int) or value not in STANDARD_BAUDS:
            self.fail(key, f"{value!r} is not a standard baud rate ({', '.join(map(str, STANDARD_BAUDS))})")
        return value
