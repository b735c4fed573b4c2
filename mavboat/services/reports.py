"""The telemetry messages themselves: each builder reads the vehicle and speaks MAVLink units."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from mavboat.clock import Clock
from mavboat.estimation import EstimatorStatus
from mavboat.failsafe import Failsafes
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.navigation.base import Guidance
from mavboat.params import ParamRegistry
from mavboat.pilot import PWM_CENTRE_US, PWM_HALF_RANGE_US, PilotInput
from mavboat.services.telemetry import Telemetry, cdeg_0_360, version_word
from mavboat.state import ActuatorCommand
from mavboat.vehicle_state import VehicleState

S = mavlink  # short alias for the sensor bit names below

CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)

STEERING_SERVO = 1
THROTTLE_SERVO = 3
_INT16_MAX = 32767
_UINT16_MAX = 65535


@dataclass(frozen=True)
class ReportContext:
    """What the reports read: nothing here changes the ctx."""

    state: VehicleState
    params: ParamRegistry
    clock: Clock
    router: Router
    pilot: PilotInput
    failsafes: Failsafes
    uid: int
    """The 64-bit unique id in AUTOPILOT_VERSION."""
    unix_time_s: Callable[[], float]
    loop_load_permille: Callable[[], float]


def heartbeat_message(state: VehicleState, failsafe_active: bool) -> mavlink.MAVLink_message:
    """HEARTBEAT as ArduPilot Rover fills it for a boat."""
    mode = state.mode
    base_mode = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if state.armed:
        base_mode |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    if mode.uses_pilot_input:
        base_mode |= mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if mode.autonomous:
        base_mode |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    if failsafe_active:
        system_status = mavlink.MAV_STATE_CRITICAL
    elif state.nav is None:
        system_status = mavlink.MAV_STATE_BOOT
    elif state.armed:
        system_status = mavlink.MAV_STATE_ACTIVE
    else:
        system_status = mavlink.MAV_STATE_STANDBY
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode,
        int(mode.number), system_status, 3,
    )


def nav_controller_output(state: VehicleState, guidance: Guidance | None) -> mavlink.MAVLink_message | None:
    """NAV_CONTROLLER_OUTPUT from the last guidance step (None when no leg is being followed)."""
    nav = state.nav
    if guidance is None or nav is None:
        return None
    return mavlink.MAVLink_nav_controller_output_message(
        math.degrees(nav.roll_rad), math.degrees(nav.pitch_rad), int(round(math.degrees(guidance.heading_rad))),
        int(round(math.degrees(guidance.bearing_rad))), min(int(guidance.distance_m), 65535), 0.0, 0.0,
        0.0 if math.isnan(guidance.cross_track_m) else guidance.cross_track_m,
    )


def ekf_status_report(status: EstimatorStatus) -> mavlink.MAVLink_message:
    """EKF_STATUS_REPORT: ArduPilot's flags; the variances in SI squared units (m^2/s^2, m^2, rad^2),
    the estimator's own, not ArduPilot's innovation test ratios (0 where unknown)."""
    flags = 0
    if status.attitude_ok:
        flags |= mavlink.EKF_ATTITUDE
    if status.velocity_ok:
        flags |= mavlink.EKF_VELOCITY_HORIZ
    if status.position_ok:
        flags |= mavlink.EKF_POS_HORIZ_REL | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_REL \
            | mavlink.EKF_PRED_POS_HORIZ_ABS
    if not status.attitude_ok:
        flags |= mavlink.EKF_UNINITIALIZED
    if status.gps_glitching:
        flags |= mavlink.EKF_GPS_GLITCHING

    def known(value: float) -> float:
        return value if math.isfinite(value) else 0.0

    return mavlink.MAVLink_ekf_status_report_message(
        flags, known(status.velocity_variance_m2_s2), known(status.position_variance_m2), 0.0,
        known(status.heading_variance_rad2), 0.0, 0.0)


def servo_pwm(command: ActuatorCommand) -> list[int]:
    """Servo pulses 1..16: steering on 1, throttle on 3 (1500 us = stopped, 2000 = full)."""
    pwm = [0] * 16
    pwm[STEERING_SERVO - 1] = int(round(PWM_CENTRE_US + PWM_HALF_RANGE_US * command.rudder))
    pwm[THROTTLE_SERVO - 1] = int(round(PWM_CENTRE_US + PWM_HALF_RANGE_US * command.throttle))
    for index, value in enumerate(command.servo_pwm_us):
        if value and index not in (STEERING_SERVO - 1, THROTTLE_SERVO - 1):
            pwm[index] = value
    return pwm


def sensor_bits(ctx: ReportContext) -> tuple[int, int, int]:
    """SYS_STATUS onboard_control_sensors present, enabled and health."""
    health = ctx.state.health
    present = (
        S.MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S.MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S.MAV_SYS_STATUS_SENSOR_3D_MAG
        | S.MAV_SYS_STATUS_SENSOR_GPS
        | S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | S.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
        | S.MAV_SYS_STATUS_AHRS
        | S.MAV_SYS_STATUS_SENSOR_BATTERY
        | S.MAV_SYS_STATUS_PREARM_CHECK
    )
    healthy = 0
    for bit, ok in (
        (S.MAV_SYS_STATUS_SENSOR_3D_GYRO, health.gyro),
        (S.MAV_SYS_STATUS_SENSOR_3D_ACCEL, health.accel),
        (S.MAV_SYS_STATUS_SENSOR_3D_MAG, health.mag),
        (S.MAV_SYS_STATUS_SENSOR_GPS, health.gps),
        (S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS, True),
        (S.MAV_SYS_STATUS_SENSOR_RC_RECEIVER, health.rc),
        (S.MAV_SYS_STATUS_AHRS, health.ahrs),
        (S.MAV_SYS_STATUS_SENSOR_BATTERY, health.battery),
        (S.MAV_SYS_STATUS_PREARM_CHECK, health.prearm),
    ):
        if ok:
            healthy |= bit
    if ctx.params["FENCE_ENABLE"]:
        present |= S.MAV_SYS_STATUS_GEOFENCE
        if not ctx.failsafes.fence_alarm:
            healthy |= S.MAV_SYS_STATUS_GEOFENCE
    enabled = present
    return present, enabled, healthy


def register_reports(telemetry: Telemetry, ctx: ReportContext) -> None:
    """Give ``telemetry`` a builder for every message the boat reports."""
    state = ctx.state

    def boot_ms() -> int:
        return round(ctx.clock.now_s() * 1000) & 0xFFFFFFFF

    def heartbeat():
        return heartbeat_message(state, bool(ctx.failsafes.active))

    def sys_status():
        present, enabled, healthy = sensor_bits(ctx)
        battery = state.battery
        voltage_mv = int(battery.voltage_v * 1000) if battery and math.isfinite(battery.voltage_v) else _UINT16_MAX
        current_ca = int(battery.current_a * 100) if battery and math.isfinite(battery.current_a) else -1
        remaining = int(round(battery.remaining * 100)) if battery and battery.remaining is not None else -1
        errors = sum(ep.stats.bad for ep in ctx.router.endpoints)
        return mavlink.MAVLink_sys_status_message(
            present, enabled, healthy, int(ctx.loop_load_permille()), voltage_mv, current_ca, remaining,
            0, min(errors, _UINT16_MAX), 0, 0, 0, 0, 0,
        )

    def global_position_int():
        nav = state.nav
        if nav is None or not nav.position_ok:
            return None
        home_alt = state.home.alt_m if state.home else nav.alt_m
        return mavlink.MAVLink_global_position_int_message(
            boot_ms(), int(round(nav.lat_deg * 1e7)), int(round(nav.lon_deg * 1e7)),
            int(round(nav.alt_m * 1000)), int(round((nav.alt_m - home_alt) * 1000)),
            int(round(nav.vel_ned_m_s[0] * 100)), int(round(nav.vel_ned_m_s[1] * 100)),
            int(round(nav.vel_ned_m_s[2] * 100)), cdeg_0_360(nav.yaw_rad),
        )

    def attitude():
        nav = state.nav
        if nav is None:
            return None
        return mavlink.MAVLink_attitude_message(
            boot_ms(), nav.roll_rad, nav.pitch_rad, nav.yaw_rad, *nav.rates_rad_s
        )

    def gps_raw_int():
        gps = state.gps
        if gps is None:
            return mavlink.MAVLink_gps_raw_int_message(
                round(ctx.clock.now_s() * 1e6), mavlink.GPS_FIX_TYPE_NO_GPS, 0, 0, 0,
                _UINT16_MAX, _UINT16_MAX, _UINT16_MAX, _UINT16_MAX, 0,
            )
        speed = gps.ground_speed_m_s
        return mavlink.MAVLink_gps_raw_int_message(
            int(gps.time_s * 1e6), gps.fix_type, int(round(gps.lat_deg * 1e7)), int(round(gps.lon_deg * 1e7)),
            int(round(gps.alt_m * 1000)),
            min(int(gps.eph_m * 100), _UINT16_MAX) if math.isfinite(gps.eph_m) else _UINT16_MAX,
            min(int(gps.epv_m * 100), _UINT16_MAX) if math.isfinite(gps.epv_m) else _UINT16_MAX,
            int(round(speed * 100)), cdeg_0_360(gps.course_rad), gps.satellites,
        )

    def vfr_hud():
        nav = state.nav
        if nav is None:
            return None
        speed = nav.ground_speed_m_s
        heading_deg = cdeg_0_360(nav.yaw_rad) // 100
        return mavlink.MAVLink_vfr_hud_message(
            speed, speed, heading_deg, int(round(state.actuators.throttle * 100)), nav.alt_m, -nav.vel_ned_m_s[2]
        )

    def battery_status():
        battery = state.battery
        if battery is None:
            return None
        known = math.isfinite(battery.voltage_v)
        voltages = [min(int(battery.voltage_v * 1000), _UINT16_MAX - 1) if known else _UINT16_MAX] + [_UINT16_MAX] * 9
        current_ca = int(battery.current_a * 100) if math.isfinite(battery.current_a) else -1
        consumed = int(battery.consumed_mah) if math.isfinite(battery.consumed_mah) else -1
        remaining = int(round(battery.remaining * 100)) if battery.remaining is not None else -1
        return mavlink.MAVLink_battery_status_message(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, _INT16_MAX, voltages,
            current_ca, consumed, -1, remaining,
        )

    def extended_sys_state():
        landed = mavlink.MAV_LANDED_STATE_IN_AIR if state.armed else mavlink.MAV_LANDED_STATE_ON_GROUND
        return mavlink.MAVLink_extended_sys_state_message(mavlink.MAV_VTOL_STATE_UNDEFINED, landed)

    def servo_output_raw():
        pwm = servo_pwm(state.actuators)
        return mavlink.MAVLink_servo_output_raw_message(round(ctx.clock.now_s() * 1e6) & 0xFFFFFFFF, 0, *pwm)

    def rc_channels():
        rc = ctx.pilot.rc
        if rc is None:
            return None
        channels = list(rc.channels_us[:18]) + [_UINT16_MAX] * (18 - min(len(rc.channels_us), 18))
        return mavlink.MAVLink_rc_channels_message(boot_ms(), len(rc.channels_us), *channels, rc.rssi)

    def system_time():
        return mavlink.MAVLink_system_time_message(int(ctx.unix_time_s() * 1e6), boot_ms())

    def home_position():
        home = state.home
        if home is None:
            return None
        return mavlink.MAVLink_home_position_message(
            int(round(home.lat_deg * 1e7)), int(round(home.lon_deg * 1e7)), int(round(home.alt_m * 1000)),
            0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, round(ctx.clock.now_s() * 1e6),
        )

    def autopilot_version():
        return mavlink.MAVLink_autopilot_version_message(
            CAPABILITIES, version_word(), 0, 0, 0, b"\0" * 8, b"\0" * 8, b"\0" * 8, 0, 0, ctx.uid, b"\0" * 18,
        )

    for name, builder in (
        ("HEARTBEAT", heartbeat),
        ("SYS_STATUS", sys_status),
        ("GLOBAL_POSITION_INT", global_position_int),
        ("ATTITUDE", attitude),
        ("GPS_RAW_INT", gps_raw_int),
        ("VFR_HUD", vfr_hud),
        ("BATTERY_STATUS", battery_status),
        ("EXTENDED_SYS_STATE", extended_sys_state),
        ("SERVO_OUTPUT_RAW", servo_output_raw),
        ("RC_CHANNELS", rc_channels),
        ("SYSTEM_TIME", system_time),
        ("HOME_POSITION", home_position),
        ("AUTOPILOT_VERSION", autopilot_version),
    ):
        telemetry.add_builder(name, builder)

