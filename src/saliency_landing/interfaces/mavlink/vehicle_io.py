"""The vehicle adapter's I/O loop: telemetry in, heartbeat, TIMESYNC and setpoints out.

:class:`VehicleIO` reads one vehicle's messages into :class:`~.telemetry.Telemetry` and
:class:`~saliency_landing.interfaces.ports.VehicleState` (ENU), answers and sends
``TIMESYNC``, sends our ``HEARTBEAT``, re-sends the current ``SET_POSITION_TARGET_LOCAL_NED``
at ``setpoint_rate_hz`` and runs the watchdog (:mod:`.watchdog`), which stops the setpoints
for good when the link or the pilot says so. The commands are :class:`~.vehicle.MavlinkVehicle`'s.

Time: :meth:`poll` and the waits read the injected monotonic ``clock`` (seconds) only for
timeouts and rates; states carry the vehicle's ``time_boot_ms``, and :meth:`vehicle_time_s`
maps a local time onto the vehicle's clock through ``TIMESYNC``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...config import param, validate
from ...geo import LocalFrame
from ..ports import VehicleState
from .autopilots import AutopilotProfile, Mode, profile_for
from .commands import AckPolicy
from .frames import LocalNedFrame
from .link import MavlinkLink
from .setpoints import LocalNedTarget
from .telemetry import Telemetry
from .timesync import TimeSync
from .watchdog import SafetyStop, Watchdog, WatchdogLimits

MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4


@dataclass(frozen=True)
class VehicleConfig:
    """The vehicle adapter's targets, rates, timeouts and safety limits."""

    target_system: int = param(1, ge=1, le=255, doc="the autopilot's system id")
    target_component: int = param(1, ge=1, le=255, doc="the autopilot's component id")
    setpoint_rate_hz: float = param(20.0, ge=10, le=100, unit="Hz", doc="setpoint re-send rate")
    telemetry_rate_hz: float = param(20.0, gt=0, le=100, unit="Hz", doc="position, attitude")
    status_rate_hz: float = param(2.0, gt=0, le=50, unit="Hz", doc="GPS, battery, home, landed")
    timesync_rate_hz: float = param(1.0, gt=0, le=10, unit="Hz", doc="TIMESYNC requests")
    ack_timeout_s: float = param(0.5, gt=0, le=10, unit="s", doc="wait for each ack")
    command_attempts: int = param(3, ge=1, le=10, doc="sends of a command before it fails")
    in_progress_timeout_s: float = param(5.0, gt=0, le=60, unit="s", doc="after IN_PROGRESS")
    mode_confirm_timeout_s: float = param(2.0, gt=0, le=30, unit="s", doc="heartbeat shows mode")
    connect_timeout_s: float = param(10.0, gt=0, le=300, unit="s", doc="first heartbeat")
    offboard_prestream_s: float = param(1.0, ge=0, le=10, unit="s", doc="PX4 setpoints first")
    heartbeat_timeout_s: float = param(2.0, gt=0, le=10, unit="s", doc="watchdog: link silent")
    position_timeout_s: float = param(1.0, gt=0, le=10, unit="s", doc="watchdog: position age")
    min_gps_fix: int = param(3, ge=0, le=6, doc="watchdog: lowest GPS_RAW_INT.fix_type")

    def __post_init__(self):
        validate(self)


class VehicleIO:
    """One vehicle's telemetry and streams over a :class:`~.link.MavlinkLink`."""

    def __init__(
        self,
        link: MavlinkLink,
        config: VehicleConfig | None = None,
        *,
        geo_frame: LocalFrame | None = None,
        clock: Callable[[], float] | None = None,
        idle: Callable[[float], Any] | None = None,
    ):
        self.link = link
        self.config = config or VehicleConfig()
        self.geo_frame = geo_frame
        self.clock = clock or link.clock
        self._idle = idle or link.wait  #: how to wait up to dt seconds for data
        cfg = self.config
        self.telemetry = Telemetry(cfg.target_system, cfg.target_component)
        self.timesync = TimeSync()
        limits = WatchdogLimits(cfg.heartbeat_timeout_s, cfg.position_timeout_s, cfg.min_gps_fix)
        self.watchdog = Watchdog(limits)
        self.policy = AckPolicy(cfg.ack_timeout_s, cfg.command_attempts, cfg.in_progress_timeout_s)
        self.profile: AutopilotProfile | None = None
        self.control_mode: Mode | None = None  #: the mode we put the vehicle in, while ours
        self._control_since_s = 0.0
        self._target: LocalNedTarget | None = None
        self._acks: deque[Any] = deque()
        self._start_s = self.clock()
        self._next_send = {"heartbeat": self._start_s, "timesync": self._start_s, "setpoint": 0.0}
        self.setpoints_sent = 0

    # ----------------------------------------------------------------- the loop

    def poll(self) -> list[Any]:
        """Read every waiting message, keep the streams going; return the messages read.

        Sends our HEARTBEAT and TIMESYNC at their rates and the current setpoint at
        ``setpoint_rate_hz`` while streaming; the watchdog runs whenever we stream or
        control. Non-blocking.
        """
        now = self.clock()
        messages = self.link.receive()
        for msg in messages:
            self._handle(msg, now)
        self._check_safety(now)
        self._send_due(now)
        return messages

    def _handle(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        mine = self.telemetry.update(msg, now)
        if kind == "COMMAND_ACK" and mine and self._addressed_to_us(msg):
            self._acks.append(msg)
        elif kind == "TIMESYNC" and mine:
            if msg.tc1 == 0:
                self.link.send(self.link.mav.timesync_encode(*self.timesync.answer(msg.ts1, now)))
            else:
                self.timesync.on_reply(msg.tc1, msg.ts1, now)
        elif kind == "HEARTBEAT" and mine and self.profile is None:
            self.profile = profile_for(int(msg.autopilot))

    def _addressed_to_us(self, msg: Any) -> bool:
        ours = (self.link.config.system_id, self.link.config.component_id)
        ts, tc = getattr(msg, "target_system", 0), getattr(msg, "target_component", 0)
        return (ts in (0, ours[0])) and (tc in (0, ours[1]))

    def _send_due(self, now: float) -> None:
        due = self._next_send
        if now >= due["heartbeat"]:
            self.link.send(
                self.link.mav.heartbeat_encode(
                    MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE
                )
            )
            due["heartbeat"] = now + 1.0 / self.link.config.heartbeat_rate_hz
        if now >= due["timesync"]:
            self.link.send(self.link.mav.timesync_encode(*TimeSync.request(now)))
            due["timesync"] = now + 1.0 / self.config.timesync_rate_hz
        if self._target is not None and now >= due["setpoint"]:
            self._send_setpoint(now)

    def _send_setpoint(self, now: float) -> None:
        cfg, target = self.config, self._target
        boot_ms = int((now - self._start_s) * 1000) & 0xFFFFFFFF
        self.link.send(
            self.link.mav.set_position_target_local_ned_encode(
                boot_ms, cfg.target_system, cfg.target_component, *target.encode_args()
            )
        )
        self.setpoints_sent += 1
        self._next_send["setpoint"] = now + 1.0 / cfg.setpoint_rate_hz

    def _check_safety(self, now: float) -> None:
        if self._target is None and self.control_mode is None:
            return
        mode = self.telemetry.custom_mode
        name = self.profile.mode_name(mode) if (self.profile and mode is not None) else ""
        stop = self.watchdog.check(
            now,
            self.telemetry,
            control_mode=self.control_mode,
            control_since_s=self._control_since_s,
            mode_name=name,
        )
        if stop is not None:
            self._target = None
            self.control_mode = None

    def spin(self, duration_s: float) -> None:
        """Keep polling for ``duration_s`` seconds of the injected clock."""
        end = self.clock() + duration_s
        self.wait_for(lambda: False, end - self.clock())

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        """Poll until ``predicate()`` holds (True) or ``timeout_s`` passes (False)."""
        deadline = self.clock() + timeout_s
        while True:
            self.poll()
            if predicate():
                return True
            now = self.clock()
            if now >= deadline:
                return False
            self._idle(min(deadline - now, 0.5 / self.config.setpoint_rate_hz))

    # ----------------------------------------------------------------- state

    @property
    def safety_stop(self) -> SafetyStop | None:
        """Why we stopped commanding (latched), or None."""
        return self.watchdog.tripped

    @property
    def frame(self) -> LocalNedFrame | None:
        """The ENU <-> local NED frame, once ``HOME_POSITION`` is known."""
        return self.telemetry.local_frame(self.geo_frame)

    def state(self, *, time_origin_s: float = 0.0) -> VehicleState | None:
        """The latest VehicleState (ENU), or None until home, position and attitude arrived."""
        frame = self.frame
        if frame is None:
            return None
        return self.telemetry.vehicle_state(frame, time_origin_s=time_origin_s)

    def vehicle_time_s(self, local_s: float | None = None) -> float | None:
        """The vehicle's boot-clock seconds at local time ``local_s`` (now), or None."""
        return self.timesync.vehicle_time_s(self.clock() if local_s is None else local_s)

    @property
    def streaming(self) -> bool:
        """Whether a setpoint is being re-sent."""
        return self._target is not None

    def counters(self) -> dict[str, Any]:
        """The link's counters with the setpoints sent and the safety stop, if any."""
        out = self.link.counters()
        out["setpoints_sent"] = self.setpoints_sent
        stop = self.watchdog.tripped
        out["safety_stop"] = (
            None if stop is None else {"reason": str(stop.reason), "detail": stop.detail}
        )
        return out
