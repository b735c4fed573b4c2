"""Battery sag and capacity; RC receiver channels, events and link loss."""

import dataclasses
import math

import pytest

from sitl.battery import Battery, BatteryParams, cell_open_circuit_voltage_v
from sitl.rc import RcEvent, RcParams, RcReceiver
from sitl.scenario import Scenario
from sitl.simulation import Simulation

PACK = BatteryParams()


def test_open_circuit_voltage_spans_full_to_empty_and_never_rises_as_charge_falls() -> None:
    assert cell_open_circuit_voltage_v(1.0) == 4.20
    assert cell_open_circuit_voltage_v(0.0) == 3.27
    assert cell_open_circuit_voltage_v(0.55) == pytest.approx(0.5 * (3.84 + 3.87))
    charges = [i / 200 for i in range(201)]
    volts = [cell_open_circuit_voltage_v(c) for c in charges]
    assert all(later >= earlier for earlier, later in zip(volts, volts[1:]))
    assert cell_open_circuit_voltage_v(1.5) == 4.20 and cell_open_circuit_voltage_v(-1.0) == 3.27


def test_voltage_sags_by_current_times_internal_resistance() -> None:
    battery = Battery(PACK, 0.8)
    rest = battery.voltage_v
    assert rest == pytest.approx(6 * 4.02)
    battery.step(20.0, 0.01)
    assert rest - battery.voltage_v == pytest.approx(20.0 * PACK.internal_resistance_ohm, rel=1e-3)


def test_capacity_is_used_up_by_coulomb_counting() -> None:
    battery = Battery(PACK, 1.0)
    for _ in range(1800):
        battery.step(6.0, 1.0)  # 6 A for half an hour: half of 6000 mAh
    half = battery.reading()
    assert half.consumed_mah == pytest.approx(3000.0)
    assert half.remaining == pytest.approx(0.5)
    assert half.voltage_v == pytest.approx(6 * 3.84 - 6.0 * PACK.internal_resistance_ohm, rel=1e-3)
    for _ in range(1800):
        battery.step(6.0, 1.0)
    empty = battery.reading()
    assert empty.remaining == pytest.approx(0.0, abs=1e-9)
    assert empty.consumed_mah == pytest.approx(6000.0)
    mean_volts = empty.energy_consumed_j / (6.0 * 3600.0)
    assert 6 * 3.27 < mean_volts < 6 * 4.2


def test_initial_charge_outside_zero_to_one_is_refused() -> None:
    with pytest.raises(ValueError, match="initial charge"):
        Battery(PACK, 1.2)


def test_simulated_battery_sags_under_full_throttle_and_recovers() -> None:
    sim = Simulation(Scenario.default())
    resting = sim.battery().voltage_v
    for _ in range(500):
        sim.step(0.0, 1.0)
    loaded = sim.battery()
    assert loaded.current_a > 5.0
    assert resting - loaded.voltage_v == pytest.approx(loaded.current_a * PACK.internal_resistance_ohm, abs=0.02)
    for _ in range(300):
        sim.step(0.0, 0.0)
    assert sim.battery().voltage_v > loaded.voltage_v
    assert sim.battery().consumed_mah > 0.0 and sim.battery().remaining < 1.0


def test_rc_starts_centred_and_applies_events_at_their_times() -> None:
    events = (RcEvent(at_s=1.0, channels=((1, 1700), (3, 1900))), RcEvent(at_s=2.0, channels=((1, 1400),)))
    receiver = RcReceiver(RcParams(events=events))
    start = receiver.reading(0.0)
    assert start is not None and start.channels_us == (1500,) * 12 and 0 <= start.rssi <= 254
    assert receiver.reading(0.99).channels_us[:3] == (1500, 1500, 1500)
    assert receiver.reading(1.0).channels_us[:3] == (1700, 1500, 1900)
    assert receiver.reading(2.5).channels_us[:3] == (1400, 1500, 1900)


def test_rc_absent_or_lost_gives_no_reading() -> None:
    assert RcReceiver(RcParams(present=False)).reading(0.0) is None
    lost = RcReceiver(RcParams(lost_after_s=3.0))
    assert lost.reading(2.99) is not None and lost.reading(3.0) is None


def test_simulation_rc_follows_the_scenario_clock() -> None:
    rc = RcParams(lost_after_s=0.05, events=(RcEvent(at_s=0.02, channels=((3, 2000),)),))
    sim = Simulation(dataclasses.replace(Scenario.default(), rc=rc))
    seen = []
    for _ in range(6):
        reading = sim.rc()
        seen.append(None if reading is None else reading.channels_us[2])
        sim.step(0.0, 0.0)
    assert seen == [1500, 1500, 2000, 2000, 2000, None]
    assert math.isclose(sim.time_s, 0.06)
