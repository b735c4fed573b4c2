"""Radio budgets: a 57.6 kbaud link's streams held within its byte rate; RADIO_STATUS and the queue slow them."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from mavboat.link.budget import LinkBudget, TELEMETRY_SHARE, frame_bytes, serial_baud
from mavboat.services.telemetry import DEFAULT_INTERVALS_S

NAMES = tuple(DEFAULT_INTERVALS_S)


@dataclass
class FakeEndpoint:
    url: str = "/dev/ttyUSB0,57600"
    fd: int | None = None
    stream_intervals_s: dict = field(default_factory=dict)


def test_the_defaults_fit_a_57600_radio_unstretched() -> None:
    budget = LinkBudget(FakeEndpoint(), 57600, NAMES, DEFAULT_INTERVALS_S)
    budget.update(0.0)
    assert budget.demand_bytes_s() < budget.capacity_bytes_s
    assert budget.factor() == 1.0


def test_a_greedy_ground_station_is_stretched_to_the_budget() -> None:
    ep = FakeEndpoint()
    budget = LinkBudget(ep, 57600, NAMES, DEFAULT_INTERVALS_S)
    for name in NAMES:
        ep.stream_intervals_s[name] = 0.02  # 50 Hz of everything, as asked
    budget.update(0.0)
    carried = sum(frame_bytes(n) / ep.stream_intervals_s[n] for n in NAMES)
    assert carried == pytest.approx(57600 / 10 * TELEMETRY_SHARE)
    assert ep.stream_intervals_s.asked_s("ATTITUDE") == 0.02, "the request itself is kept"


def test_radio_status_backs_off_and_recovers() -> None:
    budget = LinkBudget(FakeEndpoint(), 57600, NAMES, DEFAULT_INTERVALS_S)
    budget.on_radio_status(10, 0.0)
    budget.on_radio_status(10, 1.0)
    assert budget.factor() == pytest.approx(2.25)
    for second in range(2, 20):
        budget.on_radio_status(95, float(second))
    assert budget.factor() == 1.0


def test_serial_baud_of_urls() -> None:
    assert serial_baud("/dev/ttyUSB0,115200") == 115200
    assert serial_baud("/dev/serial/by-id/radio") == 57600
    assert serial_baud("udpout:127.0.0.1:14550") is None


def test_without_radio_status_the_serial_queue_backs_off(monkeypatch: pytest.MonkeyPatch) -> None:
    queued = {"bytes": 5000}
    monkeypatch.setattr("mavboat.link.budget.queued_bytes", lambda fd: queued["bytes"])
    budget = LinkBudget(FakeEndpoint(fd=7), 57600, NAMES, DEFAULT_INTERVALS_S)
    budget.update(0.0)
    budget.update(1.0)
    assert budget.factor() == pytest.approx(2.25), "an XBee's queue a second deep: slower"
    queued["bytes"] = 0
    for second in range(2, 20):
        budget.update(float(second))
    assert budget.factor() == 1.0
    budget.on_radio_status(10, 20.0)
    queued["bytes"] = 0
    budget.update(21.0)
    assert budget.factor() == pytest.approx(1.5), "a radio that reports is believed over the queue"
