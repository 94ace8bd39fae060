"""Safe at the edge: when to stop sending setpoints, and why (a typed, latched reason).

The checks (issue: heartbeat silent 2 s, position older than 1 s, GPS fix lost, the pilot
taking over by a mode change or RC override, disarmed under us) read
:class:`~.telemetry.Telemetry` and a local monotonic time in seconds. Once tripped, the
watchdog stays tripped: the adapter never resumes commanding on its own.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .autopilots import Mode
from .telemetry import Telemetry


class SafetyReason(enum.StrEnum):
    """Why the adapter stopped commanding the vehicle."""

    HEARTBEAT_LOST = "heartbeat lost"
    POSITION_STALE = "position stale"
    GPS_FIX_LOST = "gps fix lost"
    MODE_CHANGED = "mode changed"  #: the pilot (or a failsafe) left our mode
    RC_OVERRIDE = "rc override"  #: pilot input seen on the link
    DISARMED = "disarmed"  #: disarmed while we were in control


@dataclass(frozen=True)
class SafetyStop:
    """A tripped watchdog: the reason, a readable detail and the local time it tripped."""

    reason: SafetyReason
    detail: str
    local_time_s: float


@dataclass(frozen=True)
class WatchdogLimits:
    """The watchdog's thresholds."""

    heartbeat_timeout_s: float = 2.0
    position_timeout_s: float = 1.0
    min_fix_type: int = 3  #: GPS_FIX_TYPE_3D_FIX


class Watchdog:
    """Checks the link and the vehicle while we command it; latches the first failure."""

    def __init__(self, limits: WatchdogLimits | None = None):
        self.limits = limits or WatchdogLimits()
        self.tripped: SafetyStop | None = None

    def check(
        self,
        now_s: float,
        telemetry: Telemetry,
        *,
        control_mode: Mode | None,
        control_since_s: float,
        mode_name: str = "",
    ) -> SafetyStop | None:
        """The (latched) stop, or None while everything is fresh and ours.

        ``control_mode`` is the mode we put the vehicle in (None: not in control, then only
        the link checks apply); ``control_since_s`` the local time we took control.
        """
        if self.tripped is None:
            found = self._find(now_s, telemetry, control_mode, control_since_s, mode_name)
            if found is not None:
                self.tripped = SafetyStop(found[0], found[1], now_s)
        return self.tripped

    def _find(self, now_s, t: Telemetry, mode: Mode | None, since_s: float, mode_name: str):
        lim = self.limits
        hb_s = t.received_s("HEARTBEAT")
        if hb_s is None or now_s - hb_s >= lim.heartbeat_timeout_s:
            age = "never" if hb_s is None else f"{now_s - hb_s:.2f} s ago"
            return SafetyReason.HEARTBEAT_LOST, f"last heartbeat {age}"
        pos_s = t.received_s("LOCAL_POSITION_NED")
        if pos_s is None or now_s - pos_s > lim.position_timeout_s:
            age = "never" if pos_s is None else f"{now_s - pos_s:.2f} s ago"
            return SafetyReason.POSITION_STALE, f"last position {age}"
        boot_s, latest = t.position_boot_s, t.latest_boot_s
        if boot_s is not None and latest is not None and latest - boot_s > lim.position_timeout_s:
            return SafetyReason.POSITION_STALE, f"position {latest - boot_s:.2f} s behind"
        fix = t.gps_fix_type
        if fix is None or fix < lim.min_fix_type:
            return SafetyReason.GPS_FIX_LOST, f"gps fix_type = {fix}"
        if mode is None:
            return None
        if t.custom_mode is None or not mode.matches(t.custom_mode):
            return SafetyReason.MODE_CHANGED, f"mode {mode_name or t.custom_mode}, ours {mode.name}"
        if t.pilot_input_s is not None and t.pilot_input_s >= since_s:
            return SafetyReason.RC_OVERRIDE, "pilot input on the link"
        if not t.armed:
            return SafetyReason.DISARMED, "the vehicle disarmed"
        return None
