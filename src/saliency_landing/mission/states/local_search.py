"""The local search at a vantage point (Sec. IV-V): the site's frames, then what is queued."""

from __future__ import annotations

import numpy as np

from ...interfaces.ports import AutopilotCommand, EventKind, VehicleState
from .. import inspection, looking, motion, sites
from ..context import MissionContext
from ..glint import sun_side_hidden_m
from ..phases import HopState, PerceptionDebug, Phase


class LocalSearch:
    """Hold at the vantage point for three frames (after a sweep or a hop, if one), then
    look at the hover's best object if the image border cut it, or inspect the best
    confirmed candidate, or hop towards one short of its baseline, or look at the datum's
    glint-hidden side, or go back to the global search."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick; frames on a hop or sweep feed the book, not the site's three."""
        mp = ctx.params.mission
        site = ctx.site
        hold = site.vantage_enu
        settled = t - ctx.phase_start_s >= 1.0
        if site.hop in (HopState.FLYING, HopState.SWEEPING):
            # frames on the way count towards the baseline, not towards the site's three
            if image is not None:
                looking.look_for_objects(ctx, t, state, image, debug, source="site")
            # there, or (a gust, a GPS jump) taking far longer than the flight should
            late = t > site.hop_deadline_s
            if late or np.hypot(*(hold - state.position_enu_m[:2])) < 2.5:
                site.hop = HopState.DONE
            return motion.goto(ctx, hold, mp.a_h, camera=True)
        if image is not None and settled:
            looking.look_for_objects(ctx, t, state, image, debug, source="site")
            site.site_frames += 1
            for track_id, value, whole, part in site.last_views:
                best, was_whole, was_part = site.hover_views.get(track_id, (value, False, False))
                site.hover_views[track_id] = (
                    max(best, value),
                    was_whole or whole,
                    was_part or part,
                )
        if site.site_frames >= 3:
            if self.border_look(ctx, t, state):
                return motion.goto(ctx, site.vantage_enu, mp.a_h, camera=True)
            queued = [c for c in ctx.book.queue(t) if looking.still_there(ctx, t, state, c)]
            if queued:
                site.vantage_enu = None
                inspection.start_inspection(
                    ctx, t, inspection.pick(ctx, queued, state.position_enu_m)
                )
            elif self.confirm_hop(ctx, t, state) or self.datum_look(ctx, t):
                return motion.goto(ctx, site.vantage_enu, mp.a_h, camera=True)
            else:
                site.vantage_enu = None
                ctx.go(t, Phase.GLOBAL_SEARCH, "no object of interest at this vantage point")
        return motion.goto(ctx, hold, mp.a_h, camera=True)

    @staticmethod
    def confirm_hop(ctx: MissionContext, t: float, state: VehicleState) -> bool:
        """Hop ``confirm_hop_m`` towards an object seen clear but from too short a baseline.

        Hovering adds no baseline; the hop's frames feed the book on the way. Once per
        vantage point and within the sightings' allowance (:meth:`.MissionContext.allowance`).
        Returns whether a hop started. See docs/decisions/0023-confirm-hop-m.md.
        """
        mp = ctx.params.mission
        site = ctx.site
        if mp.confirm_hop_m <= 0 or site.hop is not None:
            return False
        site.hop = HopState.DONE
        if ctx.nadir_in_glint() or ctx.log.hops >= ctx.allowance():
            return False  # in the glint, clear sightings are mostly whitecaps
        book = ctx.book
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
        elif ctx.sun is not None:
            sun = ctx.sun.unit_xy
            direction = np.array([-sun[1], sun[0]])
        else:
            direction = np.array([1.0, 0.0])
        ctx.log.hops += 1
        sites.start_hop(
            ctx, t, uav + mp.confirm_hop_m * direction, HopState.FLYING, mp.confirm_hop_m
        )
        ctx.event(
            t,
            EventKind.CONFIRM_HOP,
            enu_m=[round(float(v), 2) for v in best.enu_m],
            to_enu_m=[round(float(v), 2) for v in site.vantage_enu],
            baseline_m=round(best.baseline_m, 2),
        )
        return True

    @staticmethod
    def border_look(ctx: MissionContext, t: float, state: VehicleState) -> bool:
        """Fly over the hover's best object when every view of it was cut by the image border.

        Of the hold point's objects whole in view or cut like a part of the recalled box
        (:func:`.looking.part_similarity` at least :data:`.looking.PART_MIN_SIMILARITY`), the best
        (eq. 9), when the border cut each view of it and its track is neither confirmed nor
        seen clear ``min_observations`` times: a hull about half its length inside a
        footprint's edge is cut by both neighbouring hovers. The hop ends over it, at least
        ``min_baseline_m`` from the hover, so its frames see it whole and confirm it. Once per
        vantage point; not when the glint covers the nadir, nor beyond the sightings'
        allowance (:meth:`.MissionContext.allowance`). Returns whether a hop started. See
        docs/decisions/0053-border-look.md.
        """
        site, book = ctx.site, ctx.book
        if not ctx.params.mission.border_look or site.border_looked or not site.hover_views:
            return False
        site.border_looked = True
        if ctx.nadir_in_glint() or ctx.log.border_looks >= ctx.allowance():
            return False
        # the objects that can be the helipad: seen whole, or cut like a part of it
        like = {k: v for k, v in site.hover_views.items() if v[1] or v[2]}
        if not like:
            return False
        best_id = max(like, key=lambda k: (like[k][0], -k))  # ties: the older track
        track = next((tr for tr in book.tracks if tr.track_id == best_id), None)
        if like[best_id][1] or track is None or book.confirmed(track):
            return False
        where = track.position_at(t)
        if track.clear_observations >= book.min_observations or book.is_rejected(t, where):
            return False
        uav = np.asarray(state.position_enu_m[:2], dtype=np.float64)
        dist = float(np.hypot(*(where - uav)))
        if dist < 1.0:
            return False  # right below: the border cannot cut it
        length = max(dist, book.min_baseline_m)
        ctx.log.border_looks += 1
        sites.start_hop(ctx, t, uav + (where - uav) * (length / dist), HopState.FLYING, length)
        ctx.event(
            t,
            EventKind.CONFIRM_HOP,
            enu_m=[round(float(v), 2) for v in where],
            to_enu_m=[round(float(v), 2) for v in site.vantage_enu],
            baseline_m=round(track.baseline_m, 2),
            cut_by_border=True,
        )
        return True

    @staticmethod
    def datum_look(ctx: MissionContext, t: float) -> bool:
        """Look once at the sun's side of the last known position that the glint hides.

        Where the glint leaves the nadir clear but starts Z - 2R short of it on the sun's
        side, fly sunward, looking, until the cell's sunward corner is at the glint's edge
        (:func:`.glint.sun_side_hidden_m`, at most 0.7 of a cell), and take the site's
        frames there; not where little is hidden (< 3 m) or the glint covers the nadir.
        Returns whether the UAV flies. See docs/decisions/0031-datum-glint-look.md.
        """
        site = ctx.site
        if site.datum_site != ctx.log.sites_visited:  # None after the look, or elsewhere
            return False
        site.datum_site = None
        mp = ctx.params.mission
        if not mp.datum_glint_look or ctx.sun is None or ctx.nadir_in_glint():
            return False
        s = ctx.sun.unit_xy
        cell = ctx.grid.cell_m
        hidden_m = sun_side_hidden_m(ctx.sun, ctx.glint.radius_deg, altitude_m=mp.a_h, cell_m=cell)
        if hidden_m < 3.0:
            return False
        length = min(hidden_m, 0.7 * cell)
        sites.start_hop(ctx, t, site.vantage_enu + length * s, HopState.FLYING, length)
        ctx.event(
            t,
            EventKind.DATUM_LOOK,
            to_enu_m=[round(float(v), 2) for v in site.vantage_enu],
            hidden_m=round(hidden_m, 2),
        )
        return True
