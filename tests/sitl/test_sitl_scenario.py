"""Scenario files: the shipped ones load; every kind of mistake names its key."""

import math
import tomllib
from pathlib import Path

import pytest

from sitl.scenario import DEFAULT_SCENARIO_PATH, SCENARIO_DIR, Scenario, ScenarioError, load_scenario, parse_scenario


@pytest.mark.parametrize("path", sorted(SCENARIO_DIR.glob("*.toml")), ids=lambda path: path.name)
def test_shipped_scenarios_load(path: Path) -> None:
    scenario = load_scenario(path)
    assert -90.0 < scenario.start.lat_deg < 90.0


def test_default_is_calm_at_the_seed_home() -> None:
    scenario = Scenario.default()
    assert scenario == load_scenario(DEFAULT_SCENARIO_PATH)
    assert (scenario.start.lat_deg, scenario.start.lon_deg) == (43.936445, 11.465400)
    assert scenario.current.speed_m_s == 0.0 and scenario.wind.speed_m_s == 0.0
    assert scenario.mag.hard_iron_t == (0.0, 0.0, 0.0) and scenario.rc.present


def test_units_are_converted_to_si() -> None:
    scenario = load_scenario(SCENARIO_DIR / "current_and_wind.toml")
    assert scenario.current.speed_m_s == 0.2
    assert scenario.current.toward_rad == pytest.approx(math.radians(70.0))
    assert scenario.wind.from_rad == pytest.approx(math.radians(-45.0))
    assert scenario.start.heading_rad == pytest.approx(math.pi / 2)
    assert scenario.mag.hard_iron_t == pytest.approx((120e-7, -80e-7, 250e-7))
    assert scenario.imu.gyro_bias_rad_s == pytest.approx(tuple(math.radians(d) for d in (0.4, -0.5, 0.5)))
    assert scenario.battery_charge == 0.6


def test_missing_keys_take_defaults_and_rc_events_parse() -> None:
    text = "[rc]\nlost_after_s = 30\n[[rc.events]]\nat_s = 5.0\nchannels = { 1 = 1600, 3 = 1800 }\n"
    scenario = parse_scenario(tomllib.loads(text))
    assert scenario.seed == 0 and scenario.gps.latency_s == 0.15
    assert scenario.rc.lost_after_s == 30.0
    assert scenario.rc.events[0].at_s == 5.0 and scenario.rc.events[0].channels == ((1, 1600), (3, 1800))


@pytest.mark.parametrize(
    "text, where, problem",
    [
        ("[boat]\nlength_m = 1.0\n", "[boat]", "unknown section"),
        ("[wind]\nspeed = 3.0\n", "[wind] speed", "unknown key"),
        ("colour = 'red'\n", "colour", "unknown key"),
        ("seed = 'one'\n", "seed", "must be an integer"),
        ("seed = -1\n", "seed", "within 0"),
        ("[current]\nspeed_m_s = -0.1\n", "[current] speed_m_s", "within 0.0..5.0"),
        ("[wind]\nspeed_m_s = 'fast'\n", "[wind] speed_m_s", "must be a number"),
        ("[wind]\ngust_m_s = true\n", "[wind] gust_m_s", "must be a number"),
        ("[start]\nlat_deg = 91.0\n", "[start] lat_deg", "between -90.0 and 90.0"),
        ("[start]\nlon_deg = -200.0\n", "[start] lon_deg", "within -180.0..180.0"),
        ("[start]\nheading_deg = inf\n", "[start] heading_deg", "must be finite"),
        ("[battery]\ninitial_charge = 1.5\n", "[battery] initial_charge", "within 0.0..1.0"),
        ("[battery]\ncapacity_mah = 0\n", "[battery] capacity_mah", "strictly between"),
        ("[waves]\nperiod_s = 0.0\n", "[waves] period_s", "within 0.3..20.0"),
        ("[gps]\ncorrelation_time_s = 0.0\n", "[gps] correlation_time_s", "strictly between"),
        ("[gps]\nlost_from_s = 10.0\nlost_until_s = 5.0\n", "[gps] lost_until_s", "later than lost_from_s"),
        ("[gps]\nsatellites = 3.5\n", "[gps] satellites", "must be an integer"),
        ("[mag]\nhard_iron_mG = [1.0, 2.0]\n", "[mag] hard_iron_mG", "array of 3 numbers"),
        ("[mag]\nsoft_iron = [[1, 0, 0], [0, 1, 0]]\n", "[mag] soft_iron", "3 arrays of 3"),
        ("[mag]\nsoft_iron = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n", "[mag] soft_iron", "positive determinant"),
        ("[mag]\ndecimal_year = 2031.0\n", "[mag] decimal_year", "within 2025.0..2030.0"),
        ("[mag]\ndecimal_year = 2030.0\n", "[mag] decimal_year", "before 2030.0"),
        ("[imu]\ngyro_bias_dps = [0.1, 0.2, 100.0]\n", "[imu] gyro_bias_dps", "item 2"),
        ("[rc]\npresent = 'yes'\n", "[rc] present", "true or false"),
        ("wind = 3\n", "wind", "must be a table"),
        ("[[rc.events]]\nchannels = { 1 = 1600 }\n", "[[rc.events]] item 1 at_s", "missing"),
        ("[[rc.events]]\nat_s = 1.0\n", "[[rc.events]] item 1 channels", "missing"),
        ("[[rc.events]]\nat_s = 1.0\nchannels = { 1 = 1600 }\n[[rc.events]]\nat_s = 2.0\nchannels = { 13 = 1600 }\n",
         "[[rc.events]] item 2 channels.13", "channel must be a number 1..12"),
        ("[[rc.events]]\nat_s = 1.0\nchannels = { 3 = 2500 }\n", "[[rc.events]] item 1 channels.3", "within 800..2200"),
        ("[[rc.events]]\nat_s = 1.0\nspeed = 2\nchannels = { 3 = 2000 }\n", "[[rc.events]] item 1 speed", "unknown key"),
    ],
)
def test_bad_scenarios_name_the_file_key_and_problem(tmp_path: Path, text: str, where: str, problem: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {where}: "), message
    assert problem in message


def test_broken_toml_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("seed = 1\n[wind\nspeed_m_s = 2\n")
    with pytest.raises(ScenarioError, match=r"broken.toml: not valid TOML: .*line 2"):
        load_scenario(path)


def test_missing_file_is_a_scenario_error(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read the file"):
        load_scenario(tmp_path / "nowhere.toml")
