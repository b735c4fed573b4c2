"""The hardware file: a good one read, each mistake named by file and key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mavboat.hal.config import ConfigError, load_config

GOOD = """
[gps]
port = "/dev/serial/by-id/gps"
baud = 38400
protocol = "ubx"
latency_s = 0.05
antenna_offset_m = [0.3, 0.0, -0.5]
[io]
port = "/dev/ttyACM0"
baud = 115200
imu_rotation_deg = [0, 0, 180]
[[link]]
url = "serial:/dev/ttyUSB0:57600"
[[link]]
url = "udpout:127.0.0.1:14550"
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "boat.toml"
    path.write_text(text)
    return path


def test_a_good_file(tmp_path: Path) -> None:
    config = load_config(write(tmp_path, GOOD))
    assert config.gps.protocol == "ubx" and config.gps.baud == 38400 and config.gps.latency_s == 0.05
    assert config.io.imu_rotation_rad[2] == pytest.approx(math.pi)
    assert config.links == ("/dev/ttyUSB0,57600", "udpout:127.0.0.1:14550")


@pytest.mark.parametrize("change, key", [
    (('baud = 38400', 'baud = 38000'), "gps.baud"),
    (('protocol = "ubx"', 'protocol = "sirf"'), "gps.protocol"),
    (('port = "/dev/ttyACM0"\n', ''), "io.port"),
    (('latency_s = 0.05', 'latency_s = 5'), "gps.latency_s"),
    (('imu_rotation_deg = [0, 0, 180]', 'imu_rotation_deg = [0, 180]'), "io.imu_rotation_deg"),
    (('[[link]]\nurl = "udpout:127.0.0.1:14550"', '[[link]]\nuri = "x"'), "link[1].uri"),
    (('url = "serial:/dev/ttyUSB0:57600"', 'url = "/dev/ttyACM0,57600"'), "link[0].url"),
])
def test_each_mistake_names_file_and_key(tmp_path: Path, change: tuple[str, str], key: str) -> None:
    path = write(tmp_path, GOOD.replace(*change, 1))
    with pytest.raises(ConfigError) as error:
        load_config(path)
    assert str(error.value).startswith(f"{path}: {key}:")


def test_missing_file_and_bad_toml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(write(tmp_path, "[gps\n"))
