"""Transit to the task's site, the task, the return to the last known position, and the abort."""

from __future__ import annotations

import numpy as np

from ...interfaces.ports import AutopilotCommand, VehicleState
from .. import looking, motion, sites
from ..context import MissionContext
from ..phases import PerceptionDebug, Phase


class Transit:
    """Fly to the remote site at a_h."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: the task starts within 2 m of the site."""
        site = np.asarray(ctx.plan.remote_site_enu_m, dtype=np.float64)
        if np.hypot(*(site - state.position_enu_m[:2])) < 2.0:
            ctx.go(t, Phase.TASK, "reached the remote site")
        return motion.goto(ctx, site, ctx.params.mission.a_h)


class Task:
    """Hold at the remote site for the plan's ``task_s``.

    With ``glint_learn_task`` the camera learns the glint there until it is learned (see
    docs/decisions/0016-glint-learn-task.md).
    """

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: after ``task_s`` the return starts."""
        mp = ctx.params.mission
        if t - ctx.phase_start_s >= ctx.plan.task_s:
            ctx.go(
                t,
                Phase.RETURN,
                f"task done after {ctx.plan.task_s:g} s; returning to the last known "
                f"helipad position ({ctx.last_known_enu[0]:.0f}, {ctx.last_known_enu[1]:.0f}) m",
            )
        learn = mp.glint_learn and mp.glint_learn_task and ctx.glint.sun_enu is not None
        return motion.goto(
            ctx, ctx.plan.remote_site_enu_m, mp.a_h, camera=learn and not ctx.glint.learned
        )


class Return:
    """Fly back to the last known helipad position, its site the datum, looking near it.

    A search that knows where the ASV has gone (a drift model, or the square's predicted
    datum) gives the point to fly to instead (``return_point``).

    Objects are looked for within ``return_look_m`` of it (see
    docs/decisions/0030-return-look-m.md) with ``en_route_detection``
    (docs/decisions/0029-en-route-detection.md).
    """

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: the local search starts within 2.5 m of the last known position (or the
        search's return point)."""
        mp = ctx.params.mission
        point = ctx.search.return_point()
        dest = ctx.last_known_enu if point is None else point
        dist = float(np.hypot(*(dest - state.position_enu_m[:2])))
        look = mp.en_route_detection and dist < mp.return_look_m
        if image is not None and look:
            looking.look_for_objects(ctx, t, state, image, debug, source="en-route")
            looking.overfly(ctx, state)
        if dist < 2.5:
            what = "the last known helipad position" if point is None else "the search's datum"
            sites.arrive_at_site(ctx, t, dest, f"reached {what}")
            ctx.site.datum_site = ctx.log.sites_visited
        return motion.goto(ctx, dest, mp.a_h, camera=look)


class Abort:
    """Return to home and hold there: never a landing the controller is not sure of."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: a position setpoint over home at a_h."""
        return motion.goto(ctx, (0.0, 0.0), ctx.params.mission.a_h)
