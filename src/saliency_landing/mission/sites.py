"""Arriving at a vantage point and the flights at a_h inside its local search."""

from __future__ import annotations

import numpy as np

from .context import MissionContext
from .phases import HopState, Phase


def start_hop(ctx: MissionContext, t: float, to_enu, hop: HopState, length_m: float) -> None:
    """Fly, looking, ``length_m`` to ``to_enu`` (2,) at a_h before the site's frames.

    ``FLYING`` for a confirmation hop or the datum look, ``SWEEPING`` for a glint sweep
    (docs/decisions/0019-glint-sweep.md). A flight that takes far longer than it should (a
    gust, a GPS jump) ends after 5 s + 3 x its length at cruise speed.
    """
    site = ctx.site
    site.hop = hop
    site.hop_deadline_s = t + 5.0 + 3.0 * float(length_m) / ctx.plan.cruise_speed_mps
    site.site_frames = 0
    site.hover_views = {}
    site.vantage_enu = np.asarray(to_enu, dtype=np.float64).copy()


def arrive_at_site(ctx: MissionContext, t: float, enu, reason: str, *, cell_enu=None) -> None:
    """Start the local search at ``enu`` (2,) and tell the search of a visit to ``cell_enu``.

    ``cell_enu`` defaults to ``enu``; a sweep starts outside the cell it searches, and with
    ``sweep_proximity_at_cell`` G_v stays centred on that cell while it is searched (see
    docs/decisions/0022-sweep-proximity-at-cell.md).
    """
    site = ctx.site
    ctx.log.sites_visited += 1
    searched = enu if cell_enu is None else cell_enu
    ctx.search.visit(searched)
    site.vantage_enu = np.asarray(enu, dtype=np.float64).copy()
    site.site_frames = 0
    site.hover_views = {}
    site.border_looked = False
    site.hop = None
    if site.sweep_end is not None:
        if ctx.params.mission.sweep_proximity_at_cell:
            site.search_anchor = np.asarray(searched, dtype=np.float64)[:2].copy()
        length = float(np.hypot(*(site.sweep_end - site.vantage_enu)))
        start_hop(ctx, t, site.sweep_end, HopState.SWEEPING, length)
    cell = ctx.grid.enu_to_cell(float(searched[0]), float(searched[1]))
    ctx.log.vantage_points.append(
        {
            "time_s": round(t, 3),
            "site": ctx.log.sites_visited,
            "enu_m": [round(float(enu[0]), 2), round(float(enu[1]), 2)],
            "cell": list(cell) if cell else None,
        }
    )
    ctx.go(t, Phase.LOCAL_SEARCH, reason, site=ctx.log.sites_visited)
