"""GPS receiver (MediaTek MTK3329 class at 10 Hz): wandering error, noise, latency, outages.

Per axis the position error is a first-order Gauss-Markov process plus white noise
(research §2.3): e_{k+1} = a e_k + sigma sqrt(1 - a^2) w_k, a = exp(-T_fix / tau), started
from its stationary distribution. Velocity is Doppler-like: truth plus white noise. Each
fix reports the truth of latency seconds ago (a per-fix jitter added), quantised to the
physics step. Between lost_from_s and lost_until_s the receiver reports no fix; between
glitch_from_s and glitch_until_s it reports positions shifted by glitch_offset_ne_m, with a
healthy fix (a multipath jump the receiver does not notice).
"""

import math
from collections import deque
from dataclasses import dataclass

from sitl.frames import Vector3
from sitl.geodesy import LocalFrame

FIX_TYPE_NO_FIX = 1
"""GPS_FIX_TYPE_NO_FIX: the receiver talks but has no position."""
FIX_TYPE_3D = 3
"""GPS_FIX_TYPE_3D_FIX."""
FIX_TYPE_RTK_FIXED = 6
"""GPS_FIX_TYPE_RTK_FIXED: carrier-phase ambiguities resolved, centimetre-level."""


@dataclass(frozen=True)
class GpsParams:
    """Error, latency and outage settings (SI)."""

    horizontal_sigma_m: float = 2.1
    """Gauss-Markov sigma per horizontal axis: 3 m 2D-RMS, CEP50 2.5 m (research §2.3)."""
    vertical_sigma_m: float = 3.0
    """Gauss-Markov sigma vertically, about 1.5 x horizontal (VDOP/HDOP)."""
    correlation_time_s: float = 120.0
    """tau of the wander, research 60-300 s."""
    white_sigma_m: float = 0.3
    """White position noise per axis, research 0.2-0.5 m."""
    velocity_sigma_m_s: float = 0.07
    """Doppler velocity noise per axis, research 0.05-0.1 m/s."""
    latency_s: float = 0.15
    """Age of each fix, research 100-200 ms for MTK."""
    latency_jitter_s: float = 0.02
    """Std of the per-fix latency change (clipped at 2 sigma)."""
    satellites: int = 10
    """Satellites reported while the fix is good (MTK3329 tracks up to 13)."""
    lost_from_s: float | None = None
    """Start of an outage (None: from the start if lost_until_s is set, else never)."""
    lost_until_s: float | None = None
    """End of the outage (None: never recovers once lost)."""
    fix_type: int = FIX_TYPE_3D
    """GPS_FIX_TYPE reported while the fix is good (3 = standalone 3D, 6 = RTK fixed)."""
    glitch_from_s: float | None = None
    """Start of a glitch (None: from the start if glitch_until_s is set, else never)."""
    glitch_until_s: float | None = None
    """End of the glitch (None: it never ends once started)."""
    glitch_offset_ne_m: tuple[float, float] = (0.0, 0.0)
    """Offset (north, east) added to the reported positions during the glitch, with a healthy fix."""

    def glitch_offset_at(self, time_s: float) -> tuple[float, float]:
        """The position offset the receiver adds at time_s, metres (0, 0 outside the glitch)."""
        if self.glitch_from_s is None and self.glitch_until_s is None:
            return (0.0, 0.0)
        after_start = self.glitch_from_s is None or time_s >= self.glitch_from_s
        before_end = self.glitch_until_s is None or time_s < self.glitch_until_s
        return self.glitch_offset_ne_m if after_start and before_end else (0.0, 0.0)

    def is_lost(self, time_s: float) -> bool:
        """True while the scenario cuts the GPS."""
        if self.lost_from_s is None and self.lost_until_s is None:
            return False
        after_start = self.lost_from_s is None or time_s >= self.lost_from_s
        before_end = self.lost_until_s is None or time_s < self.lost_until_s
        return after_start and before_end


RTK_FIXED = GpsParams(
    horizontal_sigma_m=0.01, vertical_sigma_m=0.02, correlation_time_s=300.0, white_sigma_m=0.005,
    velocity_sigma_m_s=0.02, latency_s=0.05, latency_jitter_s=0.005, satellites=18, fix_type=FIX_TYPE_RTK_FIXED,
)
"""An RTK-fixed receiver (u-blox ZED-F9P class): about 1 cm horizontal, 2 cm vertical, 50 ms
latency. A scenario with ``[gps] fix_type = 6`` starts from these values."""


@dataclass(frozen=True, slots=True)
class GpsReading:
    """One fix, as the receiver reports it (NaN where a no-fix report has no value)."""

    time_s: float
    """Simulation time when the fix is reported (the data are latency older)."""
    fix_type: int
    """MAVLink GPS_FIX_TYPE: 3 = 3D fix, 6 = RTK fixed, 1 = no fix."""
    lat_deg: float
    lon_deg: float
    alt_m: float
    vel_ned_m_s: Vector3
    satellites: int
    eph_m: float
    """1-sigma horizontal position accuracy (2D RMS)."""
    epv_m: float
    """1-sigma vertical position accuracy."""


_NAN = float("nan")


class GpsReceiver:
    """Turns the recorded truth into fixes."""

    NOISE_DRAWS = 10
    """Standard normal draws per fix: 3 wander, 3 position, 3 velocity, 1 latency jitter."""
    INITIAL_NOISE_DRAWS = 3
    """Standard normal draws for the initial (stationary) wander."""

    def __init__(
        self, params: GpsParams, frame: LocalFrame, dt_s: float, fix_period_s: float, initial_noise: list[float]
    ) -> None:
        self._params = params
        self._frame = frame
        self._dt_s = dt_s
        self._decay = math.exp(-fix_period_s / params.correlation_time_s)
        self._drive = math.sqrt(1.0 - self._decay**2)
        self._error = [
            params.horizontal_sigma_m * initial_noise[0],
            params.horizontal_sigma_m * initial_noise[1],
            params.vertical_sigma_m * initial_noise[2],
        ]
        max_latency_s = params.latency_s + 2.0 * params.latency_jitter_s
        self._history: deque[tuple[float, float, float, float, float, float]] = deque(
            maxlen=round(max_latency_s / dt_s) + 1
        )
        white = params.white_sigma_m
        self._eph_m = math.sqrt(2.0 * (params.horizontal_sigma_m**2 + white**2))
        self._epv_m = math.sqrt(params.vertical_sigma_m**2 + white**2)

    @property
    def error_ned_m(self) -> Vector3:
        """Present wander (Gauss-Markov part of the error) per NED axis, metres."""
        north, east, down = self._error
        return (north, east, down)

    def record(self, north_m: float, east_m: float, down_m: float, vel_ned_m_s: Vector3) -> None:
        """Store the truth of this physics step (local NED metres, m/s)."""
        self._history.append((north_m, east_m, down_m, vel_ned_m_s[0], vel_ned_m_s[1], vel_ned_m_s[2]))

    def fix(self, time_s: float, noise: list[float]) -> GpsReading:
        """The fix reported at time_s, from NOISE_DRAWS standard normals."""
        params = self._params
        decay, drive = self._decay, self._drive
        error = self._error
        error[0] = decay * error[0] + params.horizontal_sigma_m * drive * noise[0]
        error[1] = decay * error[1] + params.horizontal_sigma_m * drive * noise[1]
        error[2] = decay * error[2] + params.vertical_sigma_m * drive * noise[2]
        if params.is_lost(time_s):
            return GpsReading(time_s, FIX_TYPE_NO_FIX, _NAN, _NAN, _NAN, (_NAN, _NAN, _NAN), 0, _NAN, _NAN)
        jitter_s = params.latency_jitter_s * max(-2.0, min(2.0, noise[9]))
        delay_steps = max(0, round((params.latency_s + jitter_s) / self._dt_s))
        history = self._history
        north, east, down, vn, ve, vd = history[max(0, len(history) - 1 - delay_steps)]
        white = params.white_sigma_m
        glitch_north, glitch_east = params.glitch_offset_at(time_s)
        lat_deg, lon_deg, alt_m = self._frame.to_geodetic(
            north + error[0] + white * noise[3] + glitch_north, east + error[1] + white * noise[4] + glitch_east,
            down + error[2] + white * noise[5]
        )
        vel_sigma = params.velocity_sigma_m_s
        velocity = (vn + vel_sigma * noise[6], ve + vel_sigma * noise[7], vd + vel_sigma * noise[8])
        return GpsReading(
            time_s, params.fix_type, lat_deg, lon_deg, alt_m, velocity, params.satellites, self._eph_m, self._epv_m
        )
