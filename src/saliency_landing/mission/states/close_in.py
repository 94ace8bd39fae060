"""The close-in inspection (Sec. V): re-find the candidate, descend with CamShift to a_m
(phase 1), then with the moment detector to a_l (phase 2), where eq. 15 decides."""

from __future__ import annotations

import numpy as np

from ...interfaces.ports import AutopilotCommand, EventKind, VehicleState
from .. import inspection, looking, motion
from ..context import MissionContext
from ..phases import CloseInStep, PerceptionDebug


class CloseIn:
    """The close-in's steps (:class:`.phases.CloseInStep`), one method each."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick of the current step; without a frame the UAV holds (but for goto and climb)."""
        c = ctx.inspection.current
        assert c is not None
        if ctx.sub is CloseInStep.GOTO:
            return self.goto(ctx, t, state, image, debug)
        if ctx.sub is CloseInStep.CLIMB:
            return self.climb(ctx, t, state)
        if image is None:  # hold position and altitude until a frame arrives
            target = ctx.inspection.target_xy
            return motion.velocity(ctx, state, target if target is not None else c.enu_m, vz=0.0)
        if ctx.sub is CloseInStep.ACQUIRE:
            return self.acquire(ctx, t, state, image, debug)
        if ctx.sub is CloseInStep.PHASE1:
            return self.phase1(ctx, t, state, image, debug)
        return self.phase2(ctx, t, state, image, debug)

    @staticmethod
    def goto(
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """Fly to the candidate at a_h (sunward of it in the glint), looking for it on the way.

        With ``en_route_detection`` (docs/decisions/0029-en-route-detection.md), one unseen
        for ``gone_after_s`` while well in view is dropped as a ghost
        (docs/decisions/0026-gone-after-s.md); the hover beside it is
        docs/decisions/0017-glint-hover-deg.md.
        """
        mp = ctx.params.mission
        ins = ctx.inspection
        c = ins.current
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        now = c.at(t)  # where a moving candidate has gone by now
        # only the candidate is looked for: new objects seen between candidates would keep
        # the queue from ever running dry
        if image is not None and mp.en_route_detection:
            height = float(pos[2])
            seen = any(
                float(np.hypot(*(motion.ground_point(ctx, state, o.centroid_px, height) - now)))
                < mp.acquire_radius_m
                for o in looking.objects_in_view(
                    ctx,
                    image,
                    ctx.altitude(state),
                    debug,
                    unrefined=True,
                    top=mp.max_objects_per_site,
                )
            )
            if seen or not motion.well_in_view(ctx, state, now):
                ins.approach_unseen_s = None
            elif ins.approach_unseen_s is None:
                ins.approach_unseen_s = t
            if (
                ins.approach_unseen_s is not None
                and t - ins.approach_unseen_s >= mp.gone_after_s - 1e-9
            ):
                ctx.book.reject(t, now, memory_s=mp.soft_reject_memory_s)
                ctx.event(t, EventKind.GONE, enu_m=[round(float(v), 2) for v in now])
                inspection.next_after_rejection(ctx, t, pos)
                return motion.goto(ctx, pos[:2], mp.a_h, camera=True)
        dest = now + ctx.sunward_offset()  # see it out of the glint
        if np.hypot(*(dest - pos[:2])) < 2.0:
            ctx.sub = CloseInStep.ACQUIRE
        return motion.goto(ctx, dest, mp.a_h, camera=mp.en_route_detection)

    @staticmethod
    def climb(ctx: MissionContext, t: float, state: VehicleState) -> AutopilotCommand:
        """Climb back to a_h after a rejection; there, the next candidate (or the search)."""
        mp = ctx.params.mission
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        if ctx.altitude(state) >= mp.a_h - 0.5:
            inspection.next_after_rejection(ctx, t, pos)
        target = ctx.inspection.target_xy
        return motion.velocity(
            ctx,
            state,
            target if target is not None else pos[:2],
            vz=mp.descent_speed_mps * 2,
            camera=False,
        )

    @staticmethod
    def acquire(
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """Find the candidate in the image and start CamShift on it.

        First among the frame's leading objects, then in a window of its own
        (docs/decisions/0028-acquire-window-m.md); not found in ``acquire_frames`` frames, a
        soft rejection (docs/decisions/0024-soft-retries.md).
        """
        mp = ctx.params.mission
        ins = ctx.inspection
        c = ins.current
        a = ctx.altitude(state)
        anchor = c.at(t) if ins.target_xy is None else ins.target_xy
        # only the leading objects, as in the search: sea clutter is dense enough that some
        # weak object lies within acquire_radius_m of any point
        best = looking.best_near(
            ctx,
            state,
            looking.objects_in_view(
                ctx, image, a, debug, unrefined=True, top=mp.max_objects_per_site
            ),
            anchor,
            a,
        )
        if best is None:
            best = looking.object_near(ctx, state, anchor, a, debug)
        if best is not None:
            obj, ground = best
            ctx.perception.tracker.init(obj.box_px)
            ins.track_size0 = (obj.box_px[2] * a, obj.box_px[3] * a)  # px x m: scales as 1/a
            if ins.target_xy is None:
                ctx.log.inspections += 1
                ins.phase1_start_s = t
            ins.target_xy = ground
            ctx.sub = CloseInStep.PHASE1
            ins.acquire_frames = 0
            ctx.event(t, EventKind.ACQUIRED, box_px=[int(v) for v in obj.box_px])
        else:
            ins.acquire_frames += 1
            if ins.acquire_frames >= mp.acquire_frames:
                ctx.event(t, EventKind.LOST_OBJECT, enu_m=[round(float(v), 2) for v in anchor])
                if ctx.nadir_in_glint():  # mostly a whitecap that got away
                    ctx.book.reject(t, anchor, memory_s=mp.soft_reject_memory_s)
                    ctx.sub = CloseInStep.CLIMB
                else:  # no detector decision behind it: retried, then a sighting
                    inspection.finish_inspection(
                        ctx, t, False, f"not found again in {mp.acquire_frames} frames", soft=True
                    )
        return motion.velocity(ctx, state, anchor + ctx.sunward_offset(a), vz=0.0)

    @staticmethod
    def phase1(
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """CamShift on the saliency guides the descent to a_m, beside the object on the
        sun's side; a track that jumps or wanders off the candidate ends it."""
        mp = ctx.params.mission
        ins = ctx.inspection
        c = ins.current
        a = ctx.altitude(state)
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        maps = looking.saliency(ctx, image, a, debug)
        # the object's expected size at this altitude bounds CamShift's window (clutter beside it)
        limit = (2.0 * ins.track_size0[0] / a + 8.0, 2.0 * ins.track_size0[1] / a + 8.0)
        tr = ctx.perception.tracker.update(maps, max_size_px=limit)
        debug.track = tr
        if tr.lost:
            ctx.sub = CloseInStep.ACQUIRE
            ctx.event(t, EventKind.TRACK_LOST, reason=tr.reason)
        else:
            ground = motion.ground_point(ctx, state, tr.center_px, a)
            # an ASV moves at most a few m/s: a track that jumps or wanders further has left it
            step_m = float(np.hypot(*(ground - ins.target_xy)))
            drift_m = float(np.hypot(*(ground - c.at(t))))
            if drift_m > mp.acquire_radius_m + 1.0 * (t - ins.phase1_start_s):
                # the window has left the candidate for good: re-acquiring would only chase it
                inspection.finish_inspection(
                    ctx, t, False, "the tracked object wandered off the candidate", soft=True
                )
                return motion.velocity(ctx, state, pos[:2], vz=0.0)
            if step_m > 0.3 + 0.05 * a:
                ctx.sub = CloseInStep.ACQUIRE
                ctx.event(t, EventKind.TRACK_REJECTED, reason="jumped")
            else:
                ins.target_xy = ground
        if t - ins.phase1_start_s > mp.phase_timeout_s:
            inspection.finish_inspection(
                ctx,
                t,
                False,
                f"phase 1 did not reach a_m within {mp.phase_timeout_s:g} s",
                soft=True,
            )
            return motion.velocity(ctx, state, ins.target_xy, vz=0.0)
        if a <= mp.a_m:
            ctx.perception.decision.reset()
            ctx.sub = CloseInStep.PHASE2
            ctx.event(t, EventKind.PHASE2, altitude_m=round(a, 2))
        # descend beside the object, on the sun's side, keeping it out of the glint
        hold = ins.target_xy + ctx.sunward_offset(a)
        err = float(np.hypot(*(hold - pos[:2])))
        vz = -2 * mp.descent_speed_mps if err < 0.25 * a else 0.0
        return motion.velocity(ctx, state, hold, vz=vz, vmax=3.0)

    @staticmethod
    def phase2(
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """The moment detector guides the descent to a_l (Sec. V-C), where eq. 15 decides.

        No detection in the first ``early_reject_frames`` frames rejects early (see
        docs/decisions/0034-early-reject-frames.md).
        """
        mp = ctx.params.mission
        ins = ctx.inspection
        decision = ctx.perception.decision
        a = ctx.altitude(state)
        debug.detector_ran = True
        det = ctx.perception.detector.detect(image, a)
        debug.detection = det
        decision.add(det)
        if det is not None:
            ins.target_xy = motion.ground_point(ctx, state, det.center_px, a)
        if decision.hits == 0 and decision.frames >= mp.early_reject_frames > 0:
            # nothing like the helipad in the first frames of phase 2: going on down to a_l
            # would only cost time
            inspection.finish_inspection(
                ctx,
                t,
                False,
                f"not the helipad: no detection in the first {mp.early_reject_frames} "
                "frames of phase 2",
                hits=0,
                frames=decision.frames,
            )
            return motion.velocity(ctx, state, ins.target_xy, vz=0.0)
        if a <= mp.a_l:
            verdict = decision.decide()
            data = {
                "score": round(float(verdict.score), 4),
                "hits": verdict.hits,
                "frames": verdict.frames,
            }
            if verdict.accepted:
                inspection.finish_inspection(
                    ctx, t, True, f"helipad confirmed at a_l: {verdict.reason}", **data
                )
            else:
                inspection.finish_inspection(
                    ctx, t, False, f"not the helipad: {verdict.reason}", **data
                )
            return motion.velocity(ctx, state, ins.target_xy, vz=0.0)
        return motion.velocity(ctx, state, ins.target_xy, vz=-mp.descent_speed_mps, vmax=2.0)
