"""Takeoff and learning (Sec. III): climb over the helipad, learning its appearance per altitude."""

from __future__ import annotations

import numpy as np

from ...camera import PinholeCamera
from ...interfaces.ports import AutopilotCommand, VehicleState
from ...perception.tracking import TrackResult
from .. import motion
from ..context import MissionContext
from ..glint import grid_yaw
from ..phases import LearnStep, PerceptionDebug, Phase


class TakeoffLearn:
    """Climb to a_h over the helipad; below a_m the detector, above it CamShift, gives the
    helipad's box, whose top-down saliency weights are learned per altitude (eq. 5-8).

    A tracker lost during the climb restarts on the next frame from the box last learned,
    scaled to the altitude; above a_m, if that fails too, from the detector's box. The frame
    that lost it teaches nothing.
    """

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
            bound = (2.5 * pad_px + 8.0, 2.5 * pad_px + 8.0)
            was_lost = per.tracker.lost  # on an earlier frame: this one restarts it
            tr = TakeoffLearn._follow(ctx, maps, a, bound)
            if tr.lost and was_lost and a > mp.a_m:  # no scaled box held: the detector's
                debug.detector_ran = True
                det = per.detector.detect(image, a)
                debug.detection = det
                if det is not None:
                    per.tracker.init(motion.pad_box(det))
                    tr = per.tracker.update(maps, max_size_px=bound)
            debug.track = tr
            if not tr.lost:
                box = tr.box_px
                ctx.sub = LearnStep.CAMSHIFT
        if box is not None:
            debug.learned = per.memory.observe(maps, box, a)

    @staticmethod
    def _follow(ctx: MissionContext, maps, a: float, bound: tuple[float, float]) -> TrackResult:
        """One CamShift step; a tracker lost on an earlier frame first restarts from the box
        last learned, scaled to ``a`` m (:func:`climbed_box`), so one bad frame does not end
        the learning."""
        per = ctx.perception
        if per.tracker.lost and per.memory.entries:
            last = per.memory.entries[-1]
            box = climbed_box(last.box_px, last.altitude_m, a, ctx.camera)
            if box is not None:
                per.tracker.init(box)
        return per.tracker.update(maps, max_size_px=bound)


def climbed_box(
    box_px: tuple[int, int, int, int], altitude_m: float, now_m: float, camera: PinholeCamera
) -> tuple[int, int, int, int] | None:
    """Where the box ``box_px`` (x, y, w, h) px of the pad seen from ``altitude_m`` m lies
    from ``now_m`` m straight above: its size and its offset from the principal point scale
    by ``altitude_m / now_m`` (u - c = f X / a). Clipped to the image; None if outside it."""
    k = float(altitude_m) / max(float(now_m), 1e-6)
    x, y, w, h = box_px
    cx, cy = float(camera.K[0, 2]), float(camera.K[1, 2])
    mx, my = cx + k * (x + 0.5 * w - cx), cy + k * (y + 0.5 * h - cy)
    half_w, half_h = 0.5 * max(1.0, k * w), 0.5 * max(1.0, k * h)
    x0, y0 = max(0, round(mx - half_w)), max(0, round(my - half_h))
    x1, y1 = min(camera.width, round(mx + half_w)), min(camera.height, round(my + half_h))
    if x1 <= x0 or y1 <= y0:
        return None
    return (x0, y0, x1 - x0, y1 - y0)
