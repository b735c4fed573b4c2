"""What ``mavboat tune`` prints, and the parameter file ``--write`` saves."""

from __future__ import annotations

import math
from pathlib import Path

from mavboat.params import format_parm
from mavboat.tuning.analysis import TuningResult
from mission.store import atomic_write_bytes

TUNE_FILE_NAME = "tune.param"
"""``--write`` without a file name: this, in the run's folder."""


def format_report(result: TuningResult) -> str:
    """The identification tables, the fit quality, and the parameters implied."""
    gains = result.gains
    lines = [f"Tuning from {result.source}", "",
             f"Yaw: first-order Nomoto T r' + r = K delta, {len(result.yaw_fits)} records",
             "  throttle  speed m/s  K 1/s  T s    K/U 1/m  T*U m  delay s  offset deg/s  rms deg/s  R^2   s"]
    for fit in result.yaw_fits:
        lines.append(f"  {100 * fit.throttle:6.0f} %  {fit.speed_m_s:9.2f}  {fit.gain_per_s:5.2f}  "
                     f"{fit.time_constant_s:5.3f}  {fit.gain_per_s / fit.speed_m_s:7.2f}  "
                     f"{fit.time_constant_s * fit.speed_m_s:5.2f}  {fit.delay_s:7.2f}  "
                     f"{math.degrees(fit.offset_rad_s):12.2f}  {math.degrees(fit.rms_residual_rad_s):9.2f}  "
                     f"{fit.r_squared:4.2f}  {fit.duration_s:3.0f}")
    lines += ["", f"Speed: step response after each throttle change, {len(result.speed_points)} straight runs",
              "  throttle  steady m/s  time constant s  R^2   s  battery V"]
    for point in result.speed_points:
        lines.append(f"  {100 * point.throttle:6.0f} %  {point.speed_m_s:10.3f}  {point.time_constant_s:15.2f}  "
                     f"{point.r_squared:4.2f}  {point.duration_s:3.0f}  {point.battery_voltage_v:9.2f}")
    throttle_map = gains.throttle_map
    lines += [f"  map: speed = {throttle_map.slope_m_s / 100:.4f} m/s per % above {100 * throttle_map.zero_throttle:.1f} %"
              f" (R^2 {throttle_map.r_squared:.3f}, rms {throttle_map.rms_residual_m_s:.3f} m/s,"
              f" {throttle_map.points} points)"]
    if gains.map_voltage_v is not None:
        lines.append(f"  made at {gains.map_voltage_v:.2f} V (MOT_BAT_VOLT_MAX)")
    lines.append("")
    lines.append(f"At CRUISE_SPEED {gains.cruise_speed_m_s:.2f} m/s (K = a U + b, T = c / U + d through the fits): "
                 f"K = {result.cruise_gain_per_s:.2f} /s, T = {result.cruise_time_constant_s:.3f} s")
    lines.append("Parameters (pole placement omega_n 2.5 rad/s, zeta 1; docs/control.md):")
    lines += [f"  {name:<16} {value:g}" for name, value in gains.params().items()]
    if result.rejected:
        lines += ["", "Not used:"] + [f"  {text}" for text in result.rejected]
    return "\n".join(lines) + "\n"


def write_param_file(path: Path, result: TuningResult) -> None:
    """The implied parameters as a MAVProxy ``.param`` file (``param load FILE``), written atomically."""
    text = format_parm(result.gains.params()).replace("# mavboat parameters", f"# mavboat tune {result.source}", 1)
    atomic_write_bytes(path, text.encode())
