"""``mavboat tune LOG`` on a made-up tuning run with known answers, from the record and from disk."""

import dataclasses
import os

import numpy as np
import pytest

from mavboat import cli
from mavboat.logs.state_columns import STATE_COLUMNS
from mavboat.logs.state_log import StateLogWriter
from mavboat.modes.base import ModeNumber
from mavboat.params import parse_param_text
from mavboat.tuning.analysis import TuningError, tune_record
from mavboat.tuning.gains import heading_gains
from tests.tuning.synthetic import K_PER_U, SPEED_PER_THROTTLE, T_TIMES_U, ZERO_THROTTLE, synthetic_record

CRUISE = 1.67
NEEDED = ("time_s", "mode", "armed", "out_rudder", "out_throttle", "est_yaw_rate_rad_s", "est_vel_north_m_s",
          "est_vel_east_m_s", "est_yaw_rad", "batt_voltage_v")


def test_the_made_up_hull_is_recovered():
    result = tune_record(synthetic_record(), CRUISE)
    assert len(result.yaw_fits) == 3 and len(result.speed_points) == 7 and result.rejected == ()
    for fit in result.yaw_fits:
        assert fit.gain_per_s == pytest.approx(K_PER_U * fit.speed_m_s, rel=0.05)
        assert fit.time_constant_s == pytest.approx(T_TIMES_U / fit.speed_m_s, rel=0.1)
        assert fit.offset_rad_s == pytest.approx(0.004, abs=0.002)
    for point in result.speed_points:
        assert point.speed_m_s == pytest.approx(SPEED_PER_THROTTLE * (point.throttle - ZERO_THROTTLE), abs=0.03)
    params = result.gains.params()
    assert params["SPEED_THR_MIN"] == pytest.approx(100 * ZERO_THROTTLE, abs=0.5)
    assert params["CRUISE_THROTTLE"] == pytest.approx(100 * (ZERO_THROTTLE + CRUISE / SPEED_PER_THROTTLE), abs=0.5)
    assert "MOT_BAT_VOLT_MAX" not in params  # no voltage in the log: the map's voltage is unknown
    expected = heading_gains(K_PER_U * CRUISE, T_TIMES_U / CRUISE)
    assert result.cruise_gain_per_s == pytest.approx(K_PER_U * CRUISE, rel=0.05)
    assert params["STR_ANG_P"] == pytest.approx(expected.kp, rel=0.15)
    assert params["STR_RATE_D"] == pytest.approx(expected.kd, abs=0.03)


def test_the_map_is_made_at_the_voltage_of_the_straight_runs():
    """The made-up pack sags 0.2 V per unit of throttle: the median over the runs at 20..80 % is 0.1 V below."""
    params = tune_record(synthetic_record(voltage_v=24.0), CRUISE).gains.params()
    assert params["MOT_BAT_VOLT_MAX"] == pytest.approx(23.9)


def test_a_yaw_record_drowned_in_noise_is_rejected_with_its_reason():
    with pytest.raises(TuningError, match="no usable yaw record") as error:
        tune_record(synthetic_record(yaw_noise=0.5), CRUISE)
    assert "fit explains" in str(error.value)


def write_state_log(folder, record) -> None:
    """The record as the vehicle logs it: the columns tune reads (heading north, so velocity north = speed)."""
    columns = [c for c in STATE_COLUMNS if c.name in NEEDED]
    values = {"time_s": record.time_s, "mode": record.mode, "armed": record.armed, "out_rudder": record.rudder,
              "out_throttle": record.throttle, "est_yaw_rate_rad_s": record.yaw_rate_rad_s,
              "est_vel_north_m_s": record.speed_m_s, "est_vel_east_m_s": np.zeros(len(record.time_s)),
              "est_yaw_rad": np.zeros(len(record.time_s)), "batt_voltage_v": record.battery_voltage_v}
    writer = StateLogWriter(folder, columns, {"test": "tune"})
    for row in zip(*(values[c.name] for c in columns)):
        writer.append(list(row))
    writer.close()


def test_the_command_prints_and_writes_a_param_file_atomically(tmp_path, capsys, monkeypatch):
    run = tmp_path / "run"
    run.mkdir()
    write_state_log(run, synthetic_record(voltage_v=25.0))
    assert cli.main(["tune", str(run), "--write"]) == 0
    printed = capsys.readouterr().out
    assert "3 records" in printed and "7 straight runs" in printed and "STR_ANG_P" in printed
    values, problems = parse_param_text((run / "tune.param").read_text(), "tune.param")
    assert problems == []
    assert set(values) == {"STR_ANG_P", "STR_ANG_I", "STR_RATE_D", "STR_NOMOTO_K", "CRUISE_SPEED",
                           "CRUISE_THROTTLE", "SPEED_THR_MIN", "MOT_BAT_VOLT_MAX"}
    assert values["CRUISE_THROTTLE"] == pytest.approx(100 * (ZERO_THROTTLE + CRUISE / SPEED_PER_THROTTLE), abs=0.5)
    # A crash while writing (here: the rename fails) leaves the old file whole and no temporary behind.
    target = tmp_path / "mine.param"
    target.write_text("STR_ANG_P 0.5\n")

    def fail(*args):
        raise OSError("disk pulled")

    monkeypatch.setattr(os, "replace", fail)
    assert cli.main(["tune", str(run), "--write", str(target)]) == 2
    monkeypatch.undo()
    assert "disk pulled" in capsys.readouterr().err
    assert target.read_text() == "STR_ANG_P 0.5\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.param", "run"]


def test_a_log_without_a_tuning_run_is_refused_clearly(tmp_path, capsys):
    record = synthetic_record()
    auto = tmp_path / "auto"
    auto.mkdir()
    write_state_log(auto, dataclasses.replace(record, mode=np.full(len(record.time_s), float(ModeNumber.AUTO))))
    assert cli.main(["tune", str(auto)]) == 2
    assert "no throttle held steady while armed in MANUAL" in capsys.readouterr().err
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "state-001.statelog").write_bytes(b"not a state log at all")
    assert cli.main(["tune", str(broken)]) == 2
    assert "mavboat: error:" in capsys.readouterr().err
    assert cli.main(["tune", str(tmp_path / "nowhere")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert cli.main(["tune"]) == 2
    assert "either LOG" in capsys.readouterr().err
