"""Scenarios: where the boat starts, the water and air around it, and its sensor faults.

A scenario is a TOML file (stdlib tomllib). The file speaks in the units people type
(degrees, milligauss, deg/s, mAh); the Scenario dataclass holds SI values. Every key is
optional; a missing key takes the dataclass default. Unknown sections or keys, wrong types
and impossible values raise ScenarioError naming the file, the key and the problem.

Schema (all sections optional)::

    seed = 1
    [start]    lat_deg, lon_deg, alt_m, heading_deg
    [current]  speed_m_s, toward_deg
    [wind]     speed_m_s, from_deg, gust_m_s
    [waves]    height_m, period_s, from_deg
    [gps]      lost_from_s, lost_until_s, horizontal_sigma_m, vertical_sigma_m,
               correlation_time_s, white_sigma_m, velocity_sigma_m_s, latency_s,
               latency_jitter_s, satellites, fix_type (3 = 3D, the default; 6 = RTK fixed,
               which starts the other keys from centimetre-level values), glitch_from_s,
               glitch_until_s, glitch_offset_m [north, east] (positions shifted by that offset,
               with a healthy fix, between the two times)
    [battery]  initial_charge (0..1), capacity_mah
    [mag]      hard_iron_mG [x, y, z], soft_iron [[3], [3], [3]], motor_mG_per_A [x, y, z],
               noise_mG, decimal_year
    [imu]      gyro_bias_dps [x, y, z], accel_bias_mg [x, y, z]
    [propeller] fouled_from_s, fouled_thrust (0..1: share of thrust left once weed fouls it)
    [rc]       present, lost_after_s
    [[rc.events]]  at_s, channels = { 1 = 1500, 3 = 1800 }   (channel number = pulse in us)
"""

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from sitl.battery import BatteryParams
from sitl.constants import GRAVITY_M_S2
from sitl.environment import Current, Wind
from sitl.frames import Matrix3, Vector3, wrap_pi
from sitl.gps import FIX_TYPE_3D, FIX_TYPE_RTK_FIXED, RTK_FIXED, GpsParams
from sitl.imu import ImuParams
from sitl.magnetometer import MagnetometerParams
from sitl.rc import CHANNEL_COUNT, RcEvent, RcParams
from sitl.waves import WaveParams

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
"""Scenarios shipped with the package."""
DEFAULT_SCENARIO_PATH = SCENARIO_DIR / "calm.toml"
"""The default: calm water on Lake Vicchio at the seed's Home."""

_TESLA_PER_MILLIGAUSS = 1e-7


class ScenarioError(ValueError):
    """A scenario cannot be read, or names an unknown key, a wrong type or an impossible value."""


@dataclass(frozen=True)
class StartPose:
    """Where the boat is at time 0 (held still over ground there, and let go)."""

    lat_deg: float = 43.936445
    """The seed's Home on Lake Vicchio."""
    lon_deg: float = 11.465400
    alt_m: float = 190.0
    """Lake surface, about 190 m above sea level (Vicchio, Mugello)."""
    heading_rad: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """Everything a run depends on besides the boat itself, in SI units."""

    seed: int = 0
    start: StartPose = field(default_factory=StartPose)
    current: Current = field(default_factory=Current)
    wind: Wind = field(default_factory=Wind)
    waves: WaveParams = field(default_factory=WaveParams)
    gps: GpsParams = field(default_factory=GpsParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    battery_charge: float = 1.0
    """Initial state of charge, 0..1."""
    mag: MagnetometerParams = field(default_factory=MagnetometerParams)
    imu: ImuParams = field(default_factory=ImuParams)
    rc: RcParams = field(default_factory=RcParams)
    propeller_fouled_from_s: float | None = None
    """When weed fouls the propeller (None: never)."""
    propeller_fouled_thrust: float = 0.05
    """Share of the thrust left once fouled."""

    @classmethod
    def default(cls) -> "Scenario":
        """The shipped default scenario, sitl/scenarios/calm.toml."""
        return load_scenario(DEFAULT_SCENARIO_PATH)


def load_scenario(path: str | Path) -> "Scenario":
    """Read and check a scenario TOML file."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the file: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{source}: not UTF-8 text") from None
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    return parse_scenario(document, source)


def parse_scenario(document: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Check a parsed TOML document and build the Scenario; source names it in errors."""
    top = _Table(source, "", document)
    seed = top.integer("seed", 0, minimum=0, maximum=2**63 - 1)
    defaults = Scenario()

    start_table = top.section("start")
    start = StartPose(
        lat_deg=start_table.number("lat_deg", defaults.start.lat_deg, minimum=-90.0, maximum=90.0, exclusive=True),
        lon_deg=start_table.number("lon_deg", defaults.start.lon_deg, minimum=-180.0, maximum=180.0),
        alt_m=start_table.number("alt_m", defaults.start.alt_m, minimum=-500.0, maximum=9000.0),
        heading_rad=start_table.angle_rad("heading_deg", 0.0),
    )
    start_table.finish()

    current_table = top.section("current")
    current = Current(
        speed_m_s=current_table.number("speed_m_s", 0.0, minimum=0.0, maximum=5.0),
        toward_rad=current_table.angle_rad("toward_deg", 0.0),
    )
    current_table.finish()

    wind_table = top.section("wind")
    wind = Wind(
        speed_m_s=wind_table.number("speed_m_s", 0.0, minimum=0.0, maximum=30.0),
        from_rad=wind_table.angle_rad("from_deg", 0.0),
        gust_m_s=wind_table.number("gust_m_s", 0.0, minimum=0.0, maximum=15.0),
    )
    wind_table.finish()

    waves_table = top.section("waves")
    waves = WaveParams(
        height_m=waves_table.number("height_m", 0.0, minimum=0.0, maximum=1.0),
        period_s=waves_table.number("period_s", defaults.waves.period_s, minimum=0.3, maximum=20.0),
        from_rad=waves_table.angle_rad("from_deg", 0.0),
    )
    waves_table.finish()

    gps = _parse_gps(top.section("gps"), defaults.gps)

    battery_table = top.section("battery")
    battery_charge = battery_table.number("initial_charge", 1.0, minimum=0.0, maximum=1.0)
    battery = BatteryParams(
        capacity_mah=battery_table.number(
            "capacity_mah", defaults.battery.capacity_mah, minimum=0.0, maximum=1e6, exclusive=True
        )
    )
    battery_table.finish()

    mag = _parse_mag(top.section("mag"), defaults.mag)

    imu_table = top.section("imu")
    gyro_bias_dps = imu_table.vector3("gyro_bias_dps", (0.0, 0.0, 0.0), limit=75.0)
    accel_bias_mg = imu_table.vector3("accel_bias_mg", (0.0, 0.0, 0.0), limit=500.0)
    imu = ImuParams(
        gyro_bias_rad_s=_scaled(gyro_bias_dps, math.pi / 180.0),
        accel_bias_m_s2=_scaled(accel_bias_mg, 1e-3 * GRAVITY_M_S2),
    )
    imu_table.finish()

    rc = _parse_rc(top.section("rc"))
    propeller_table = top.section("propeller")
    fouled_from_s = propeller_table.optional_number("fouled_from_s", minimum=0.0)
    fouled_thrust = propeller_table.number("fouled_thrust", 0.05, minimum=0.0, maximum=1.0)
    propeller_table.finish()
    top.finish()
    return Scenario(
        seed=seed,
        start=start,
        current=current,
        wind=wind,
        waves=waves,
        gps=gps,
        battery=battery,
        battery_charge=battery_charge,
        mag=mag,
        imu=imu,
        rc=rc,
        propeller_fouled_from_s=fouled_from_s,
        propeller_fouled_thrust=fouled_thrust,
    )


def _parse_gps(table: "_Table", defaults: GpsParams) -> GpsParams:
    lost_from_s = table.optional_number("lost_from_s", minimum=0.0)
    lost_until_s = table.optional_number("lost_until_s", minimum=0.0)
    if lost_from_s is not None and lost_until_s is not None and lost_until_s <= lost_from_s:
        table.fail("lost_until_s", f"must be later than lost_from_s ({lost_from_s}), got {lost_until_s}")
    glitch_from_s = table.optional_number("glitch_from_s", minimum=0.0)
    glitch_until_s = table.optional_number("glitch_until_s", minimum=0.0)
    if glitch_from_s is not None and glitch_until_s is not None and glitch_until_s <= glitch_from_s:
        table.fail("glitch_until_s", f"must be later than glitch_from_s ({glitch_from_s}), got {glitch_until_s}")
    glitch_offset = table.pair("glitch_offset_m", (0.0, 0.0), limit=10000.0)
    fix_type = table.integer("fix_type", defaults.fix_type, minimum=FIX_TYPE_3D, maximum=FIX_TYPE_RTK_FIXED)
    if fix_type not in (FIX_TYPE_3D, FIX_TYPE_RTK_FIXED):
        table.fail("fix_type", f"must be {FIX_TYPE_3D} (3D) or {FIX_TYPE_RTK_FIXED} (RTK fixed), got {fix_type}")
    if fix_type == FIX_TYPE_RTK_FIXED and defaults.fix_type != FIX_TYPE_RTK_FIXED:
        defaults = RTK_FIXED
    gps = GpsParams(
        horizontal_sigma_m=table.number("horizontal_sigma_m", defaults.horizontal_sigma_m, minimum=0.0, maximum=100.0),
        vertical_sigma_m=table.number("vertical_sigma_m", defaults.vertical_sigma_m, minimum=0.0, maximum=100.0),
        correlation_time_s=table.number(
            "correlation_time_s", defaults.correlation_time_s, minimum=0.0, maximum=1e6, exclusive=True
        ),
        white_sigma_m=table.number("white_sigma_m", defaults.white_sigma_m, minimum=0.0, maximum=20.0),
        velocity_sigma_m_s=table.number("velocity_sigma_m_s", defaults.velocity_sigma_m_s, minimum=0.0, maximum=5.0),
        latency_s=table.number("latency_s", defaults.latency_s, minimum=0.0, maximum=1.0),
        latency_jitter_s=table.number("latency_jitter_s", defaults.latency_jitter_s, minimum=0.0, maximum=0.2),
        satellites=table.integer("satellites", defaults.satellites, minimum=0, maximum=40),
        lost_from_s=lost_from_s,
        lost_until_s=lost_until_s,
        fix_type=fix_type,
        glitch_from_s=glitch_from_s,
        glitch_until_s=glitch_until_s,
        glitch_offset_ne_m=glitch_offset,
    )
    table.finish()
    return gps


def _parse_mag(table: "_Table", defaults: MagnetometerParams) -> MagnetometerParams:
    per_mg = _TESLA_PER_MILLIGAUSS
    hard_iron_mg = table.vector3("hard_iron_mG", _scaled(defaults.hard_iron_t, 1.0 / per_mg), limit=10000.0)
    soft_iron = table.matrix3("soft_iron", defaults.soft_iron)
    motor_mg_per_a = table.vector3("motor_mG_per_A", _scaled(defaults.motor_t_per_a, 1.0 / per_mg), limit=1000.0)
    noise_mg = table.number("noise_mG", defaults.noise_t / per_mg, minimum=0.0, maximum=1000.0)
    decimal_year = table.number("decimal_year", defaults.decimal_year, minimum=2025.0, maximum=2030.0)
    if decimal_year >= 2030.0:
        table.fail("decimal_year", f"must be before 2030.0 (WMM-2025 validity), got {decimal_year}")
    mag = MagnetometerParams(
        hard_iron_t=_scaled(hard_iron_mg, per_mg),
        soft_iron=soft_iron,
        motor_t_per_a=_scaled(motor_mg_per_a, per_mg),
        noise_t=noise_mg * per_mg,
        decimal_year=decimal_year,
    )
    table.finish()
    return mag


def _parse_rc(table: "_Table") -> RcParams:
    present = table.boolean("present", True)
    lost_after_s = table.optional_number("lost_after_s", minimum=0.0)
    events = []
    for event_table in table.array_of_tables("events"):
        at_s = event_table.number("at_s", None, minimum=0.0)
        channels = []
        channel_table = event_table.section("channels", required=True)
        for key in channel_table.keys():
            if not key.isdigit() or not 1 <= int(key) <= CHANNEL_COUNT:
                channel_table.fail(key, f"channel must be a number 1..{CHANNEL_COUNT}")
            channels.append((int(key), channel_table.integer(key, None, minimum=800, maximum=2200)))
        channel_table.finish()
        event_table.finish()
        events.append(RcEvent(at_s=at_s, channels=tuple(channels)))
    table.finish()
    return RcParams(present=present, lost_after_s=lost_after_s, events=tuple(events))


def _scaled(vector: Vector3, factor: float) -> Vector3:
    return (vector[0] * factor, vector[1] * factor, vector[2] * factor)


def _describe(value: Any) -> str:
    kind = {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array", dict: "a table"}
    return f"{kind.get(type(value), type(value).__name__)} {value!r}"


def _bounds(minimum: float | None, maximum: float | None, exclusive: bool) -> str:
    if minimum is not None and maximum is not None:
        return f"strictly between {minimum} and {maximum}" if exclusive else f"within {minimum}..{maximum}"
    if minimum is not None:
        return f"above {minimum}" if exclusive else f"at least {minimum}"
    return f"below {maximum}" if exclusive else f"at most {maximum}"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _Table:
    """One TOML table being read: typed getters that remember which keys were used."""

    def __init__(self, source: str, label: str, table: dict[str, Any]) -> None:
        self._source = source
        self._label = label
        self._table = table
        self._used: set[str] = set()

    def fail(self, key: str, problem: str) -> NoReturn:
        """Raise ScenarioError naming the file, this table and key."""
        if not self._label:
            where = key
        elif self._label.endswith("."):
            where = self._label + key
        else:
            where = f"{self._label} {key}"
        raise ScenarioError(f"{self._source}: {where}: {problem}")

    def keys(self) -> list[str]:
        """Every key of the table (used for free-form tables such as RC channels)."""
        return list(self._table)

    def _get(self, key: str) -> Any:
        self._used.add(key)
        return self._table.get(key)

    def section(self, key: str, required: bool = False) -> "_Table":
        """A sub-table (empty when absent, unless required)."""
        value = self._get(key)
        label = f"[{key}]" if not self._label else f"{self._label} {key}."
        if value is None:
            if required:
                self.fail(key, "missing")
            value = {}
        elif not isinstance(value, dict):
            self.fail(key, f"must be a table, got {_describe(value)}")
        return _Table(self._source, label, value)

    def array_of_tables(self, key: str) -> list["_Table"]:
        """The items of an array of tables such as [[rc.events]], labelled by index."""
        value = self._get(key)
        if value is None:
            return []
        if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
            self.fail(key, f"must be an array of tables, got {_describe(value)}")
        prefix = self._label.strip("[]")
        return [_Table(self._source, f"[[{prefix}.{key}]] item {index}", item) for index, item in enumerate(value, 1)]

    def number(
        self,
        key: str,
        default: float | None,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        exclusive: bool = False,
    ) -> float:
        """A finite number (integers accepted), checked against the bounds."""
        value = self._get(key)
        if value is None:
            if default is None:
                self.fail(key, "missing")
            return default
        if not _is_number(value):
            self.fail(key, f"must be a number, got {_describe(value)}")
        number = float(value)
        if not math.isfinite(number):
            self.fail(key, f"must be finite, got {value}")
        too_low = minimum is not None and (number <= minimum if exclusive else number < minimum)
        too_high = maximum is not None and (number >= maximum if exclusive else number > maximum)
        if too_low or too_high:
            self.fail(key, f"must be {_bounds(minimum, maximum, exclusive)}, got {value}")
        return number

    def optional_number(self, key: str, *, minimum: float | None = None) -> float | None:
        """A number, or None when the key is absent."""
        if key not in self._table:
            self._used.add(key)
            return None
        return self.number(key, None, minimum=minimum)

    def angle_rad(self, key: str, default_deg: float) -> float:
        """An angle given in degrees (any finite value), wrapped and converted to radians."""
        return wrap_pi(math.radians(self.number(key, default_deg)))

    def integer(self, key: str, default: int | None, *, minimum: int, maximum: int) -> int:
        """An integer within minimum..maximum."""
        value = self._get(key)
        if value is None:
            if default is None:
                self.fail(key, "missing")
            return default
        if not isinstance(value, int) or isinstance(value, bool):
            self.fail(key, f"must be an integer, got {_describe(value)}")
        if not minimum <= value <= maximum:
            self.fail(key, f"must be within {minimum}..{maximum}, got {value}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        """true or false."""
        value = self._get(key)
        if value is None:
            return default
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {_describe(value)}")
        return value

    def vector3(self, key: str, default: Vector3, *, limit: float) -> Vector3:
        """Three finite numbers, each within +-limit."""
        value = self._get(key)
        if value is None:
            return default
        if not isinstance(value, list) or len(value) != 3 or not all(_is_number(item) for item in value):
            self.fail(key, f"must be an array of 3 numbers, got {_describe(value)}")
        for index, item in enumerate(value):
            if not math.isfinite(item) or abs(item) > limit:
                self.fail(key, f"item {index} must be finite and within +-{limit}, got {item}")
        return (float(value[0]), float(value[1]), float(value[2]))

    def pair(self, key: str, default: tuple[float, float], *, limit: float) -> tuple[float, float]:
        """Two finite numbers, each within +-limit."""
        value = self._get(key)
        if value is None:
            return default
        if not isinstance(value, list) or len(value) != 2 or not all(_is_number(item) for item in value):
            self.fail(key, f"must be an array of 2 numbers, got {_describe(value)}")
        for index, item in enumerate(value):
            if not math.isfinite(item) or abs(item) > limit:
                self.fail(key, f"item {index} must be finite and within +-{limit}, got {item}")
        return (float(value[0]), float(value[1]))

    def matrix3(self, key: str, default: Matrix3) -> Matrix3:
        """A 3x3 matrix of finite numbers with a positive determinant (no mirror, invertible)."""
        value = self._get(key)
        if value is None:
            return default
        shape_ok = isinstance(value, list) and len(value) == 3
        shape_ok = shape_ok and all(isinstance(row, list) and len(row) == 3 for row in value)
        if not shape_ok or not all(_is_number(item) and math.isfinite(item) for row in value for item in row):
            self.fail(key, f"must be 3 arrays of 3 finite numbers, got {_describe(value)}")
        (a, b, c), (d, e, f), (g, h, i) = value
        determinant = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
        if determinant <= 0.0:
            self.fail(key, f"must have a positive determinant, got {determinant:g}")
        rows = tuple((float(row[0]), float(row[1]), float(row[2])) for row in value)
        return (rows[0], rows[1], rows[2])

    def finish(self) -> None:
        """Fail on the first key that no getter asked for."""
        unknown = sorted(set(self._table) - self._used)
        if unknown:
            key = unknown[0]
            if not self._label and isinstance(self._table[key], dict):
                raise ScenarioError(f"{self._source}: [{key}]: unknown section")
            self.fail(key, "unknown key")
