"""The UAV's mission: an explicit state machine over the paper's behaviours (Sec. III-VI).

``MissionController.step(time_s, state, frame, messages)`` is pure logic: it takes the
autopilot's estimated :class:`VehicleState`, an optional down-camera :class:`Frame` and
the messages the link delivered, and returns an :class:`AutopilotCommand`, messages to
send, the phase transitions (each with a reason) and what perception saw. It imports
nothing from the simulator, pymavlink or a clock, so the same controller flies the
simulator and a real autopilot.

Each phase (:class:`.phases.Phase`, diagram there) is a state of :mod:`.states`, looked up
in the controller's ``Phase -> state`` table; they share a typed :class:`.MissionContext`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Protocol

import numpy as np

from ..camera import PinholeCamera
from ..config import Params
from ..geo import GridSpec
from ..interfaces.ports import (
    AbortReason,
    AutopilotCommand,
    EventKind,
    Frame,
    MissionPlan,
    VehicleState,
)
from ..perception.frames import frame_defect
from ..search.utility import SearchStrategy
from . import link
from .context import MissionContext
from .phases import (
    BUDGET_PHASES,
    GLINT_LEARN_PHASES,
    LANDING_PHASES,
    TERMINAL_PHASES,
    ControllerOutput,
    PerceptionDebug,
    Phase,
    SubState,
)
from .states.close_in import CloseIn
from .states.global_search import GlobalSearch
from .states.landing import CONTROL_DT_S, AssistedLanding, Landed, PrepDescent
from .states.local_search import LocalSearch
from .states.takeoff import TakeoffLearn
from .states.transit import Abort, Return, Task, Transit

__all__ = ["STATES", "MissionController", "State", "check_budget"]


class State(Protocol):
    """A phase's behaviour: one control tick returns the autopilot command."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand: ...


#: a jump (m) of the estimated position beyond its velocity's motion in one tick that is a
#: jump of the estimate itself (GPS glitches are 3-30 m; a tick at 10 m/s moves 1 m)
NAV_JUMP_M = 2.0

#: the state that flies each phase
STATES: dict[Phase, State] = {
    Phase.TAKEOFF_LEARN: TakeoffLearn(),
    Phase.TRANSIT: Transit(),
    Phase.TASK: Task(),
    Phase.RETURN: Return(),
    Phase.GLOBAL_SEARCH: GlobalSearch(),
    Phase.LOCAL_SEARCH: LocalSearch(),
    Phase.CLOSE_IN: CloseIn(),
    Phase.PREP_DESCENT: PrepDescent(),
    Phase.ASSISTED_LANDING: AssistedLanding(),
    Phase.LANDED: Landed(),
    Phase.ABORT: Abort(),
}


def check_budget(ctx: MissionContext, time_s: float, state: VehicleState) -> None:
    """Abort in the transit, the task, the return, the searches and the close-in when the
    way home is at risk.

    That is when the time left or the battery does not cover ``battery_reserve_s`` +
    distance / cruise speed, or the global search has used ``max_sites`` vantage points
    (docs/decisions/0035-max-sites.md). The takeoff (over home) is not cut short; the
    landing (over the deck, the nearest place to come down) only when the time or battery
    left no longer covers ``battery_reserve_s``.
    """
    mp, log = ctx.params.mission, ctx.log
    if ctx.phase in LANDING_PHASES:
        remaining = ctx.plan.budget_s - time_s
        if remaining < mp.battery_reserve_s:
            log.abort_cause = AbortReason.TIME_BUDGET
            log.abort_reason = (
                f"time budget: {remaining:.0f} s left in the landing, under the "
                f"{mp.battery_reserve_s:g} s reserve"
            )
        elif state.battery_fraction < mp.battery_reserve_s / max(ctx.plan.budget_s, 1.0):
            log.abort_cause = AbortReason.BATTERY
            log.abort_reason = f"battery at {100 * state.battery_fraction:.0f}% in the landing"
        if log.abort_reason:
            ctx.go(time_s, Phase.ABORT, log.abort_reason)
        return
    if ctx.phase not in BUDGET_PHASES:
        return
    home_dist = float(np.hypot(*state.position_enu_m[:2]))
    needed = mp.battery_reserve_s + home_dist / ctx.plan.cruise_speed_mps
    remaining = ctx.plan.budget_s - time_s
    if remaining < needed:
        log.abort_cause = AbortReason.TIME_BUDGET
        log.abort_reason = (
            f"time budget: {remaining:.0f} s left, {needed:.0f} s needed to get home "
            "with the reserve"
        )
    elif state.battery_fraction < needed / max(ctx.plan.budget_s, 1.0):
        log.abort_cause = AbortReason.BATTERY
        log.abort_reason = f"battery at {100 * state.battery_fraction:.0f}%"
    elif log.sites_visited >= mp.max_sites and ctx.phase == Phase.GLOBAL_SEARCH:
        log.abort_cause = AbortReason.SEARCH_EXHAUSTED
        log.abort_reason = f"search exhausted after {log.sites_visited} vantage points"
    if log.abort_reason:
        ctx.go(time_s, Phase.ABORT, log.abort_reason)


class MissionController:
    """The UAV side of the paper's system (see the module docstring for the phases)."""

    #: the control period the paper's system runs at (10 Hz)
    control_dt_s = CONTROL_DT_S

    def __init__(
        self,
        plan: MissionPlan,
        params: Params | None = None,
        *,
        camera: PinholeCamera,
        rng: np.random.Generator,
        search: str | None = None,
    ):
        """``search`` names the global search strategy; None takes ``params.search.strategy``.

        A set ``params.mission.cruise_speed_mps`` replaces the plan's cruise speed.
        """
        cruise = None if params is None else params.mission.cruise_speed_mps
        if cruise is not None:
            plan = dataclasses.replace(plan, cruise_speed_mps=float(cruise))
        self._ctx = MissionContext.create(plan, params, camera=camera, rng=rng, search=search)

    # ------------------------------------------------------------------ read-only views

    @property
    def context(self) -> MissionContext:
        """The mission's context (the states' shared memory)."""
        return self._ctx

    @property
    def plan(self) -> MissionPlan:
        """The mission plan given before takeoff."""
        return self._ctx.plan

    @property
    def params(self) -> Params:
        """The parameters the mission flies with."""
        return self._ctx.params

    @property
    def camera(self) -> PinholeCamera:
        """The down camera model."""
        return self._ctx.camera

    @property
    def phase(self) -> Phase:
        """The current phase."""
        return self._ctx.phase

    @property
    def sub_state(self) -> SubState | None:
        """The step inside the phase (takeoff's learning guide, the close-in's step), or None."""
        return self._ctx.sub

    @property
    def finished(self) -> bool:
        """True once the controller has landed (motors cut) or aborted."""
        return self._ctx.phase in TERMINAL_PHASES

    @property
    def grid(self) -> GridSpec:
        """The search grid."""
        return self._ctx.grid

    @property
    def search(self) -> SearchStrategy:
        """The global search strategy (its maps for figures)."""
        return self._ctx.search

    @property
    def search_strategy(self) -> str:
        """The global search strategy's name."""
        return self._ctx.search_strategy

    @property
    def sites_visited(self) -> int:
        """Vantage points searched so far."""
        return self._ctx.log.sites_visited

    @property
    def inspections(self) -> int:
        """Close-in inspections that found their candidate."""
        return self._ctx.log.inspections

    @property
    def time_found_s(self) -> float | None:
        """When the helipad was confirmed (s), or None."""
        return self._ctx.log.time_found_s

    @property
    def frames_processed(self) -> int:
        """Down-camera frames received."""
        return self._ctx.log.frames_processed

    @property
    def abort_reason(self) -> str | None:
        """The abort's message, or None."""
        return self._ctx.log.abort_reason

    @property
    def abort_cause(self) -> AbortReason | None:
        """Why the controller aborted, or None."""
        return self._ctx.log.abort_cause

    @property
    def vantage_points(self) -> list[dict[str, Any]]:
        """One record per vantage point: time, site, ENU position, cell."""
        return self._ctx.log.vantage_points

    @property
    def inspection_log(self) -> list[dict[str, Any]]:
        """One record per ended inspection: time, position, accepted, reason."""
        return self._ctx.log.inspection_log

    # ------------------------------------------------------------------ control

    def step(
        self,
        time_s: float,
        state: VehicleState,
        frame: Frame | None,
        messages: list | tuple = (),
    ) -> ControllerOutput:
        """One control tick: returns the autopilot command and what to send over the link."""
        if not math.isfinite(time_s):
            raise ValueError(f"time_s must be finite, got {time_s!r}")
        ctx = self._ctx
        dt = self.control_dt_s if ctx.last_time_s is None else max(1e-3, time_s - ctx.last_time_s)
        ctx.last_time_s = time_s
        ctx.outbox.transitions, ctx.outbox.events, ctx.outbox.messages = [], [], []
        debug = PerceptionDebug()
        image = None if frame is None else frame.image
        if image is not None and (defect := frame_defect(image)) is not None:
            ctx.event(time_s, EventKind.FRAME_REJECTED, defect=defect)
            image = None  # as a dropped frame: nothing is learned or seen in it
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        if ctx.pad_z0 is None:  # the UAV starts on the helipad
            ctx.pad_z0 = float(pos[2])
            ctx.hold_xy = pos[:2].copy()
            ctx.yaw_rad = float(state.yaw_rad)
        self._follow_nav_jump(time_s, state, pos)
        link.track_wind(ctx, state, dt)
        link.handle_messages(ctx, time_s, messages)
        anchor = pos[:2] if ctx.site.search_anchor is None else ctx.site.search_anchor
        ctx.search.step(min(dt, 0.5 * ctx.params.search.tau_s), uav_enu_m=anchor)
        if image is not None:
            ctx.log.frames_processed += 1
            self._learn_glint(time_s, state, image, pos)
        check_budget(ctx, time_s, state)
        command = STATES[ctx.phase].step(ctx, time_s, state, image, debug)
        out = ctx.outbox
        return ControllerOutput(command, out.messages, out.transitions, out.events, debug)

    def _follow_nav_jump(self, time_s: float, state: VehicleState, pos) -> None:
        """When the estimated position jumps by more than NAV_JUMP_M beyond what the estimated
        velocity moved it since the previous state (a GPS glitch, or the end of one), the
        ground positions measured in the estimate's frame seconds ago move with it: the
        inspection's target, its candidate and the one to retry, and the landing's sightings.
        The close-in would otherwise reject the object it is over. States are compared on
        their own time stamps; an older or repeated one is skipped."""
        ctx = self._ctx
        ts = float(state.time_s)
        last = ctx.last_nav_xy
        if last is not None and not ts > last[0]:
            return
        xy = pos[:2].copy()
        v = np.asarray(state.velocity_enu_mps, dtype=np.float64)[:2].copy()
        ctx.last_nav_xy = (ts, xy, v)
        if last is None:
            return
        jump = xy - last[1] - 0.5 * (v + last[2]) * (ts - last[0])
        if not float(np.hypot(*jump)) > NAV_JUMP_M:
            return
        ins = ctx.inspection
        if ins.target_xy is not None:
            ins.target_xy = ins.target_xy + jump
        for c in {id(c): c for c in (ins.current, ins.retry) if c is not None}.values():
            c.enu_m = c.enu_m + jump
        seen = ctx.landing.sightings
        seen[:] = [(t, p + jump) for t, p in seen]
        ctx.event(time_s, EventKind.NAV_JUMP, jump_m=[round(float(u), 2) for u in jump])

    def _learn_glint(
        self, time_s: float, state: VehicleState, image: np.ndarray, pos: np.ndarray
    ) -> None:
        """Add a frame taken at the search altitude to the glint's mean (``glint_learn``).

        See docs/decisions/0015-glint-learn.md.
        """
        ctx = self._ctx
        mp = ctx.params.mission
        if (
            mp.glint_learn
            and ctx.phase in GLINT_LEARN_PHASES
            and pos[2] - ctx.pad_z0 >= 0.9 * mp.a_h
        ):
            ctx.glint.add(image, float(state.yaw_rad))
            if ctx.glint.frames == ctx.glint.min_frames:  # just learned
                ctx.event(
                    time_s,
                    EventKind.GLINT,
                    radius_deg=round(ctx.glint.radius_deg, 1),
                    frames=ctx.glint.frames,
                )

    def summary(self) -> dict[str, Any]:
        """Counters for the mission summary."""
        log = self._ctx.log
        return {
            "sites_visited": log.sites_visited,
            "inspections": log.inspections,
            "time_to_find_s": log.time_found_s,
            "frames_processed": log.frames_processed,
            "phase": self._ctx.phase.value,
            "abort_reason": log.abort_reason,
        }
