"""Takeoff and learning (Sec. III): climb over the helipad, learning its appearance per altitude."""

from __future__ import annotations

import numpy as np

from ...interfaces.ports import AutopilotCommand, VehicleState
from .. import motion
from ..context import MissionContext
from ..glint import grid_yaw
from ..phases import LearnStep, PerceptionDebug, Phase


class TakeoffLearn:
    """Climb to a_h over the helipad; below a_m the detector, above it CamShift, gives the
    helipad's box, whose top-down saliency weights are learned per altitude (eq. 5-8)."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: learn from ``image`` (HxWx3 BGR) if high enough; at a_h, the transit.

        At a_h the UAV turns to the search heading ``search_yaw`` (see
        docs/decisions/0013-search-yaw.md).
        """
        mp = ctx.params.mission
        a = ctx.altitude(state)
        if image is not None and a >= mp.learn_min_altitude_m:
            self._learn(ctx, image, a, debug)
        if a >= mp.a_h - 0.3:
            if mp.search_yaw != "takeoff":
                sun = mp.search_yaw == "sun" and ctx.sun is not None
                ctx.yaw_rad = grid_yaw(ctx.yaw_rad, ctx.sun.xy if sun else None)
            ctx.search_yaw = ctx.yaw_rad  # held between sweeps
            memory = ctx.perception.memory
            ctx.go(
                t,
                Phase.TRANSIT,
                f"reached a_h = {mp.a_h:g} m; {len(memory)} appearance entries learned",
                learned=len(memory),
            )
            return motion.goto(ctx, ctx.plan.remote_site_enu_m, mp.a_h)
        return motion.velocity(
            ctx, state, ctx.hold_xy, vz=mp.descent_speed_mps, gain=0.5, vmax=1.0, camera=True
        )

    @staticmethod
    def _learn(ctx: MissionContext, image: np.ndarray, a: float, debug: PerceptionDebug) -> None:
        mp = ctx.params.mission
        per = ctx.perception
        maps = per.saliency.compute(image, weights=per.memory.current_weights)
        debug.maps = maps
        box = None
        if a <= mp.a_m:
            debug.detector_ran = True
            det = per.detector.detect(image, a)
            debug.detection = det
            if det is not None:
                box = motion.pad_box(det)
                per.tracker.init(box)
                ctx.sub = LearnStep.DETECTOR
        if box is None and ctx.sub in (LearnStep.DETECTOR, LearnStep.CAMSHIFT):
            # the helipad's size at this altitude bounds the window (f L / a, margin for its ASV)
            pad_px = ctx.camera.size_px(ctx.params.helipad.size_m, a)
            tr = per.tracker.update(maps, max_size_px=(2.5 * pad_px + 8.0, 2.5 * pad_px + 8.0))
            debug.track = tr
            if not tr.lost:
                box = tr.box_px
                ctx.sub = LearnStep.CAMSHIFT
        if box is not None:
            debug.learned = per.memory.observe(maps, box, a)
