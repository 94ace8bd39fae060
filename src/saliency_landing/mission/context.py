"""The mission's typed context: everything the phases share, grouped by what it is for.

:class:`MissionContext` holds the plan and parameters, the perception models, the global
search and the candidate book, the counters and logs of the summary, and each phase's
memory (:class:`SiteMemory`, :class:`InspectionMemory`, :class:`LandingMemory`). The
states of :mod:`.states` are stateless: they read and write this context.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..camera import PinholeCamera
from ..config import Params
from ..geo import GridSpec, LocalFrame, grid_from_params
from ..interfaces.ports import (
    AbortReason,
    DeckMotionReport,
    EventKind,
    Message,
    MissionPlan,
    RelativePoseReport,
    VehicleState,
)
from ..perception.appearance import AppearanceMemory
from ..perception.helipad import HelipadDetector, InspectionDecision, template_from_params
from ..perception.objects import SalientObject
from ..perception.saliency import SaliencyModel
from ..perception.tracking import SaliencyTracker
from ..search.drift import Forecast, Route
from ..search.patterns import make_search
from ..search.utility import SearchStrategy
from . import glint as geometry
from .candidates import Candidate, CandidateBook
from .glint import GlintZone, SunGeometry
from .phases import HopState, Phase, SubState, Transition
from .relative_filter import RelativeFilter


@dataclass
class Perception:
    """The perception models: saliency (eq. 1-8), the learned appearance, CamShift, the detector."""

    saliency: SaliencyModel
    memory: AppearanceMemory
    tracker: SaliencyTracker
    detector: HelipadDetector
    decision: InspectionDecision


@dataclass
class MissionLog:
    """The counters and logs of the mission summary."""

    sites_visited: int = 0
    inspections: int = 0  #: close-in inspections that found their candidate
    sightings: int = 0  #: objects seen clear but unconfirmed (:func:`.looking.sighting`)
    hops: int = 0  #: confirmation hops flown
    border_looks: int = 0  #: looks at a hover's best object cut by the image border
    frames_processed: int = 0
    time_found_s: float | None = None
    abort_reason: str | None = None  #: the abort's message
    abort_cause: AbortReason | None = None
    vantage_points: list[dict[str, Any]] = field(default_factory=list)
    inspection_log: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class SiteMemory:
    """The search's memory: the vantage point flown to or searched, its hops and sweeps."""

    vantage_enu: np.ndarray | None = None  #: (2,) where the UAV holds (None: choose one)
    cell_enu: np.ndarray | None = None  #: (2,) centre of the vantage point's cell
    sweep_end: np.ndarray | None = None  #: (2,) where its glint sweep ends (or None)
    #: where G_v is centred instead of the UAV (the swept cell's centre; None: the UAV)
    search_anchor: np.ndarray | None = None
    site_frames: int = 0  #: frames taken at the hold point
    hop: HopState | None = None  #: None until the site's first hop decision
    hop_deadline_s: float = 0.0  #: a hop or sweep still flying then ends
    overflown_cell: tuple[int, int] | None = None  #: the latest cell overflown
    datum_site: int | None = None  #: the site of the last known position, until looked
    #: the plausible objects of the last frame looked at, with their ground points (2,)
    last_objects: list[tuple[np.ndarray, SalientObject]] = field(default_factory=list)
    #: the objects the last frame added to the book: (track id, value, box whole in view,
    #: box cut by the border and like a part of the recalled box)
    last_views: list[tuple[int, float, bool, bool]] = field(default_factory=list)
    #: the hold point's frames: per track id, its best value and whether a view of it was
    #: whole, and one cut like a part of the recalled box (:func:`.looking.part_similarity`)
    hover_views: dict[int, tuple[float, bool, bool]] = field(default_factory=dict)
    border_looked: bool = False  #: the vantage point's border look was decided


@dataclass
class InspectionMemory:
    """The close-in's memory: the candidate under inspection and what the descent found."""

    current: Candidate | None = None
    retry: Candidate | None = None  #: a soft-rejected candidate to inspect again
    target_xy: np.ndarray | None = None  #: (2,) the object's latest ground position
    acquire_frames: int = 0  #: frames in a row without finding it
    approach_unseen_s: float | None = None  #: since when it has been unseen on the way
    track_size0: tuple[float, float] = (1.0, 1.0)  #: its box size x altitude, px m
    phase1_start_s: float = 0.0


@dataclass
class LandingMemory:
    """The assisted landing's memory: the station's reports and the relative filter."""

    filter: RelativeFilter = field(default_factory=RelativeFilter)
    pending_pose: RelativePoseReport | None = None  #: the newest report, not yet used
    last_pose_s: float | None = None  #: send time of the newest report
    asv_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))  #: (3,) m/s
    #: send time of the newest deck velocity (a pose's or a :class:`DeckMotionReport`'s)
    velocity_s: float | None = None
    pending_motion: DeckMotionReport | None = None  #: the newest deck motion, not yet used
    last_assist_s: float = -math.inf
    lost_since_s: float | None = None  #: since when no report has come in
    attempts_failed: int = 0  #: assisted landings given up (marker lost for MARKER_GIVE_UP_S)
    #: the landing's detector sightings of the helipad: (time s, (2,) ENU m), the last few s
    sightings: list[tuple[float, np.ndarray]] = field(default_factory=list)


@dataclass
class Outbox:
    """What one control step produces besides its command."""

    transitions: list[Transition] = field(default_factory=list)
    events: list[dict[str, Any]] = field(default_factory=list)
    messages: list[Message] = field(default_factory=list)


@dataclass
class MissionContext:
    """Everything the mission's states share (module docstring); build it with :meth:`create`."""

    plan: MissionPlan
    params: Params
    camera: PinholeCamera
    local_frame: LocalFrame
    grid: GridSpec  #: the search grid
    search_strategy: str  #: the global search strategy's name
    search: SearchStrategy  #: the global search (Sec. IV, eq. 1-6) or one of its baselines
    perception: Perception
    book: CandidateBook
    glint: GlintZone
    sun: SunGeometry | None  #: None when unknown or overhead
    phase: Phase = Phase.TAKEOFF_LEARN
    phase_start_s: float = 0.0
    sub: SubState | None = None  #: the step inside a phase
    last_time_s: float | None = None
    #: the newest state's time (s), estimated horizontal position and velocity ((2,) each),
    #: for NAV_JUMP
    last_nav_xy: tuple[float, np.ndarray, np.ndarray] | None = None
    pad_z0: float | None = None  #: z of the deck at takeoff (the UAV starts on it)
    hold_xy: np.ndarray | None = None  #: (2,) where the takeoff holds
    yaw_rad: float = 0.0  #: the heading commanded
    search_yaw: float = 0.0  #: the heading held at a_h between sweeps
    last_known_enu: np.ndarray = field(default_factory=lambda: np.zeros(2))
    last_report_s: float | None = None
    shared_route: Route | None = None  #: the ASV's plan, as the search takes it (link.py)
    shared_forecast: Forecast | None = None  #: the current it was told, likewise
    #: the UAV's own wind estimate (2,) m/s: its autopilot's, averaged (link.track_wind)
    wind_enu_mps: np.ndarray | None = None
    log: MissionLog = field(default_factory=MissionLog)
    site: SiteMemory = field(default_factory=SiteMemory)
    inspection: InspectionMemory = field(default_factory=InspectionMemory)
    landing: LandingMemory = field(default_factory=LandingMemory)
    outbox: Outbox = field(default_factory=Outbox)

    @classmethod
    def create(
        cls,
        plan: MissionPlan,
        params: Params | None = None,
        *,
        camera: PinholeCamera,
        rng: np.random.Generator,
        search: str | None = None,
    ) -> MissionContext:
        """A fresh mission's context; ``search`` names the strategy (None: the params')."""
        p = params or Params()
        local_frame = LocalFrame(plan.home_lat_deg, plan.home_lon_deg)
        grid = grid_from_params(p.search, camera=camera, altitude_m=p.mission.a_h)
        strategy = search or p.search.strategy
        sp = p.search
        if sp.prior_speed_mps is None:  # the drift prior's arrival times at the cruise speed
            sp = dataclasses.replace(sp, prior_speed_mps=float(plan.cruise_speed_mps))
        search_obj = make_search(strategy, grid, sp, rng=rng, frame=local_frame)
        saliency = SaliencyModel(p.saliency)
        perception = Perception(
            saliency=saliency,
            memory=AppearanceMemory(p.appearance, map_names=saliency.map_names),
            tracker=SaliencyTracker(p.tracking),
            detector=HelipadDetector(camera, p.helipad, template_from_params(p.helipad)),
            decision=InspectionDecision(p.helipad),
        )
        mp = p.mission
        book = CandidateBook(
            min_baseline_m=mp.confirm_baseline_m,
            max_spread_ratio=mp.confirm_spread_ratio,
            min_persistence=mp.confirm_min_persistence,
            min_observations=mp.confirm_min_observations,
            strong_observations=mp.confirm_strong_observations,
            reject_radius_m=mp.reject_radius_m,
            reject_memory_s=mp.reject_memory_s,
            max_speed_mps=mp.track_max_speed_mps,
            min_speed_mps=mp.track_min_speed_mps,
        )
        glint = GlintZone(
            camera,
            plan.sun_enu,
            default_deg=mp.glint_tilt_deg,
            margin_deg=mp.glint_margin_deg,
            excess_dn=mp.glint_excess_dn,
            min_frames=mp.glint_min_frames,
        )
        return cls(
            plan=plan,
            params=p,
            camera=camera,
            local_frame=local_frame,
            grid=grid,
            search_strategy=strategy,
            search=search_obj,
            perception=perception,
            book=book,
            glint=glint,
            sun=SunGeometry.from_enu(plan.sun_enu),
        )

    # ------------------------------------------------------------------ transitions

    def go(self, time_s: float, target: Phase, reason: str, **data: Any) -> None:
        """Change phase (recording the transition with its reason); the sub-state resets."""
        self.outbox.transitions.append(Transition(time_s, self.phase, target, reason, data))
        self.phase = target
        self.phase_start_s = time_s
        self.sub = None

    def event(self, time_s: float, kind: EventKind, **data: Any) -> None:
        """Record an event of this step (time rounded to the millisecond)."""
        self.outbox.events.append({"time_s": round(time_s, 3), "event": kind.value, **data})

    # ------------------------------------------------------------------ heights

    def altitude(self, state: VehicleState) -> float:
        """Height (m) of the camera above the deck plane (z minus the deck at takeoff), >= 0.05."""
        assert self.pad_z0 is not None
        return max(0.05, float(state.position_enu_m[2]) - self.pad_z0)

    def z_for(self, altitude_m: float) -> float:
        """The z (m) that puts the UAV ``altitude_m`` above the deck plane."""
        assert self.pad_z0 is not None
        return self.pad_z0 + altitude_m

    # ------------------------------------------------------------------ glint geometry

    def glint_past_nadir_deg(self) -> float:
        """How far the learned glint reaches past the nadir: 2 R - Z (needs the sun)."""
        assert self.sun is not None
        return geometry.glint_past_nadir_deg(self.glint.radius_deg, self.sun.zenith_deg)

    def nadir_in_glint(self) -> bool:
        """Whether the learned glint reaches more than ``glint_nadir_deg`` past the nadir.

        See docs/decisions/0018-glint-nadir-deg.md.
        """
        return geometry.nadir_in_glint(
            self.glint.radius_deg, self.sun, nadir_deg=self.params.mission.glint_nadir_deg
        )

    def sunward_offset(self, altitude_m: float | None = None) -> np.ndarray:
        """(2,) offset of a hover ``altitude_m`` (None: a_h) above a point that sees it clear.

        See docs/decisions/0017-glint-hover-deg.md.
        """
        mp = self.params.mission
        return geometry.sunward_offset(
            self.sun,
            self.glint.radius_deg,
            altitude_m=mp.a_h if altitude_m is None else altitude_m,
            hover_deg=mp.glint_hover_deg,
            nadir_deg=mp.glint_nadir_deg,
            cell_m=self.grid.cell_m,
        )

    def glint_sweep(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The sweep of a vantage point's cell (:func:`.glint.glint_sweep`), or None.

        Only where the glint covers the nadir and ``glint_sweep`` is on (see
        docs/decisions/0019-glint-sweep.md).
        """
        mp = self.params.mission
        if not mp.glint_sweep or not self.nadir_in_glint():
            return None
        return geometry.glint_sweep(
            self.sun,
            self.glint.radius_deg,
            camera=self.camera,
            altitude_m=mp.a_h,
            cell_m=self.grid.cell_m,
            baseline_m=mp.glint_sweep_baseline_m,
        )

    def glint_tilt_deg(self, state: VehicleState, enu_m) -> float:
        """Tilt (deg) of the facet mirroring the sun into the camera from ``enu_m``; 90: no sun."""
        return geometry.view_glint_tilt_deg(
            self.glint.sun_enu, state.position_enu_m, self.pad_z0 or 0.0, enu_m
        )

    def allowance(self) -> float:
        """How many sightings (and as many confirmation hops) the search takes by now.

        2 + ``sighting_rate`` per vantage point (docs/decisions/0009-sighting-rate.md).
        """
        return 2.0 + self.params.mission.sighting_rate * self.log.sites_visited
