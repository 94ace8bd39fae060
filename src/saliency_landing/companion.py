"""The UAV's companion computer: the mission controller flying a PX4 or ArduPilot vehicle.

:class:`Companion` steps :class:`~.mission.controller.MissionController` at 10 Hz against a
:class:`~.interfaces.mavlink.MavlinkVehicle`. Each tick it reads the vehicle's telemetry and
the station's reports (:mod:`.interfaces.mavlink.station_link`), takes the newest camera
frame, stamps it with the autopilot's clock (TIMESYNC) and pairs it with the state sample
nearest that time, and gives the controller's command to the vehicle. The autopilot flies
the takeoff to ``takeoff_altitude_m``; the controller's commands fly the rest.

The mission ends with an :class:`~.interfaces.ports.Outcome` and a reason: LANDED when the
controller cuts the motors on the deck, ABORTED when the controller gives up (after its
return home) or the vehicle's watchdog stops the setpoints (heartbeat, position, GPS, the
pilot taking over: the companion then never commands again), TIMEOUT past the plan's budget.

The local clock is read only here, at the edge: ``clock`` (monotonic seconds) and ``idle``
(wait up to dt seconds) are injected, so tests drive time.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .camera import PinholeCamera
from .config import Params, param, validate
from .interfaces.mavlink import MavlinkVehicle
from .interfaces.mavlink.station_link import PAYLOAD_ASSIST, StationDecoder, encode_assist
from .interfaces.ports import AssistRequest, CommandKind, Frame, MissionPlan, Outcome, VehicleState
from .interfaces.recording import McapRecorder, quaternion_from_rpy
from .interfaces.video import FrameFeed
from .mission.controller import MissionController
from .mission.phases import Phase
from .mission_recording import DOWN_IMAGE, record_control

CONTROL_RATE_HZ = 10.0  #: the paper's control rate


def controller_for(
    plan: MissionPlan, params: Params, camera: PinholeCamera, *, seed: int, search=None
) -> MissionController:
    """The mission controller, with its own random stream of ``seed`` (as the simulator's)."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5EA7C4]))
    return MissionController(plan, params, camera=camera, rng=rng, search=search)


@dataclass(frozen=True)
class CompanionConfig:
    """The companion's rates and ids."""

    takeoff_altitude_m: float = param(
        1.5, gt=0, le=50, unit="m", doc="the autopilot's takeoff; the controller flies above"
    )
    control_rate_hz: float = param(CONTROL_RATE_HZ, gt=0, le=50, unit="Hz", doc="controller")
    station_system_id: int = param(2, ge=1, le=255, doc="the deck station's system id")
    station_component_id: int = param(191, ge=1, le=255, doc="the deck station's component")
    history_s: float = param(3.0, gt=0, le=60, unit="s", doc="state samples kept for frames")
    abort_arrive_m: float = param(2.0, gt=0, unit="m", doc="an abort ends this near home")
    budget_margin_s: float = param(60.0, ge=0, unit="s", doc="TIMEOUT this long past budget")

    def __post_init__(self):
        validate(self)


class StateHistory:
    """The last ``span_s`` seconds of vehicle states, by their (vehicle clock) time."""

    def __init__(self, span_s: float):
        self.span_s = float(span_s)
        self._times: deque[float] = deque()
        self._states: deque[VehicleState] = deque()

    def add(self, state: VehicleState) -> None:
        """Keep ``state`` if it is newer than the newest kept."""
        if self._times and state.time_s <= self._times[-1]:
            return
        self._times.append(state.time_s)
        self._states.append(state)
        while self._times and self._times[0] < state.time_s - self.span_s:
            self._times.popleft()
            self._states.popleft()

    @property
    def latest(self) -> VehicleState | None:
        return self._states[-1] if self._states else None

    def nearest(self, time_s: float) -> VehicleState | None:
        """The kept state whose time is nearest ``time_s`` (s), or None when empty."""
        if not self._times:
            return None
        times = list(self._times)
        k = bisect.bisect_left(times, time_s)
        near = [i for i in (k - 1, k) if 0 <= i < len(times)]
        best = min(near, key=lambda i: abs(times[i] - time_s))
        return self._states[best]


@dataclass
class CompanionResult:
    """How the mission ended and the summary keys of a companion's run."""

    outcome: Outcome
    reason: str
    summary: dict[str, Any] = field(default_factory=dict)


class Companion:
    """The controller on the UAV's companion computer (see the module docstring)."""

    def __init__(
        self,
        vehicle: MavlinkVehicle,
        controller: MissionController,
        feed: FrameFeed | None,
        config: CompanionConfig | None = None,
        *,
        idle: Callable[[float], Any] | None = None,
        recorder: McapRecorder | None = None,
    ):
        self.vehicle, self.controller, self.feed = vehicle, controller, feed
        self.recorder = recorder  #: an open McapRecorder (origin = home), or None
        self.config = config or CompanionConfig()
        self.clock = vehicle.clock  #: the vehicle's injected monotonic clock, seconds
        self._idle = idle or vehicle.link.wait  #: wait up to dt seconds for data
        self.history = StateHistory(self.config.history_s)
        self.time_origin_s: float | None = None  #: the vehicle's boot time at the first tick
        self.handed_over = False  #: the takeoff is done, the controller's commands fly
        self.result: CompanionResult | None = None
        self.events: list[dict[str, Any]] = []
        self.ticks = 0
        self.frames_used = 0
        self._last_frame_s = -math.inf
        self._last_t = -math.inf
        self._inbox: list = []
        self._next_tick_s: float | None = None
        self.station_decoder = StationDecoder(  #: the station's reports, plans reassembled
            station_system_id=self.config.station_system_id,
            station_component_id=self.config.station_component_id,
            us=(vehicle.link.config.system_id, vehicle.link.config.component_id),
        )

    # ----------------------------------------------------------------- the loop

    def run(self) -> CompanionResult:
        """Tick until the mission ends; return its outcome."""
        while self.result is None:
            self.step()
        return self.result

    def step(self) -> CompanionResult | None:
        """One control tick, then keep the link serviced until the next one is due."""
        if self.result is not None:
            return self.result
        if self._next_tick_s is None:
            self._start()
        self._next_tick_s = max(self._next_tick_s, self.clock()) + 1.0 / self.config.control_rate_hz
        self._collect()
        self._tick()
        while self.result is None and self.clock() < self._next_tick_s:
            self._idle(
                min(self._next_tick_s - self.clock(), 0.5 / self.vehicle.config.setpoint_rate_hz)
            )
            self._collect()
            self._check_stop()
        return self.result

    def _start(self) -> None:
        v = self.vehicle
        state = v.state()
        if state is None:
            raise RuntimeError("the vehicle has no state: call wait_ready() first")
        self.time_origin_s = state.time_s
        v.takeoff(self.config.takeoff_altitude_m)
        self._next_tick_s = self.clock()

    def _collect(self) -> None:
        """Poll the vehicle: its states into the history, the station's reports into the inbox."""
        v = self.vehicle
        messages = v.poll()
        self._inbox += self.station_decoder.decode(
            messages, time_origin_s=self.time_origin_s or 0.0
        )
        state = v.state(time_origin_s=self.time_origin_s or 0.0)
        if state is not None:
            self.history.add(state)

    def _frame(self) -> tuple[Frame | None, VehicleState | None]:
        """The newest unused frame on mission time, with the state nearest it."""
        got = None if self.feed is None else self.feed.latest()
        if got is None or got[0] <= self._last_frame_s:
            return None, None
        capture_s, frame = got
        boot_s = self.vehicle.vehicle_time_s(capture_s)
        if boot_s is None:  # no TIMESYNC yet: the frame cannot be placed in time
            return None, None
        self._last_frame_s = capture_s
        t = boot_s - self.time_origin_s
        state = self.history.nearest(t)
        self.frames_used += 1
        return Frame(time_s=t, image=frame.image, camera=frame.camera), state

    def _tick(self) -> None:
        if self._check_stop():
            return
        frame, state = self._frame()
        state = state or self.history.latest
        if state is None:
            return
        t = max(state.time_s, self._last_t)
        self._last_t = t
        messages, self._inbox = self._inbox, []
        out = self.controller.step(t, state, frame, messages)
        self.ticks += 1
        for tr in out.transitions:
            self.events.append({"kind": "transition", **tr.to_json()})
        for ev in out.events:
            self.events.append({"kind": "event", **ev})
        for msg in out.messages:
            if isinstance(msg, AssistRequest):
                self._send_assist(msg)
        if self.recorder is not None:
            self._record(t, state, frame, out)
        self._command(t, out.command)

    def _record(self, t: float, state: VehicleState, frame: Frame | None, out) -> None:
        """The step's frame, the UAV's pose and position, and the controller's output."""
        rec = self.recorder
        if frame is not None:
            rec.image(DOWN_IMAGE, t, frame.image, frame_id="down_camera")
        p = [float(v) for v in state.position_enu_m]
        rec.pose("/uav/pose", t, p, quaternion_from_rpy(0.0, 0.0, float(state.yaw_rad)))
        rec.location("/uav/location", t, p, frame_id="uav", heading_rad=float(state.yaw_rad))
        record_control(rec, t, out, framed=frame is not None)

    def _command(self, t: float, command) -> None:
        v, ctrl = self.vehicle, self.controller
        if not self.handed_over:
            latest = self.history.latest
            climbed = latest.position_enu_m[2] >= self.config.takeoff_altitude_m - 0.3
            if not climbed:
                return
            self.handed_over = True
            self.events.append({"kind": "handover", "time_s": round(t, 3)})
        if command.kind is CommandKind.DISARM:
            v.apply(command)
            self._end(t, Outcome.LANDED, "the controller cut the motors on the deck")
            return
        if not v.apply(command):
            self._check_stop()
            return
        if ctrl.phase == Phase.ABORT:
            home_error = np.hypot(*self.history.latest.position_enu_m[:2])
            if home_error <= self.config.abort_arrive_m:
                v.release()  # ArduPilot holds in GUIDED; PX4 falls to its offboard-loss action
                self._end(t, Outcome.ABORTED, ctrl.abort_reason or "aborted")
        elif t > ctrl.plan.budget_s + self.config.budget_margin_s:
            v.release()
            self._end(t, Outcome.TIMEOUT, f"mission time {t:.0f} s past the budget")

    def _check_stop(self) -> bool:
        stop = self.vehicle.safety_stop
        if stop is None or self.result is not None:
            return self.result is not None
        t = self.history.latest.time_s if self.history.latest else 0.0
        self._end(t, Outcome.ABORTED, f"safety stop: {stop.reason} ({stop.detail})")
        return True

    def _send_assist(self, request: AssistRequest) -> None:
        v, cfg = self.vehicle, self.config
        boot_s = v.vehicle_time_s()
        if boot_s is None:
            return
        length, payload = encode_assist(request, boot_s)
        v.link.send(
            v.link.mav.tunnel_encode(
                cfg.station_system_id, cfg.station_component_id, PAYLOAD_ASSIST, length, payload
            )
        )

    def _end(self, t: float, outcome: Outcome, reason: str) -> None:
        self.events.append({"kind": "end", "time_s": round(t, 3), "outcome": str(outcome)})
        if self.recorder is not None:
            self.recorder.log(t, f"{outcome}: {reason}", name="end")
        self.result = CompanionResult(outcome, reason, self.summary(t, outcome, reason))

    def summary(self, t: float, outcome: Outcome, reason: str) -> dict[str, Any]:
        """The summary.json keys of the mission so far, with the link's counters."""
        ctrl = self.controller
        stop = self.vehicle.safety_stop
        return {
            "outcome": outcome,
            "reason": reason,
            "safety_stop": None if stop is None else str(stop.reason),
            "flavour": None if self.vehicle.profile is None else str(self.vehicle.profile.flavour),
            "mission_time_s": round(float(t), 2),
            "sites_visited": ctrl.sites_visited,
            "inspections": ctrl.inspections,
            "time_to_find_s": ctrl.time_found_s,
            "frames_processed": ctrl.frames_processed,
            "abort_reason": ctrl.abort_reason,
            "final_phase": ctrl.phase.value,
            "control_ticks": self.ticks,
            "mavlink": self.vehicle.counters(),
        }
