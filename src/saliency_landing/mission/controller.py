"""The UAV's mission: an explicit state machine over the paper's behaviours (Sec. III-VI).

``MissionController.step(time_s, state, frame, messages)`` is pure logic: it takes the
autopilot's estimated :class:`VehicleState`, an optional down-camera frame and the
messages the link delivered, and returns an :class:`AutopilotCommand`, messages to
send, the phase transitions (each with a reason) and what perception saw. It imports
nothing from the simulator, pymavlink or a clock, so the same controller flies the
simulator and a real autopilot.

Phases::

    TAKEOFF_LEARN -> TRANSIT -> TASK -> RETURN -> LOCAL_SEARCH <-> GLOBAL_SEARCH
                                                   |    ^
                                                   v    | rejected (eq. 15)
                                                 CLOSE_IN -> PREP_DESCENT -> ASSISTED_LANDING -> LANDED
    any search phase -> ABORT (time or battery budget, or search exhausted)
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..camera import PinholeCamera
from ..config import Params
from ..geo import LocalFrame, grid_from_params
from ..interfaces.ports import (
    AssistRequest,
    AutopilotCommand,
    CommandKind,
    Message,
    MissionPlan,
    PositionReport,
    RelativePoseReport,
    VehicleState,
)
from ..perception.appearance import AppearanceMemory
from ..perception.helipad import RING_OUTER, HelipadDetection, HelipadDetector, InspectionDecision
from ..perception.objects import SalientObject, find_objects
from ..perception.saliency import SaliencyMaps, SaliencyModel
from ..perception.tracking import SaliencyTracker, TrackResult
from ..search.patterns import make_search
from .candidates import Candidate, CandidateBook
from .glint import GlintZone


class Phase(enum.Enum):
    """The controller's states."""

    TAKEOFF_LEARN = "takeoff_learn"
    TRANSIT = "transit"
    TASK = "task"
    RETURN = "return"
    GLOBAL_SEARCH = "global_search"
    LOCAL_SEARCH = "local_search"
    CLOSE_IN = "close_in"
    PREP_DESCENT = "prep_descent"
    ASSISTED_LANDING = "assisted_landing"
    LANDED = "landed"
    ABORT = "abort"


TERMINAL_PHASES = frozenset({Phase.LANDED, Phase.ABORT})
#: phases at the search altitude whose frames teach the glint's radius (GlintZone)
_GLINT_LEARN_PHASES = frozenset(
    {Phase.TRANSIT, Phase.TASK, Phase.RETURN, Phase.GLOBAL_SEARCH, Phase.LOCAL_SEARCH}
)


@dataclass(frozen=True)
class Transition:
    """One state change, with its reason."""

    time_s: float
    source: Phase
    target: Phase
    reason: str
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "time_s": round(self.time_s, 3),
            "from": self.source.value,
            "to": self.target.value,
            "reason": self.reason,
            **self.data,
        }


@dataclass
class PerceptionDebug:
    """What perception computed on this step's frame (for figures and the detector's statistics)."""

    maps: SaliencyMaps | None = None
    track: TrackResult | None = None
    detection: HelipadDetection | None = None
    detector_ran: bool = False
    objects: list[SalientObject] = field(default_factory=list)
    learned: bool = False


@dataclass
class ControllerOutput:
    """One control step's results."""

    command: AutopilotCommand
    messages: list[Message]
    transitions: list[Transition]
    events: list[dict[str, Any]]
    perception: PerceptionDebug


class _RelativeFilter:
    """Kalman filter on the UAV's position relative to the helipad (ENU), per axis.

    The relative velocity is an input (the UAV's own velocity estimate minus the ASV's
    reported velocity); the station's reports are measurements, propagated over their
    link latency. The model is linear, so the EKF of Sec. VI reduces to this filter.
    """

    def __init__(self, process_std_mps: float = 0.1, meas_std_m: float = 0.03):
        self.q = process_std_mps**2
        self.r = meas_std_m**2
        self.p = np.zeros(3)
        self.var = np.full(3, np.inf)

    @property
    def initialised(self) -> bool:
        return bool(np.all(np.isfinite(self.var)))

    def predict(self, dt: float, rel_velocity: np.ndarray) -> None:
        if self.initialised:
            self.p = self.p + rel_velocity * dt
            self.var = self.var + self.q * dt

    def update(self, measurement: np.ndarray) -> None:
        if not self.initialised:
            self.p = measurement.astype(np.float64).copy()
            self.var = np.full(3, self.r)
            return
        gain = self.var / (self.var + self.r)
        self.p = self.p + gain * (measurement - self.p)
        self.var = (1 - gain) * self.var


class MissionController:
    """The UAV side of the paper's system (see the module docstring for the phases)."""

    #: the control period the paper's system runs at (10 Hz)
    control_dt_s = 0.1

    def __init__(
        self,
        plan: MissionPlan,
        params: Params | None = None,
        *,
        camera: PinholeCamera,
        rng: np.random.Generator,
        search: str | None = None,
    ):
        """``search`` names the global search strategy; ``None`` takes ``params.search.strategy``."""
        self.plan = plan
        self.params = params or Params()
        p = self.params
        self.camera = camera
        self.frame = LocalFrame(plan.home_lat_deg, plan.home_lon_deg)
        self.grid = grid_from_params(p.search, camera=camera, altitude_m=p.mission.a_h)
        self.search_strategy = search or p.search.strategy
        self.search = make_search(
            self.search_strategy, self.grid, p.search, rng=rng, frame=self.frame
        )
        self.saliency = SaliencyModel(p.saliency)
        self.memory = AppearanceMemory(p.appearance, map_names=self.saliency.map_names)
        self.tracker = SaliencyTracker(p.tracking)
        self.detector = HelipadDetector(camera, p.helipad)
        self.decision = InspectionDecision(p.helipad)
        self.filter = _RelativeFilter()

        self.phase = Phase.TAKEOFF_LEARN
        self.phase_start_s = 0.0
        self.sub = ""  # sub-step inside a phase
        self.last_time_s: float | None = None
        self.pad_z0: float | None = None
        self.hold_xy: np.ndarray | None = None
        self.yaw_rad: float = 0.0
        self.last_known_enu = np.zeros(2)
        self.last_report_s: float | None = None

        self.sites_visited = 0
        self._overflown_cell: tuple[int, int] | None = None  #: the latest cell overflown
        self.sightings = 0  #: objects seen clear but unconfirmed (:meth:`_sighting`)
        self.hops = 0  #: confirmation hops flown (:meth:`_confirm_hop`)
        self._datum_site: int | None = None  #: the site of the last known position, until looked
        self._retry: Candidate | None = None  # a soft-rejected candidate to inspect again
        self._hop_state: str | None = None
        self._hop_deadline_s = 0.0  #: a hop or sweep still flying then ends (:meth:`_start_hop`)
        self.inspections = 0
        self.frames_processed = 0
        self.time_found_s: float | None = None
        self.abort_reason: str | None = None
        self.vantage_points: list[dict[str, Any]] = []
        self.inspection_log: list[dict[str, Any]] = []

        mp = p.mission
        self.book = CandidateBook(
            min_baseline_m=mp.confirm_baseline_m,
            max_spread_ratio=mp.confirm_spread_ratio,
            min_persistence=mp.confirm_min_persistence,
            min_observations=mp.confirm_min_observations,
            strong_observations=mp.confirm_strong_observations,
            reject_radius_m=mp.reject_radius_m,
            reject_memory_s=mp.reject_memory_s,
        )
        self.glint = GlintZone(
            camera,
            plan.sun_enu,
            default_deg=mp.glint_tilt_deg,
            margin_deg=mp.glint_margin_deg,
            excess_dn=mp.glint_excess_dn,
            min_frames=mp.glint_min_frames,
        )
        # The sun is fixed for the mission: its zenith angle and horizontal direction for the
        # sunward hover (_sunward_offset), once; None when unknown or overhead.
        sun = plan.sun_enu
        self._sun_xy: tuple[float, np.ndarray, float] | None = None
        if sun is not None and math.hypot(sun[0], sun[1]) >= 1e-6:
            zenith = math.degrees(math.acos(min(1.0, float(sun[2]))))
            self._sun_xy = (zenith, np.asarray(sun[:2], dtype=np.float64), math.hypot(*sun[:2]))
        self._last_objects: list[tuple[np.ndarray, SalientObject]] = []
        self._current: Candidate | None = None
        self._vantage_enu: np.ndarray | None = None
        self._cell_enu: np.ndarray | None = None  #: centre of the vantage point's cell
        self._sweep_end: np.ndarray | None = None  #: where its glint sweep ends (or None)
        #: where G_v is centred instead of the UAV (the swept cell's centre; None: the UAV)
        self._search_anchor: np.ndarray | None = None
        self._search_yaw = 0.0  #: the heading held at a_h between sweeps (search_yaw)
        self._site_frames = 0
        self._target_xy: np.ndarray | None = None
        self._last_pose_s: float | None = None
        self._asv_velocity = np.zeros(3)
        self._last_assist_s = -math.inf
        self._lost_since_s: float | None = None
        self._acquire_frames = 0
        self._approach_unseen_s: float | None = None
        self._track_size0 = (1.0, 1.0)
        self._phase1_start_s = 0.0
        self._pending_pose: RelativePoseReport | None = None
        self._transitions: list[Transition] = []
        self._events: list[dict[str, Any]] = []
        self._messages: list[Message] = []

    # ------------------------------------------------------------------ public

    @property
    def finished(self) -> bool:
        """True once the controller has landed (motors cut) or aborted."""
        return self.phase in TERMINAL_PHASES

    def step(
        self,
        time_s: float,
        state: VehicleState,
        frame: np.ndarray | None,
        messages: list | tuple = (),
    ) -> ControllerOutput:
        """One control tick: returns the autopilot command and what to send over the link."""
        if not math.isfinite(time_s):
            raise ValueError(f"time_s must be finite, got {time_s!r}")
        dt = self.control_dt_s if self.last_time_s is None else max(1e-3, time_s - self.last_time_s)
        self.last_time_s = time_s
        self._transitions, self._events, self._messages = [], [], []
        debug = PerceptionDebug()
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        if self.pad_z0 is None:  # the UAV starts on the helipad
            self.pad_z0 = float(pos[2])
            self.hold_xy = pos[:2].copy()
            self.yaw_rad = float(state.yaw_rad)
        self._handle_messages(time_s, messages)
        anchor = pos[:2] if self._search_anchor is None else self._search_anchor
        self.search.step(min(dt, 0.5 * self.params.search.tau_s), uav_enu_m=anchor)
        if frame is not None:
            self.frames_processed += 1
            if (
                self.params.mission.glint_learn
                and self.phase in _GLINT_LEARN_PHASES
                and pos[2] - self.pad_z0 >= 0.9 * self.params.mission.a_h
            ):
                self.glint.add(frame, float(state.yaw_rad))
                if self.glint.frames == self.glint.min_frames:  # just learned
                    self._event(
                        time_s,
                        "glint",
                        radius_deg=round(self.glint.radius_deg, 1),
                        frames=self.glint.frames,
                    )
        self._check_budget(time_s, state)
        handler = getattr(self, f"_do_{self.phase.value}")
        command = handler(time_s, state, frame, debug)
        return ControllerOutput(command, self._messages, self._transitions, self._events, debug)

    def summary(self) -> dict[str, Any]:
        """Counters for the mission summary."""
        return {
            "sites_visited": self.sites_visited,
            "inspections": self.inspections,
            "time_to_find_s": self.time_found_s,
            "frames_processed": self.frames_processed,
            "phase": self.phase.value,
            "abort_reason": self.abort_reason,
        }

    # ------------------------------------------------------------------ helpers

    def _go(self, time_s: float, target: Phase, reason: str, **data: Any) -> None:
        self._transitions.append(Transition(time_s, self.phase, target, reason, data))
        self.phase = target
        self.phase_start_s = time_s
        self.sub = ""

    def _event(self, time_s: float, kind: str, **data: Any) -> None:
        self._events.append({"time_s": round(time_s, 3), "event": kind, **data})

    def _altitude(self, state: VehicleState) -> float:
        """Height of the camera above the helipad's deck plane (baro/GPS z minus the deck at takeoff)."""
        assert self.pad_z0 is not None
        return max(0.05, float(state.position_enu_m[2]) - self.pad_z0)

    def _z_for(self, altitude_m: float) -> float:
        assert self.pad_z0 is not None
        return self.pad_z0 + altitude_m

    def _goto(self, xy, altitude_m: float, speed_mps: float | None = None, camera: bool = False):
        target = np.array([xy[0], xy[1], self._z_for(altitude_m)], dtype=np.float64)
        return AutopilotCommand(
            CommandKind.POSITION,
            position_enu_m=target,
            yaw_rad=self.yaw_rad,
            max_speed_mps=speed_mps or self.plan.cruise_speed_mps,
            camera_on=camera,
        )

    def _velocity(
        self,
        state: VehicleState,
        target_xy,
        vz: float,
        *,
        gain: float = 0.6,
        vmax: float = 2.0,
        feed_forward=None,
        camera: bool = True,
    ):
        """Velocity setpoint: P on the horizontal error (clipped) plus feed-forward, and a vertical speed."""
        err = np.asarray(target_xy, dtype=np.float64) - np.asarray(
            state.position_enu_m[:2], dtype=np.float64
        )
        v = gain * err
        n = float(np.hypot(*v))
        if n > vmax:
            v *= vmax / n
        if feed_forward is not None:
            v = v + np.asarray(feed_forward, dtype=np.float64)[:2]
        return AutopilotCommand(
            CommandKind.VELOCITY,
            velocity_enu_mps=np.array([v[0], v[1], vz]),
            yaw_rad=self.yaw_rad,
            camera_on=camera,
        )

    def _ground_point(self, state: VehicleState, pixel, height_m: float) -> np.ndarray:
        return self.camera.pixel_to_ground(
            np.asarray(pixel, dtype=np.float64)[None, :],
            altitude_m=max(0.5, height_m),
            position_enu=np.asarray(state.position_enu_m[:2], dtype=np.float64),
            yaw_rad=float(state.yaw_rad),
        )[0]

    def _pad_box(self, det: HelipadDetection) -> tuple[int, int, int, int]:
        """The helipad square's box around a detected ring (ring outer radius = RING_OUTER * side)."""
        half = det.radius_px / (2 * RING_OUTER)
        cx, cy = det.center_px
        side = max(2, round(2 * half))
        return (round(cx - half), round(cy - half), side, side)

    def _saliency(
        self, frame: np.ndarray, altitude_m: float, debug: PerceptionDebug
    ) -> SaliencyMaps:
        entry = self.memory.recall(altitude_m)
        weights = None if entry is None else entry.weights
        maps = self.saliency.compute(frame, weights=weights)
        debug.maps = maps
        return maps

    def _handle_messages(self, time_s: float, messages) -> None:
        for msg in messages:
            if isinstance(msg, PositionReport):
                x, y = self.frame.latlon_to_enu(msg.lat_deg, msg.lon_deg)
                self.last_known_enu = np.array([float(x), float(y)])
                self.last_report_s = msg.sent_time_s
                self.search.report(self.last_known_enu)
            elif isinstance(msg, RelativePoseReport):
                if self._last_pose_s is None or msg.sent_time_s > self._last_pose_s:
                    self._pending_pose = msg
                    self._last_pose_s = msg.sent_time_s
                    self._asv_velocity = np.asarray(msg.asv_velocity_enu_mps, dtype=np.float64)

    def _check_budget(self, time_s: float, state: VehicleState) -> None:
        if self.phase not in (
            Phase.RETURN,
            Phase.GLOBAL_SEARCH,
            Phase.LOCAL_SEARCH,
            Phase.CLOSE_IN,
        ):
            return
        home_dist = float(np.hypot(*state.position_enu_m[:2]))
        needed = self.params.mission.battery_reserve_s + home_dist / self.plan.cruise_speed_mps
        remaining = self.plan.budget_s - time_s
        if remaining < needed:
            self.abort_reason = f"time budget: {remaining:.0f} s left, {needed:.0f} s needed to get home with the reserve"
        elif state.battery_fraction < needed / max(self.plan.budget_s, 1.0):
            self.abort_reason = f"battery at {100 * state.battery_fraction:.0f}%"
        elif (
            self.sites_visited >= self.params.mission.max_sites
            and self.phase == Phase.GLOBAL_SEARCH
        ):
            self.abort_reason = f"search exhausted after {self.sites_visited} vantage points"
        if self.abort_reason:
            self._go(time_s, Phase.ABORT, self.abort_reason)

    # ------------------------------------------------------------------ phases

    def _do_takeoff_learn(self, t, state, frame, debug):
        mp = self.params.mission
        a = self._altitude(state)
        if frame is not None and a >= mp.learn_min_altitude_m:
            maps = self.saliency.compute(frame, weights=self.memory.current_weights)
            debug.maps = maps
            box = None
            if a <= mp.a_m:
                debug.detector_ran = True
                det = self.detector.detect(frame, a)
                debug.detection = det
                if det is not None:
                    box = self._pad_box(det)
                    self.tracker.init(box)
                    self.sub = "detector"
            if box is None and self.sub in ("detector", "camshift"):
                # the helipad's size at this altitude bounds the window (f L / a, plus margin for its ASV)
                pad_px = self.camera.size_px(self.params.helipad.size_m, a)
                tr = self.tracker.update(maps, max_size_px=(2.5 * pad_px + 8.0, 2.5 * pad_px + 8.0))
                debug.track = tr
                if not tr.lost:
                    box = tr.box_px
                    self.sub = "camshift"
            if box is not None:
                debug.learned = self.memory.observe(maps, box, a)
        if a >= mp.a_h - 0.3:
            if mp.search_yaw != "takeoff":
                self.yaw_rad = self._grid_yaw(self.yaw_rad, sun=mp.search_yaw == "sun")
            self._search_yaw = self.yaw_rad  # held between sweeps (:meth:`_glint_sweep`)
            self._go(
                t,
                Phase.TRANSIT,
                f"reached a_h = {mp.a_h:g} m; {len(self.memory)} appearance entries learned",
                learned=len(self.memory),
            )
            return self._goto(self.plan.remote_site_enu_m, mp.a_h)
        return self._velocity(
            state, self.hold_xy, vz=mp.descent_speed_mps, gain=0.5, vmax=1.0, camera=True
        )

    def _do_transit(self, t, state, frame, debug):
        mp = self.params.mission
        site = np.asarray(self.plan.remote_site_enu_m, dtype=np.float64)
        if np.hypot(*(site - state.position_enu_m[:2])) < 2.0:
            self._go(t, Phase.TASK, "reached the remote site")
        return self._goto(site, mp.a_h)

    def _do_task(self, t, state, frame, debug):
        mp = self.params.mission
        if t - self.phase_start_s >= self.plan.task_s:
            self._go(
                t,
                Phase.RETURN,
                f"task done after {self.plan.task_s:g} s; returning to the last known "
                f"helipad position ({self.last_known_enu[0]:.0f}, {self.last_known_enu[1]:.0f}) m",
            )
        learn = mp.glint_learn and mp.glint_learn_task and self.glint.sun_enu is not None
        return self._goto(
            self.plan.remote_site_enu_m, mp.a_h, camera=learn and not self.glint.learned
        )

    def _do_return(self, t, state, frame, debug):
        mp = self.params.mission
        dest = self.last_known_enu
        dist = float(np.hypot(*(dest - state.position_enu_m[:2])))
        look = mp.en_route_detection and dist < mp.return_look_m
        if frame is not None and look:
            self._look_for_objects(t, state, frame, debug, source="en-route")
            self._overfly(state)
        if dist < 2.5:
            self._arrive_at_site(t, dest, "reached the last known helipad position")
            self._datum_site = self.sites_visited
        return self._goto(dest, mp.a_h, camera=look)

    def _arrive_at_site(self, t, enu, reason: str, *, cell_enu=None) -> None:
        """Start the local search at ``enu``; the search is told of a visit to ``cell_enu``
        (default ``enu``): a sweep starts outside the cell it searches."""
        self.sites_visited += 1
        searched = enu if cell_enu is None else cell_enu
        self.search.visit(searched)
        self._vantage_enu = np.asarray(enu, dtype=np.float64).copy()
        self._site_frames = 0
        # None, then "flying" / "sweeping" / "done" (:meth:`_confirm_hop`, :meth:`_glint_sweep`)
        self._hop_state = None
        if self._sweep_end is not None:
            if self.params.mission.sweep_proximity_at_cell:
                self._search_anchor = np.asarray(searched, dtype=np.float64)[:2].copy()
            length = float(np.hypot(*(self._sweep_end - self._vantage_enu)))
            self._start_hop(t, self._sweep_end, "sweeping", length)
        cell = self.grid.enu_to_cell(float(searched[0]), float(searched[1]))
        self.vantage_points.append(
            {
                "time_s": round(t, 3),
                "site": self.sites_visited,
                "enu_m": [round(float(enu[0]), 2), round(float(enu[1]), 2)],
                "cell": list(cell) if cell else None,
            }
        )
        self._go(t, Phase.LOCAL_SEARCH, reason, site=self.sites_visited)

    def _do_global_search(self, t, state, frame, debug):
        mp = self.params.mission
        if self._vantage_enu is None:
            calm = mp.glint_search_weights == "calm" or not self._nadir_in_glint()
            self.search.set_reliable_views(calm)
            vp = self.search.next_vantage_point()
            self._search_anchor = None  # from here the UAV flies: G_v follows it again
            self._cell_enu = np.asarray(vp.enu_m, dtype=np.float64)
            sweep = self._glint_sweep()
            if sweep is None:
                self._vantage_enu = self._cell_enu + self._sunward_offset()
                self._sweep_end = None
                self.yaw_rad = self._search_yaw
                self.book.min_baseline_m = mp.confirm_baseline_m
            else:
                start, end, self.yaw_rad = sweep
                ends = (self._cell_enu + start, self._cell_enu + end)
                # either way sweeps the cell: start from the nearer end
                uav = state.position_enu_m[:2]
                near_first = np.hypot(*(ends[0] - uav)) <= np.hypot(*(ends[1] - uav))
                self._vantage_enu, self._sweep_end = ends if near_first else ends[::-1]
                self.book.min_baseline_m = mp.glint_sweep_baseline_m
            utility = float(vp.utility)
            extra = {}
            if self._sweep_end is not None:
                extra["sweep_to_enu_m"] = [round(float(v), 2) for v in self._sweep_end]
            self._event(
                t,
                "vantage_point",
                cell=list(vp.cell),
                enu_m=[round(float(v), 2) for v in vp.enu_m],
                hover_enu_m=[round(float(v), 2) for v in self._vantage_enu],
                utility=round(utility, 5) if math.isfinite(utility) else None,
                **extra,
            )
        dest = self._vantage_enu
        if frame is not None and mp.en_route_detection:
            self._look_for_objects(t, state, frame, debug, source="en-route")
            self._overfly(state)
        # a sweep starts on the way, without stopping first
        slow = self._sweep_end is not None or np.hypot(*state.velocity_enu_mps[:2]) < 1.5
        if np.hypot(*(dest - state.position_enu_m[:2])) < 2.5 and slow:
            self._arrive_at_site(
                t, dest, f"reached vantage point {self.sites_visited + 1}", cell_enu=self._cell_enu
            )
        return self._goto(dest, mp.a_h, camera=mp.en_route_detection)

    def _glint_sweep(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """Where the glint covers the nadir (and ``glint_sweep``): the offsets from a vantage
        point at which to start and end a sweep of its cell, and the heading to hold; None
        otherwise.

        The sweep runs along the sun's horizontal direction s (either way: the mission
        starts it from the nearer end), with the footprint's long side along s. Seen from
        the UAV, the clear band lies from ``near`` = a_h tan(2 R - Z) (:meth:`_sunward_offset`)
        to ``far`` (the footprint's half length less :meth:`_well_in_view`'s margin) on the
        anti-sun side; the cell reaches ``half`` = c/2 (|s_x| + |s_y|) along s. Starting at half + near + b/2 and ending at
        far - half - b (b = ``glint_sweep_baseline_m``) lets the band cross the whole cell,
        and all but its corners stay in the band for a baseline.
        """
        mp = self.params.mission
        if not mp.glint_sweep or not self._nadir_in_glint():
            return None
        _, sun_xy, sun_h = self._sun_xy
        s = sun_xy / sun_h
        near = mp.a_h * math.tan(math.radians(min(80.0, self._glint_past_nadir_deg())))
        long_m, short_m = self.camera.footprint_m(mp.a_h)
        far = 0.5 * long_m - 0.1 * short_m
        half = 0.5 * self.grid.cell_m * (abs(float(s[0])) + abs(float(s[1])))
        b = mp.glint_sweep_baseline_m
        start = half + near + 0.5 * b
        end = min(far - half - b, start - b)
        # the image's long side (its u axis, camera.ground_to_pixel) along s
        yaw = math.remainder(math.atan2(float(s[1]), float(s[0])) + 0.5 * math.pi, 2 * math.pi)
        return start * s, end * s, yaw

    def _overfly(self, state) -> None:
        """Tell the search about a cell whose centre the UAV is passing over at a_h, once a pass.

        Not when the sun's glint covers the nadir (the UAV hovers beside vantage points
        then, :meth:`_sunward_offset`): the cell's centre was not seen clear.
        """
        radius = self.params.mission.overfly_radius_m
        if radius <= 0 or abs(self._altitude(state) - self.params.mission.a_h) > 3.0:
            return
        if self._nadir_in_glint():
            return
        x, y = float(state.position_enu_m[0]), float(state.position_enu_m[1])
        cell = self.grid.enu_to_cell(x, y)
        if cell is None or cell == self._overflown_cell:
            return
        cx, cy = self.grid.cell_to_enu(*cell)
        if math.hypot(x - float(cx), y - float(cy)) <= radius:
            self.search.overfly((x, y))
            self._overflown_cell = cell

    def _look_for_objects(self, t, state, frame, debug, *, source: str) -> None:
        """Rank the objects in view (eq. 9-11) and add them, geo-located, to the candidate book."""
        mp = self.params.mission
        plausible = self._objects_in_view(frame, self._altitude(state), debug)
        height = float(state.position_enu_m[2])
        uav = np.asarray(state.position_enu_m[:2], dtype=np.float64)
        self._last_objects = [
            (self._ground_point(state, o.centroid_px, height), o) for o in plausible
        ]
        self.book.new_frame()
        for enu, obj in self._last_objects[: mp.max_objects_per_site]:
            if obj.value < mp.min_object_value:
                continue
            x, y, bw, bh = obj.box_px
            # a view cut by the border is clear only when what is left of it is helipad-sized
            # (a hull between two vantage points is cut by the border of both)
            whole = x > 0 and y > 0 and x + bw < self.camera.width and y + bh < self.camera.height
            clear = (
                whole or obj.box_similarity >= mp.border_min_box_similarity
            ) and self._glint_tilt_deg(state, enu) >= self.glint.radius_deg
            track = self.book.observe(
                t,
                enu,
                obj.value,
                uav,
                source,
                surround_ratio=obj.surround_ratio,
                clear=clear,
            )
            if track is None:
                continue
            if track.observations == self.book.min_observations:
                self._event(
                    t,
                    "object",
                    source=source,
                    enu_m=[round(float(v), 2) for v in track.enu_m],
                    value=round(float(track.value), 4),
                )
            if (
                clear
                and track.clear_observations == self.book.min_observations
                and not self.book.confirmed(track)
            ):
                self._sighting(t, track.enu_m)
        self.book.mark_in_view(lambda enu_m: self._well_in_view(state, enu_m))
        self.book.expire(t)

    def _sighting(self, t: float, enu_m: np.ndarray) -> None:
        """An object seen clear often enough to be world-fixed, not yet confirmed (a pass
        too short for the baseline): positive information for the global search (eq. 4),
        unless such sightings have been common (``mission.sighting_rate``)."""
        self.sightings += 1
        if self.sightings <= self._allowance() and self.search.sighting(enu_m):
            self._event(t, "sighting", enu_m=[round(float(v), 2) for v in enu_m])

    def _allowance(self) -> float:
        """How many sightings (and as many confirmation hops) the search takes by now:
        2 + ``sighting_rate`` per vantage point."""
        return 2.0 + self.params.mission.sighting_rate * self.sites_visited

    def _objects_in_view(
        self,
        frame: np.ndarray,
        altitude_m: float,
        debug: PerceptionDebug,
        *,
        unrefined: bool = False,
        top: int | None = None,
    ) -> list[SalientObject]:
        """Objects of interest (eq. 9-11) with the appearance recalled for ``altitude_m``, plausible ones only.

        ``unrefined`` appends the plausible objects of the single threshold too: re-acquiring
        a candidate takes either (the refinement can pick a piece of a halo beside a large
        object, a few metres off it). ``top`` keeps only the leading objects of each list.
        """
        maps = self._saliency(frame, altitude_m, debug)
        entry = self.memory.recall(altitude_m)
        recalled = None if entry is None else entry.box_px
        objects = find_objects(maps, recalled_box_px=recalled, params=self.params.objects)
        debug.objects = objects
        out = self._plausible(objects, entry)[:top]
        if unrefined and self.params.objects.refine_fractions:
            single = dataclasses.replace(self.params.objects, refine_fractions=())
            out += self._plausible(
                find_objects(maps, recalled_box_px=recalled, params=single), entry
            )[:top]
        return out

    def _object_near(
        self, state: VehicleState, anchor: np.ndarray, altitude_m: float, debug: PerceptionDebug
    ) -> tuple[SalientObject, np.ndarray] | None:
        """The best object within ``acquire_radius_m`` of ``anchor`` in the saliency of this
        frame (``debug.maps``) thresholded on its own within ``acquire_window_m`` of it, or None.

        The objects' threshold is a fraction of the frame's peak saliency: a bright patch of
        glint elsewhere in view can set it above a hull right below (measured: a hull at
        the image centre, its halo at 0.35-0.42 of a glint's peak, missed in 20 frames
        running). Only where the nadir is clear of the glint (in it, the sea around any
        point holds some object), and only objects plausible and worth ``min_object_value``.
        """
        mp = self.params.mission
        maps = debug.maps
        if mp.acquire_window_m <= 0 or maps is None or self._nadir_in_glint():
            return None
        height = max(0.5, float(state.position_enu_m[2]))
        uv = self.camera.ground_to_pixel(
            np.array([anchor, anchor + np.array((mp.acquire_window_m, 0.0))]),
            altitude_m=height,
            position_enu=state.position_enu_m[:2],
            yaw_rad=float(state.yaw_rad),
        ) / float(maps.scale)
        r = float(np.hypot(*(uv[1] - uv[0])))
        h, w = maps.saliency.shape
        u0, u1 = max(0, int(uv[0][0] - r)), min(w, int(uv[0][0] + r) + 1)
        v0, v1 = max(0, int(uv[0][1] - r)), min(h, int(uv[0][1] + r) + 1)
        if u0 >= u1 or v0 >= v1:
            return None
        local = np.zeros_like(maps.saliency)
        local[v0:v1, u0:u1] = maps.saliency[v0:v1, u0:u1]
        entry = self.memory.recall(altitude_m)
        objects = find_objects(
            dataclasses.replace(maps, saliency=local),
            recalled_box_px=None if entry is None else entry.box_px,
            params=self.params.objects,
        )
        leading = self._plausible(objects, entry)[: mp.max_objects_per_site]
        worth = [o for o in leading if o.value >= mp.min_object_value]
        return self._best_near(state, worth, anchor, altitude_m)

    def _best_near(
        self, state: VehicleState, objects, anchor: np.ndarray, altitude_m: float
    ) -> tuple[SalientObject, np.ndarray] | None:
        """The highest-valued of ``objects`` seen within ``acquire_radius_m`` of ``anchor``,
        with its ground point, or None."""
        best = None
        for obj in objects:
            ground = self._ground_point(state, obj.centroid_px, altitude_m)
            if float(np.hypot(*(ground - anchor))) < self.params.mission.acquire_radius_m and (
                best is None or obj.value > best[0].value
            ):
                best = (obj, ground)
        return best

    def _plausible(self, objects: list[SalientObject], entry) -> list[SalientObject]:
        """Objects whose box is like the helipad's recalled box (Phi of eq. 10 above a floor)
        and clear of the image border (partial views and the pyramids' border response)."""
        mp = self.params.mission
        m = mp.border_margin_px
        w, h = self.camera.width, self.camera.height
        out = []
        for o in objects:
            x, y, bw, bh = o.box_px
            if x < m or y < m or x + bw > w - m or y + bh > h - m:
                continue
            if entry is not None and o.box_similarity < mp.min_box_similarity:
                continue
            out.append(o)
        return out

    def _sunward_offset(self, altitude_m: float | None = None) -> np.ndarray:
        """Where to hover, ``altitude_m`` above it (None: a_h), relative to a vantage point or
        a candidate, so that it is seen out of the glint.

        Seen from straight above, the facet that mirrors the sun into the camera is tilted by
        half the sun's zenith angle Z. A point a view angle theta away from the nadir on the
        side away from the sun needs a facet tilted by (Z + theta) / 2, so a glint of radius R
        reaches 2 R - Z past the nadir. When that is more than glint_hover_deg (a sliver of
        glint there covers a few metres: hovering over the point costs less than seeing its
        cell off-centre), a hover theta = 2 R - Z + glint_hover_deg towards the sun sees the
        point clear (at most 0.45 of a cell away, so the hover stays in its cell). The
        angles do not depend on the height: lower down, the offset shrinks with it.
        """
        mp = self.params.mission
        if mp.glint_hover_deg < 0 or not self._nadir_in_glint():
            return np.zeros(2)
        _, sun_xy, sun_h = self._sun_xy
        theta = min(80.0, self._glint_past_nadir_deg() + mp.glint_hover_deg)
        height = mp.a_h if altitude_m is None else altitude_m
        d = min(height * math.tan(math.radians(theta)), 0.45 * self.grid.cell_m)
        return d * sun_xy / sun_h

    def _nadir_in_glint(self) -> bool:
        """Whether the learned glint reaches more than ``glint_nadir_deg`` past the nadir
        (sea state 3 on the simulator's sea, and 2 with some wind): straight down, the sea can
        hide the helipad, and so half a hover's footprint or more. False when the sun is
        unknown. At 4 degrees past it (sea state 2, 3-5 m/s of wind) the glint's edge runs
        2 m from the nadir and the hull can be missed from a vantage point 3 m off it."""
        if self._sun_xy is None:
            return False
        return self._glint_past_nadir_deg() > self.params.mission.glint_nadir_deg

    def _glint_past_nadir_deg(self) -> float:
        """How far the learned glint reaches past the nadir, away from the sun: 2 R - Z
        (:meth:`_sunward_offset`); needs the sun."""
        assert self._sun_xy is not None
        return 2.0 * self.glint.radius_deg - self._sun_xy[0]

    def _grid_yaw(self, yaw_rad: float, *, sun: bool) -> float:
        """The grid axis (a quarter turn) nearest ``yaw_rad``, so the footprint's sides run
        along the cells'; with ``sun`` (and the sun known, not overhead), the nearest of the
        two that put the footprint's long side (the image's u axis) along the sun's axis."""
        quarter = math.pi / 2
        if not sun or self._sun_xy is None:
            return math.remainder(round(yaw_rad / quarter) * quarter, 2 * math.pi)
        s = self._sun_xy[1]
        # as the glint sweep's: u along s at atan2(s) + 90 deg, snapped to the grid. A sun on
        # the grid's diagonal (both axes see as much) rounds half up, after rounding off the
        # last bits of atan2, so that every machine of a campaign turns the same way
        quarters = round((math.atan2(float(s[1]), float(s[0])) + quarter) / quarter, 6)
        along = math.floor(quarters + 0.5) * quarter
        choices = (along, along + math.pi)
        best = min(choices, key=lambda y: abs(math.remainder(y - yaw_rad, 2 * math.pi)))
        return math.remainder(best, 2 * math.pi)

    def _glint_tilt_deg(self, state: VehicleState, enu_m) -> float:
        """Tilt of the wave facet that would mirror the sun into the camera from ``enu_m``
        (:mod:`.glint`); 90 when the sun is unknown (no glint to avoid)."""
        pos = state.position_enu_m
        camera = (float(pos[0]), float(pos[1]), float(pos[2]) - float(self.pad_z0 or 0.0))
        return self.glint.tilt_deg(camera, enu_m)

    def _well_in_view(self, state: VehicleState, enu_m):
        """Whether surface points ``enu_m`` (2,) or (N, 2) project at least a tenth of the
        image height inside the frame (a hull there is wholly in view): a bool, or N bools."""
        pts = np.asarray(enu_m, dtype=np.float64)
        uv = self.camera.ground_to_pixel(
            pts.reshape(-1, 2),
            altitude_m=max(0.5, float(state.position_enu_m[2])),
            position_enu=state.position_enu_m[:2],
            yaw_rad=float(state.yaw_rad),
        )
        margin = 0.1 * self.camera.height
        inside = (
            (uv[:, 0] >= margin)
            & (uv[:, 0] < self.camera.width - margin)
            & (uv[:, 1] >= margin)
            & (uv[:, 1] < self.camera.height - margin)
        )
        return inside if pts.ndim == 2 else bool(inside[0])

    def _seen_lately(self, t: float, enu_m, since_s: float) -> bool:
        """Whether an object was observed within ``acquire_radius_m`` of ``enu_m`` after ``since_s``
        (a track of the book, or a plausible object of the last frame)."""
        mp = self.params.mission
        p = np.asarray(enu_m, dtype=np.float64)
        return any(
            tr.last_s >= since_s and float(np.hypot(*(tr.enu_m - p))) < mp.acquire_radius_m
            for tr in self.book.tracks
        ) or any(float(np.hypot(*(enu - p))) < mp.acquire_radius_m for enu, _ in self._last_objects)

    def _still_there(self, t: float, state: VehicleState, c: Candidate) -> bool:
        """Look before flying: a candidate now well inside the view must have shown up lately.

        Returns False (and forgets the candidate for ``soft_reject_memory_s``) when no
        frame has observed it for ``gone_after_s`` and no plausible object of the last
        frame lies within ``acquire_radius_m`` of it; candidates out of view are kept.
        A single frame is not enough: the object extraction misses a real hull in some.
        """
        mp = self.params.mission
        if not self._well_in_view(state, c.enu_m):
            return True
        # the candidate's own track is in the book: its last sighting counts
        if self._seen_lately(t, c.enu_m, t - mp.gone_after_s):
            return True
        self.book.reject(t, c.enu_m, memory_s=mp.soft_reject_memory_s)
        self._event(t, "gone", enu_m=[round(float(v), 2) for v in c.enu_m])
        return False

    def _do_local_search(self, t, state, frame, debug):
        mp = self.params.mission
        hold = self._vantage_enu
        settled = t - self.phase_start_s >= 1.0
        if self._hop_state in ("flying", "sweeping"):
            # frames on the way count towards the baseline, not towards the site's three
            if frame is not None:
                self._look_for_objects(t, state, frame, debug, source="site")
            # there, or (a gust, a GPS jump) taking far longer than the flight should
            late = t > self._hop_deadline_s
            if late or np.hypot(*(hold - state.position_enu_m[:2])) < 2.5:
                self._hop_state = "done"
            return self._goto(hold, mp.a_h, camera=True)
        if frame is not None and settled:
            self._look_for_objects(t, state, frame, debug, source="site")
            self._site_frames += 1
        if self._site_frames >= 3:
            queued = [c for c in self.book.queue(t) if self._still_there(t, state, c)]
            if queued:
                self._vantage_enu = None
                self._start_inspection(t, self._pick(queued, state.position_enu_m))
            elif self._confirm_hop(t, state) or self._datum_look(t):
                return self._goto(self._vantage_enu, mp.a_h, camera=True)
            else:
                self._vantage_enu = None
                self._go(t, Phase.GLOBAL_SEARCH, "no object of interest at this vantage point")
        return self._goto(hold, mp.a_h, camera=True)

    def _confirm_hop(self, t: float, state: VehicleState) -> bool:
        """Fly ``confirm_hop_m`` towards the best object this vantage point saw clear often
        enough but from too short a baseline to confirm it (hovering adds none), once per
        vantage point and within the sightings' allowance (``sighting_rate``). Returns
        whether a hop started; its frames then feed the book on the way."""
        mp = self.params.mission
        if mp.confirm_hop_m <= 0 or self._hop_state is not None:
            return False
        self._hop_state = "done"
        if self._nadir_in_glint() or self.hops >= self._allowance():
            return False  # in the glint, clear sightings are mostly whitecaps
        book = self.book
        uav = np.asarray(state.position_enu_m[:2], dtype=np.float64)
        best = None
        for tr in book.tracks:
            if (
                tr.clear_observations >= book.min_observations
                and tr.baseline_m < book.min_baseline_m
                and t - tr.last_s <= 2.0
                and not book.confirmed(tr)
                and not book.is_rejected(t, tr.enu_m)
                and (best is None or tr.value > best.value)
            ):
                best = tr
        if best is None:
            return False
        away = best.enu_m - uav
        dist = float(np.hypot(*away))
        # straight at it; one right below is flown past, across the sun's axis when known
        if dist >= 1.0:
            direction = away / dist
        elif self._sun_xy is not None:
            sun = self._sun_xy[1] / self._sun_xy[2]
            direction = np.array([-sun[1], sun[0]])
        else:
            direction = np.array([1.0, 0.0])
        self.hops += 1
        self._start_hop(t, uav + mp.confirm_hop_m * direction, "flying", mp.confirm_hop_m)
        self._event(
            t,
            "confirm_hop",
            enu_m=[round(float(v), 2) for v in best.enu_m],
            to_enu_m=[round(float(v), 2) for v in self._vantage_enu],
            baseline_m=round(best.baseline_m, 2),
        )
        return True

    def _datum_look(self, t: float) -> bool:
        """At the last known position's site, once: where the glint leaves the nadir clear
        but starts Z - 2R short of it on the sun's side (``datum_glint_look``), fly sunward,
        looking, until the cell's sunward corner is at the glint's edge, and take the
        site's frames there. Returns whether the UAV flies.

        Seen from the hover, a point x metres sunward of it needs a facet tilted by
        (Z - atan(x / a_h)) / 2, in the glint once x > a_h tan(Z - 2R). The cell reaches
        ``half`` = c/2 (|s_x| + |s_y|) along the sun's axis s; from ``half - clear`` further
        sunward all of it lies on the clear side. Not where little is hidden (< 3 m) or
        the glint covers the nadir (sweeps and sunward hovers see the cell then)."""
        if self._datum_site != self.sites_visited:  # None after the look, or elsewhere
            return False
        self._datum_site = None
        mp = self.params.mission
        if not mp.datum_glint_look or self._sun_xy is None or self._nadir_in_glint():
            return False
        _, sun_xy, sun_h = self._sun_xy
        s = sun_xy / sun_h
        clear_deg = min(80.0, max(0.0, -self._glint_past_nadir_deg()))
        clear_m = mp.a_h * math.tan(math.radians(clear_deg))
        cell = self.grid.cell_m
        hidden_m = 0.5 * cell * (abs(float(s[0])) + abs(float(s[1]))) - clear_m
        if hidden_m < 3.0:
            return False
        length = min(hidden_m, 0.7 * cell)
        self._start_hop(t, self._vantage_enu + length * s, "flying", length)
        self._event(
            t,
            "datum_look",
            to_enu_m=[round(float(v), 2) for v in self._vantage_enu],
            hidden_m=round(hidden_m, 2),
        )
        return True

    def _start_hop(self, t: float, to_enu, state: str, length_m: float) -> None:
        """Fly, looking, to ``to_enu`` at a_h before the site's frames: a confirmation hop
        (``"flying"``) or a glint sweep (``"sweeping"``), ``length_m`` long; one that takes
        far longer than the flight should (a gust, a GPS jump) ends after 5 s + 3 x its
        length at cruise speed."""
        self._hop_state = state
        self._hop_deadline_s = t + 5.0 + 3.0 * float(length_m) / self.plan.cruise_speed_mps
        self._site_frames = 0
        self._vantage_enu = np.asarray(to_enu, dtype=np.float64).copy()

    def _start_inspection(self, t, candidate: Candidate) -> None:
        self.book.take(candidate)
        self._current = candidate
        self._target_xy = None
        self._acquire_frames = 0
        self._approach_unseen_s: float | None = None
        self._go(
            t,
            Phase.CLOSE_IN,
            f"inspecting the object at ({candidate.enu_m[0]:.1f}, {candidate.enu_m[1]:.1f}) m"
            f" with value {candidate.value:.3f}",
            value=round(float(candidate.value), 4),
            observations=candidate.observations,
            surround_ratio=round(float(candidate.surround_ratio), 3),
            persistence=round(float(candidate.persistence), 3),
        )
        self.sub = "goto"

    def _finish_inspection(
        self, t, accepted: bool, reason: str, *, soft: bool = False, **data
    ) -> None:
        """End the inspection of ``self._current``; ``soft`` rejections (no detector decision
        behind them) are remembered for ``soft_reject_memory_s`` only."""
        c = self._current
        assert c is not None
        self.inspection_log.append(
            {
                "time_s": round(t, 3),
                "enu_m": [round(float(v), 2) for v in c.enu_m],
                "accepted": accepted,
                "reason": reason,
                **data,
            }
        )
        if accepted:
            self.time_found_s = t
            self._go(t, Phase.PREP_DESCENT, reason, **data)
            self._send_assist(t, force=True)
            return
        mp = self.params.mission
        if soft and c.retries < mp.soft_retries and not self._nadir_in_glint():
            # once more from the top: after the climb, :meth:`_next_after_rejection` takes it
            self._retry = dataclasses.replace(c, retries=c.retries + 1)
            self.sub = "climb"
            self._event(
                t, "retry", reason=reason, enu_m=[round(float(v), 2) for v in c.enu_m], **data
            )
            return
        self.book.reject(
            t, c.enu_m, memory_s=mp.soft_reject_memory_s if soft else mp.reject_memory_s
        )
        if not soft:
            self.search.rule_out(c.enu_m)  # the detector's word: its sightings mislead
        elif mp.soft_reject_sighting:
            self._sighting(t, c.enu_m)  # not ruled out: the search should come back
        self.sub = "climb"
        self._event(
            t, "rejected", reason=reason, enu_m=[round(float(v), 2) for v in c.enu_m], **data
        )

    def _do_close_in(self, t, state, frame, debug):
        mp = self.params.mission
        c = self._current
        assert c is not None
        a = self._altitude(state)
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        if self.sub == "goto":
            # keep looking on the way: a ghost (glint lit from the last viewpoint only) that
            # stays unseen while well in view is dropped before the UAV has flown all the way
            # (it only looks for the candidate: new objects seen between candidates would keep
            # the queue from ever running dry)
            if frame is not None and mp.en_route_detection:
                height = float(pos[2])
                seen = any(
                    float(np.hypot(*(self._ground_point(state, o.centroid_px, height) - c.enu_m)))
                    < mp.acquire_radius_m
                    for o in self._objects_in_view(
                        frame,
                        self._altitude(state),
                        debug,
                        unrefined=True,
                        top=mp.max_objects_per_site,
                    )
                )
                if seen or not self._well_in_view(state, c.enu_m):
                    self._approach_unseen_s = None
                elif self._approach_unseen_s is None:
                    self._approach_unseen_s = t
                if (
                    self._approach_unseen_s is not None
                    and t - self._approach_unseen_s >= mp.gone_after_s - 1e-9
                ):
                    self.book.reject(t, c.enu_m, memory_s=mp.soft_reject_memory_s)
                    self._event(t, "gone", enu_m=[round(float(v), 2) for v in c.enu_m])
                    self._next_after_rejection(t, pos)
                    return self._goto(pos[:2], mp.a_h, camera=True)
            dest = c.enu_m + self._sunward_offset()  # see it out of the glint
            if np.hypot(*(dest - pos[:2])) < 2.0:
                self.sub = "acquire"
            return self._goto(dest, mp.a_h, camera=mp.en_route_detection)
        if self.sub == "climb":
            if a >= mp.a_h - 0.5:
                self._next_after_rejection(t, pos)
            return self._velocity(
                state,
                self._target_xy if self._target_xy is not None else pos[:2],
                vz=mp.descent_speed_mps * 2,
                camera=False,
            )
        if frame is None:  # hold position and altitude until a frame arrives
            return self._velocity(
                state, self._target_xy if self._target_xy is not None else c.enu_m, vz=0.0
            )
        if self.sub == "acquire":
            anchor = c.enu_m if self._target_xy is None else self._target_xy
            # only the leading objects, as in the search: sea clutter is dense enough that some
            # weak object lies within acquire_radius_m of any point
            best = self._best_near(
                state,
                self._objects_in_view(frame, a, debug, unrefined=True, top=mp.max_objects_per_site),
                anchor,
                a,
            )
            if best is None:
                best = self._object_near(state, anchor, a, debug)
            if best is not None:
                obj, ground = best
                self.tracker.init(obj.box_px)
                self._track_size0 = (
                    obj.box_px[2] * a,
                    obj.box_px[3] * a,
                )  # pixels x metres: scales as 1/a
                if self._target_xy is None:
                    self.inspections += 1
                    self._phase1_start_s = t
                self._target_xy = ground
                self.sub = "phase1"
                self._acquire_frames = 0
                self._event(t, "acquired", box_px=[int(v) for v in obj.box_px])
            else:
                self._acquire_frames += 1
                if self._acquire_frames >= mp.acquire_frames:
                    self._event(t, "lost_object", enu_m=[round(float(v), 2) for v in c.enu_m])
                    if self._nadir_in_glint():  # mostly a whitecap that got away
                        self.book.reject(t, c.enu_m, memory_s=mp.soft_reject_memory_s)
                        self.sub = "climb"
                    else:  # no detector decision behind it: retried, then a sighting
                        self._finish_inspection(
                            t, False, f"not found again in {mp.acquire_frames} frames", soft=True
                        )
            return self._velocity(state, anchor + self._sunward_offset(a), vz=0.0)
        if self.sub == "phase1":
            maps = self._saliency(frame, a, debug)
            # the object's expected size at this altitude bounds CamShift's window (clutter beside it)
            limit = (2.0 * self._track_size0[0] / a + 8.0, 2.0 * self._track_size0[1] / a + 8.0)
            tr = self.tracker.update(maps, max_size_px=limit)
            debug.track = tr
            if tr.lost:
                self.sub = "acquire"
                self._event(t, "track_lost", reason=tr.reason)
            else:
                ground = self._ground_point(state, tr.center_px, a)
                # an ASV moves at most a few m/s: a track that jumps or wanders further has left it
                step_m = float(np.hypot(*(ground - self._target_xy)))
                drift_m = float(np.hypot(*(ground - c.enu_m)))
                if drift_m > mp.acquire_radius_m + 1.0 * (t - self._phase1_start_s):
                    # the window has left the candidate for good: re-acquiring would only chase it
                    self._finish_inspection(
                        t, False, "the tracked object wandered off the candidate", soft=True
                    )
                    return self._velocity(state, pos[:2], vz=0.0)
                if step_m > 0.3 + 0.05 * a:
                    self.sub = "acquire"
                    self._event(t, "track_rejected", reason="jumped")
                else:
                    self._target_xy = ground
            if t - self._phase1_start_s > mp.phase_timeout_s:
                self._finish_inspection(
                    t,
                    False,
                    f"phase 1 did not reach a_m within {mp.phase_timeout_s:g} s",
                    soft=True,
                )
                return self._velocity(state, self._target_xy, vz=0.0)
            if a <= mp.a_m:
                self.decision.reset()
                self.sub = "phase2"
                self._event(t, "phase2", altitude_m=round(a, 2))
            # descend beside the object, on the sun's side, keeping it out of the glint
            hold = self._target_xy + self._sunward_offset(a)
            err = float(np.hypot(*(hold - pos[:2])))
            vz = -2 * mp.descent_speed_mps if err < 0.25 * a else 0.0
            return self._velocity(state, hold, vz=vz, vmax=3.0)
        # phase 2: the moment detector guides the descent to a_l (Sec. V-C)
        debug.detector_ran = True
        det = self.detector.detect(frame, a)
        debug.detection = det
        self.decision.add(det)
        if det is not None:
            self._target_xy = self._ground_point(state, det.center_px, a)
        if self.decision.hits == 0 and self.decision.frames >= mp.early_reject_frames > 0:
            # nothing like the helipad in the first frames of phase 2: the true pad is found in
            # ~99 % of them, so going on down to a_l would only cost time
            self._finish_inspection(
                t,
                False,
                f"not the helipad: no detection in the first {mp.early_reject_frames} "
                "frames of phase 2",
                hits=0,
                frames=self.decision.frames,
            )
            return self._velocity(state, self._target_xy, vz=0.0)
        if a <= mp.a_l:
            verdict = self.decision.decide()
            data = {
                "score": round(float(verdict.score), 4),
                "hits": verdict.hits,
                "frames": verdict.frames,
            }
            if verdict.accepted:
                self._finish_inspection(
                    t, True, f"helipad confirmed at a_l: {verdict.reason}", **data
                )
            else:
                self._finish_inspection(t, False, f"not the helipad: {verdict.reason}", **data)
            return self._velocity(state, self._target_xy, vz=0.0)
        return self._velocity(state, self._target_xy, vz=-mp.descent_speed_mps, vmax=2.0)

    def _pick(self, queued: list[Candidate], uav_enu_m) -> Candidate:
        """The candidate to inspect next of ``queued`` (best value first): the nearest to
        the UAV of those within ``inspect_value_margin`` of the best value (ties: the higher
        value, then east, north); the best when the margin is 0."""
        margin = self.params.mission.inspect_value_margin
        if margin <= 0.0 or len(queued) < 2:
            return queued[0]
        xy = np.asarray(uav_enu_m, dtype=np.float64)[:2]
        near = [c for c in queued if c.value >= queued[0].value - margin]
        return min(
            near,
            key=lambda c: (
                float(np.hypot(*(c.enu_m[:2] - xy))),
                -c.value,
                *map(float, c.enu_m[:2]),
            ),
        )

    def _next_after_rejection(self, t, uav_enu_m) -> None:
        self._current = None
        self._target_xy = None
        if self._retry is not None:
            retry, self._retry = self._retry, None
            self._start_inspection(t, retry)
            return
        queued = self.book.queue(t)
        if queued:
            self._start_inspection(t, self._pick(queued, uav_enu_m))
        else:
            self._go(t, Phase.GLOBAL_SEARCH, "every object of interest here was rejected")

    def _send_assist(self, t: float, force: bool = False) -> None:
        if force or t - self._last_assist_s >= 1.0:
            self._messages.append(AssistRequest(sent_time_s=t, active=True))
            self._last_assist_s = t

    def _fresh_pose(self) -> RelativePoseReport | None:
        msg, self._pending_pose = self._pending_pose, None
        return msg

    def _do_prep_descent(self, t, state, frame, debug):
        mp = self.params.mission
        self._send_assist(t)
        a = self._altitude(state)
        if frame is not None and a > mp.prep_altitude_m + 0.5:
            debug.detector_ran = True
            det = self.detector.detect(frame, a)
            debug.detection = det
            if det is not None:
                self._target_xy = self._ground_point(state, det.center_px, a)
        pose = self._fresh_pose()
        if pose is not None:
            self.filter.update(np.asarray(pose.relative_enu_m, dtype=np.float64))
        if a <= mp.prep_altitude_m + 0.15:
            self._go(
                t,
                Phase.ASSISTED_LANDING,
                f"{mp.prep_altitude_m:g} m above the helipad; following the "
                "station's relative pose",
            )
            self._lost_since_s = None
        vz = -0.5 * mp.descent_speed_mps if a > mp.prep_altitude_m else 0.0
        return self._velocity(
            state, self._target_xy, vz=vz, vmax=1.0, feed_forward=self._asv_velocity
        )

    def _do_assisted_landing(self, t, state, frame, debug):
        mp = self.params.mission
        self._send_assist(t)
        vel = np.asarray(state.velocity_enu_mps, dtype=np.float64)
        self.filter.predict(self.control_dt_s, vel - self._asv_velocity)
        pose = self._fresh_pose()
        if pose is not None:
            latency = max(0.0, t - pose.sent_time_s)
            meas = (
                np.asarray(pose.relative_enu_m, dtype=np.float64)
                + (vel - self._asv_velocity) * latency
            )
            self.filter.update(meas)
            self._lost_since_s = None
        elif self._lost_since_s is None:
            self._lost_since_s = t
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        rel = self.filter.p
        lost_for = 0.0 if self._lost_since_s is None else t - self._lost_since_s
        if not self.filter.initialised or lost_for > 1.0:
            # marker lost: climb to bring the UAV back into the deck camera's view (Sec. VI)
            vz = 0.5 if self._altitude(state) < mp.prep_altitude_m + 3.0 else 0.0
            target = self._target_xy if self._target_xy is not None else pos[:2]
            if lost_for > 20.0:
                self._go(
                    t, Phase.PREP_DESCENT, "marker lost for 20 s; re-acquiring the helipad visually"
                )
            return self._velocity(
                state, target, vz=vz, vmax=0.8, feed_forward=self._asv_velocity, camera=True
            )
        horiz = float(np.hypot(rel[0], rel[1]))
        self._target_xy = pos[:2] - rel[:2]
        if pose is not None and rel[2] <= mp.touchdown_altitude_m and horiz <= 0.06:
            self._go(
                t,
                Phase.LANDED,
                f"marker seen {rel[2]:.2f} m above the deck camera, {horiz:.3f} m off "
                "centre: motors cut",
                height_m=round(float(rel[2]), 3),
                offset_m=round(horiz, 3),
            )
            return AutopilotCommand(CommandKind.DISARM, camera_on=False)
        vz = -mp.landing_descent_mps if horiz < 0.1 + 0.05 * rel[2] else 0.0
        return self._velocity(
            state,
            self._target_xy,
            vz=vz,
            gain=1.0,
            vmax=0.8,
            feed_forward=self._asv_velocity,
            camera=False,
        )

    def _do_landed(self, t, state, frame, debug):
        return AutopilotCommand(CommandKind.DISARM, camera_on=False)

    def _do_abort(self, t, state, frame, debug):
        # return to home and hold there: never a landing it is not sure of
        return self._goto((0.0, 0.0), self.params.mission.a_h)
