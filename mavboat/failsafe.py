"""Failsafes: what the boat does on its own when something it relies on goes away.

Each has a parameter to enable it, a threshold and an action, with ArduPilot Rover's names
and meanings where they exist. All timers run on the vehicle's clock (simulation time in
SITL). A failsafe acts once when it triggers, is announced by STATUSTEXT, raises the
HEARTBEAT's system status to CRITICAL while active, and when it clears the boat does not
resume what it was doing (as in Rover: the previous mode is not restored).

- Ground-station link: no HEARTBEAT from a ground station for FS_GCS_TIMEOUT -> FS_ACTION.
  Only heartbeats of type GCS count (from SYSID_MYGCS, or any when it is 0); it never
  triggers before a ground station has been heard.
- RC: in MANUAL, the receiver silent for FS_TIMEOUT with no ground-station sticks -> FS_ACTION.
- GPS / position: a mode that steers by position without one -> HOLD at once (motor stopped).
- Battery: below BATT_LOW_VOLT (or past BATT_LOW_MAH) for BATT_LOW_TIMER -> BATT_FS_LOW_ACT;
  critical -> BATT_FS_CRT_ACT.
- Geofence: more than FENCE_MARGIN outside the fence -> FENCE_ACTION.
- Stuck: throttle at least FS_STUCK_THR for FS_STUCK_TIME while the mean speed stays under
  FS_STUCK_SPEED and the boat is not turning (weed round the propeller) -> HOLD. Means over
  the window, because the GPS speed of a still boat is noise of about 0.1 m/s, and the turn
  test keeps a boat circling slowly on station from counting as stuck (as Rover's crash check).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from mavboat.clock import Clock
from mavboat.fence_check import FenceCheck
from mavboat.link.router import Router
from mavboat.mavlink import mavlink
from mavboat.modes.base import ModeNumber
from mavboat.params import ParamRegistry, ParamSpec, ParamType
from mavboat.pilot import PilotInput
from mavboat.services.statustext import StatusText
from mavboat.vehicle_state import VehicleState

ACTION_NONE, ACTION_RTL, ACTION_HOLD = 0, 1, 2
STUCK_TURN_RATE_RAD_S = 0.1

PARAMS = (
    ParamSpec("FS_ACTION", ParamType.INT8, 1, 0, 2, "", "Link and RC failsafe action: 0 = none, 1 = RTL, 2 = HOLD"),
    ParamSpec("FS_GCS_ENABLE", ParamType.INT8, 1, 0, 2, "",
              "Ground-station link failsafe: 0 = off, 1 = on, 2 = on but continue a mission in AUTO"),
    ParamSpec("FS_GCS_TIMEOUT", ParamType.REAL32, 5.0, 1.0, 120.0, "s", "Ground-station silence before the link failsafe"),
    ParamSpec("FS_THR_ENABLE", ParamType.INT8, 1, 0, 1, "", "RC failsafe in MANUAL: 0 = off, 1 = on"),
    ParamSpec("FS_TIMEOUT", ParamType.REAL32, 1.5, 0.2, 30.0, "s", "RC silence before the RC failsafe"),
    ParamSpec("FS_GPS_ENABLE", ParamType.INT8, 1, 0, 1, "", "Position-loss failsafe (HOLD) in position modes"),
    ParamSpec("FS_STUCK_ENABLE", ParamType.INT8, 1, 0, 1, "", "Stuck-boat failsafe (HOLD) in autonomous modes"),
    ParamSpec("FS_STUCK_THR", ParamType.REAL32, 25.0, 5.0, 100.0, "%", "Throttle at or above which a still boat is stuck"),
    ParamSpec("FS_STUCK_SPEED", ParamType.REAL32, 0.25, 0.05, 2.0, "m/s", "Mean speed below which a boat under throttle is still"),
    ParamSpec("FS_STUCK_TIME", ParamType.REAL32, 4.0, 1.0, 60.0, "s", "How long still under throttle (and not turning) before HOLD"),
    ParamSpec("BATT_LOW_VOLT", ParamType.REAL32, 21.0, 0.0, 60.0, "V", "Low battery voltage (6S: 3.5 V a cell); 0 = off"),
    ParamSpec("BATT_CRT_VOLT", ParamType.REAL32, 19.8, 0.0, 60.0, "V", "Critical battery voltage (6S: 3.3 V a cell); 0 = off"),
    ParamSpec("BATT_LOW_MAH", ParamType.REAL32, 0.0, 0.0, 100000.0, "mAh", "Low battery consumed charge; 0 = off"),
    ParamSpec("BATT_CRT_MAH", ParamType.REAL32, 0.0, 0.0, 100000.0, "mAh", "Critical battery consumed charge; 0 = off"),
    ParamSpec("BATT_LOW_TIMER", ParamType.REAL32, 10.0, 0.0, 120.0, "s", "How long a low reading must last (sag under load)"),
    ParamSpec("BATT_FS_LOW_ACT", ParamType.INT8, 1, 0, 2, "", "Low battery action: 0 = none, 1 = RTL, 2 = HOLD"),
    ParamSpec("BATT_FS_CRT_ACT", ParamType.INT8, 2, 0, 2, "", "Critical battery action: 0 = none, 1 = RTL, 2 = HOLD"),
)


class Failsafe(Enum):
    """The failsafes, with the words ground stations show."""

    GCS = "GCS"
    RC = "Radio"
    GPS = "GPS"
    BATTERY_LOW = "Battery low"
    BATTERY_CRITICAL = "Battery critical"
    FENCE = "Fence"
    STUCK = "Stuck"


@dataclass(frozen=True)
class FailsafeContext:
    """What the failsafes read (the state, the pilot's inputs, the fence) and what they may do
    (change mode, clear the pilot's overrides, announce)."""

    state: VehicleState
    params: ParamRegistry
    clock: Clock
    router: Router
    pilot: PilotInput
    fence: FenceCheck
    status: StatusText
    set_mode: Callable[[int, str], str | None]
    send_heartbeat: Callable[[], object]


class Failsafes:
    """Watches the triggers at 10 Hz and takes the actions."""

    def __init__(self, ctx: FailsafeContext) -> None:
        self._ctx = ctx
        self.active: set[Failsafe] = set()
        self.last_gcs_heartbeat_s: float | None = None
        self._low_since: dict[Failsafe, float] = {}
        self._push_start_s: float | None = None
        self._push_samples: list[tuple[float, float]] = []
        self.fence_breach_m = -math.inf
        ctx.router.subscribe("HEARTBEAT", self._on_heartbeat)

    def _on_heartbeat(self, ep, msg) -> None:
        if msg.type != mavlink.MAV_TYPE_GCS:
            return
        wanted = int(self._ctx.params["SYSID_MYGCS"])
        if wanted and msg.get_srcSystem() != wanted:
            return
        self.last_gcs_heartbeat_s = self._ctx.clock.now_s()

    def update(self, now_s: float) -> None:
        """Check every trigger; act on the ones that just fired, announce the ones that cleared."""
        v = self._ctx.state
        p = self._ctx.params
        continue_mission = p["FS_GCS_ENABLE"] == 2 and v.mode.number == ModeNumber.AUTO
        self._check(Failsafe.GCS, self._gcs_lost(now_s), not continue_mission, int(p["FS_ACTION"]))
        self._check(Failsafe.RC, self._rc_lost(now_s), v.mode.number == ModeNumber.MANUAL, int(p["FS_ACTION"]))
        self._check(Failsafe.GPS, bool(p["FS_GPS_ENABLE"]) and not v.position_ok, v.mode.needs_position, ACTION_HOLD)
        low, critical = self._battery(now_s)
        self._check(Failsafe.BATTERY_LOW, low, True, int(p["BATT_FS_LOW_ACT"]))
        self._check(Failsafe.BATTERY_CRITICAL, critical, True, int(p["BATT_FS_CRT_ACT"]))
        self._check(Failsafe.FENCE, self._fence_breached(), True, int(p["FENCE_ACTION"]))
        self._check(Failsafe.STUCK, self._stuck(now_s), v.mode.autonomous, ACTION_HOLD)

    # ------------------------------------------------------------ triggers
    def _gcs_lost(self, now_s: float) -> bool:
        p = self._ctx.params
        if not p["FS_GCS_ENABLE"] or self.last_gcs_heartbeat_s is None:
            return False
        return now_s - self.last_gcs_heartbeat_s > p["FS_GCS_TIMEOUT"]

    def _rc_lost(self, now_s: float) -> bool:
        pilot, p = self._ctx.pilot, self._ctx.params
        if not p["FS_THR_ENABLE"] or pilot.rc is None:
            return False
        if pilot.sticks(now_s).source == "gcs":
            return False
        return now_s - pilot.rc.time_s > p["FS_TIMEOUT"]

    def _battery(self, now_s: float) -> tuple[bool, bool]:
        battery = self._ctx.state.battery
        if battery is None:
            return False, False
        p = self._ctx.params
        low = self._sustained(Failsafe.BATTERY_LOW, now_s, _below(battery.voltage_v, p["BATT_LOW_VOLT"])
                              or _reached(battery.consumed_mah, p["BATT_LOW_MAH"]))
        critical = self._sustained(Failsafe.BATTERY_CRITICAL, now_s, _below(battery.voltage_v, p["BATT_CRT_VOLT"])
                                   or _reached(battery.consumed_mah, p["BATT_CRT_MAH"]))
        return low, critical

    def _sustained(self, kind: Failsafe, now_s: float, condition: bool) -> bool:
        if kind in self.active:
            return True  # a battery does not recover: stays active until restart
        if not condition:
            self._low_since.pop(kind, None)
            return False
        since = self._low_since.setdefault(kind, now_s)
        return now_s - since >= self._ctx.params["BATT_LOW_TIMER"]

    def _fence_breached(self) -> bool:
        state, p = self._ctx.state, self._ctx.params
        if not p["FENCE_ENABLE"] or not state.position_ok:
            self.fence_breach_m = -math.inf
            return False
        self.fence_breach_m = self._ctx.fence.breach_m(state.position)
        return self.fence_breach_m > p["FENCE_MARGIN"]

    @property
    def fence_alarm(self) -> bool:
        """True while the boat is more than FENCE_MARGIN outside the fence (for SYS_STATUS)."""
        return self.fence_breach_m > float(self._ctx.params["FENCE_MARGIN"])

    def _stuck(self, now_s: float) -> bool:
        v = self._ctx.state
        p = self._ctx.params
        if Failsafe.STUCK in self.active:
            return v.mode.number == ModeNumber.HOLD  # cleared once someone takes the boat out of HOLD
        pushing = v.armed and v.mode.autonomous and v.actuators.throttle * 100.0 >= p["FS_STUCK_THR"]
        if not (p["FS_STUCK_ENABLE"] and pushing and v.position_ok):
            self._push_start_s = None
            self._push_samples.clear()
            return False
        if self._push_start_s is None:
            self._push_start_s = now_s
        self._push_samples.append((v.nav.ground_speed_m_s, abs(v.nav.rates_rad_s[2])))
        if now_s - self._push_start_s < p["FS_STUCK_TIME"]:
            return False
        count = len(self._push_samples)
        mean_speed = sum(s for s, _ in self._push_samples) / count
        mean_turn = sum(r for _, r in self._push_samples) / count
        self._push_start_s = now_s
        self._push_samples.clear()
        return mean_speed < p["FS_STUCK_SPEED"] and mean_turn < STUCK_TURN_RATE_RAD_S

    # ------------------------------------------------------------ actions
    def _check(self, kind: Failsafe, condition: bool, applies: bool, action: int) -> None:
        """Fire when ``condition`` starts while it ``applies`` (armed); clear when it ends."""
        ctx = self._ctx
        if condition and kind not in self.active:
            if not (ctx.state.armed and applies):
                return
            self.active.add(kind)
            self._act(kind, action)
            ctx.send_heartbeat()
        elif not condition and kind in self.active:
            self.active.discard(kind)
            ctx.status.info(f"{kind.value} Failsafe Cleared")
            ctx.send_heartbeat()

    def _act(self, kind: Failsafe, action: int) -> None:
        ctx = self._ctx
        if action == ACTION_NONE:
            ctx.status.critical(f"{kind.value} Failsafe")
            return
        ctx.pilot.clear_overrides()
        if action == ACTION_RTL and not self._holding_for_failsafe():
            if ctx.state.mode.number == ModeNumber.RTL:
                ctx.status.critical(f"{kind.value} Failsafe: already RTL")
                return
            if ctx.set_mode(ModeNumber.RTL, f"{kind.value} failsafe") is None:
                ctx.status.critical(f"{kind.value} Failsafe: RTL")
                return
        ctx.set_mode(ModeNumber.HOLD, f"{kind.value} failsafe")
        ctx.status.critical(f"{kind.value} Failsafe: HOLD")

    def _holding_for_failsafe(self) -> bool:
        return any(k in self.active for k in (Failsafe.GPS, Failsafe.BATTERY_CRITICAL, Failsafe.STUCK))


def _below(value: float, threshold: float) -> bool:
    return threshold > 0 and math.isfinite(value) and value < threshold


def _reached(consumed_mah: float, threshold: float) -> bool:
    return threshold > 0 and math.isfinite(consumed_mah) and consumed_mah >= threshold
