"""Starting and ending the close-in inspection of a candidate, and choosing the next one."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..interfaces.ports import EventKind
from . import link, looking
from .candidates import Candidate
from .context import MissionContext
from .phases import CloseInStep, Phase


def pick(ctx: MissionContext, queued: list[Candidate], uav_enu_m) -> Candidate:
    """The candidate to inspect next of ``queued`` (best value first).

    The nearest to the UAV of those within ``inspect_value_margin`` of the best value (ties:
    the higher value, then east, north); the best when the margin is 0. See
    docs/decisions/0032-inspect-value-margin.md.
    """
    margin = ctx.params.mission.inspect_value_margin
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


def start_inspection(ctx: MissionContext, t: float, candidate: Candidate) -> None:
    """Take ``candidate`` off the book's queue and fly the close-in to it."""
    ctx.book.take(candidate)
    ins = ctx.inspection
    ins.current = candidate
    ins.target_xy = None
    ins.acquire_frames = 0
    ins.approach_unseen_s = None
    ctx.go(
        t,
        Phase.CLOSE_IN,
        f"inspecting the object at ({candidate.enu_m[0]:.1f}, {candidate.enu_m[1]:.1f}) m"
        f" with value {candidate.value:.3f}",
        value=round(float(candidate.value), 4),
        observations=candidate.observations,
        surround_ratio=round(float(candidate.surround_ratio), 3),
        persistence=round(float(candidate.persistence), 3),
    )
    ctx.sub = CloseInStep.GOTO


def finish_inspection(
    ctx: MissionContext, t: float, accepted: bool, reason: str, *, soft: bool = False, **data
) -> None:
    """End the inspection of the current candidate: accepted, the landing starts; else a climb.

    ``soft`` rejections (no detector decision behind them) are retried ``soft_retries``
    times (docs/decisions/0024-soft-retries.md), then remembered for
    ``soft_reject_memory_s`` only (docs/decisions/0027-soft-reject-memory-s.md) and told to
    the search as a sighting (docs/decisions/0025-soft-reject-sighting.md). A detector's
    rejection rules its cell's sightings out (docs/decisions/0010-rule-out.md).
    """
    c = ctx.inspection.current
    assert c is not None
    where = c.at(t)  # a moving candidate: where it has gone
    ctx.log.inspection_log.append(
        {
            "time_s": round(t, 3),
            "enu_m": [round(float(v), 2) for v in where],
            "accepted": accepted,
            "reason": reason,
            **data,
        }
    )
    if accepted:
        ctx.log.time_found_s = t
        ctx.go(t, Phase.PREP_DESCENT, reason, **data)
        link.send_assist(ctx, t, force=True)
        return
    mp = ctx.params.mission
    if soft and c.retries < mp.soft_retries and not ctx.nadir_in_glint():
        # once more from the top: after the climb, next_after_rejection takes it
        ctx.inspection.retry = dataclasses.replace(c, retries=c.retries + 1)
        ctx.sub = CloseInStep.CLIMB
        ctx.event(
            t, EventKind.RETRY, reason=reason, enu_m=[round(float(v), 2) for v in where], **data
        )
        return
    ctx.book.reject(t, where, memory_s=mp.soft_reject_memory_s if soft else mp.reject_memory_s)
    if not soft:
        ctx.search.rule_out(where)  # the detector's word: its sightings mislead
    elif mp.soft_reject_sighting:
        looking.sighting(ctx, t, where)  # not ruled out: the search should come back
    ctx.sub = CloseInStep.CLIMB
    ctx.event(
        t, EventKind.REJECTED, reason=reason, enu_m=[round(float(v), 2) for v in where], **data
    )


def next_after_rejection(ctx: MissionContext, t: float, uav_enu_m) -> None:
    """After a rejection's climb: the retry if one is due, else the next queued candidate
    (:func:`pick`), else back to the global search."""
    ins = ctx.inspection
    ins.current = None
    ins.target_xy = None
    if ins.retry is not None:
        retry, ins.retry = ins.retry, None
        start_inspection(ctx, t, retry)
        return
    queued = ctx.book.queue(t)
    if queued:
        start_inspection(ctx, t, pick(ctx, queued, uav_enu_m))
    else:
        ctx.go(t, Phase.GLOBAL_SEARCH, "every object of interest here was rejected")
