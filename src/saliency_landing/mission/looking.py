"""Looking for objects of interest (eq. 9-11) and telling the candidate book and the search.

Shared by the phases flown at the search altitude and by the close-in: the saliency with
the appearance recalled for the altitude, the plausible objects, their ground points, the
book's observations and the search's sightings and overflights.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..config import MissionParams
from ..interfaces.ports import EventKind, VehicleState
from ..perception.appearance import AppearanceEntry
from ..perception.objects import SalientObject, find_objects
from ..perception.saliency import SaliencyMaps
from . import motion
from .candidates import Candidate
from .context import MissionContext
from .phases import PerceptionDebug

#: A box cut by the image border is like a part of the recalled box at this Phi (eq. 10) of
#: its uncut sides or more: a 3 m x 2 m hull's box sides span 2-3.6 m with its heading, within
#: 0.7 of each other, while the sun's glint along a border is a box up to twice as long.
PART_MIN_SIMILARITY = 0.7

#: A recalled box is resized to the altitude it is used at when its entry was learned more
#: than this share of that altitude away (the learning ended short of it); nearer, the size
#: differs by under 3 px at a_h and the entry's box is used as learned.
RESIZE_GAP = 0.05


def recalled_box(
    entry: AppearanceEntry | None, altitude_m: float
) -> tuple[int, int, int, int] | None:
    """The box b-hat of eq. (10) for ``altitude_m`` m from the recalled ``entry``, or None.

    The pad's size in pixels is f L / a, so an entry learned at a_e more than
    :data:`RESIZE_GAP` x ``altitude_m`` away has its width and height (px) scaled by
    a_e / ``altitude_m`` about the box's centre (each at least 1 px); else its box as learned.
    """
    if entry is None:
        return None
    ratio = float(entry.altitude_m) / max(float(altitude_m), 1e-6)
    if abs(1.0 - ratio) <= RESIZE_GAP:
        return entry.box_px
    x, y, w, h = entry.box_px
    sw, sh = max(1, round(w * ratio)), max(1, round(h * ratio))
    return (round(x + 0.5 * (w - sw)), round(y + 0.5 * (h - sh)), sw, sh)


def saliency(
    ctx: MissionContext, image: np.ndarray, altitude_m: float, debug: PerceptionDebug
) -> SaliencyMaps:
    """The saliency of ``image`` (eq. 1-8) weighted as learned for ``altitude_m``, in ``debug``."""
    memory = ctx.perception.memory
    entry = memory.recall(altitude_m)
    weights = None if entry is None else entry.weights
    maps = ctx.perception.saliency.compute(image, weights=weights)
    debug.maps = maps
    return maps


def plausible_objects(
    objects: list[SalientObject], mp: MissionParams, width: int, height: int, *, recalled: bool
) -> list[SalientObject]:
    """Objects clear of the border of a ``width`` x ``height`` px image (partial views and the
    pyramids' border response) whose box, when a box was ``recalled``, is like it (Phi of
    eq. 10 >= ``mp.min_box_similarity``)."""
    m = mp.border_margin_px
    out = []
    for o in objects:
        x, y, bw, bh = o.box_px
        if x < m or y < m or x + bw > width - m or y + bh > height - m:
            continue
        if recalled and o.box_similarity < mp.min_box_similarity:
            continue
        out.append(o)
    return out


def plausible(ctx: MissionContext, objects: list[SalientObject], entry) -> list[SalientObject]:
    """:func:`plausible_objects` for the mission's camera, ``entry`` the recalled appearance."""
    cam = ctx.camera
    return plausible_objects(
        objects, ctx.params.mission, cam.width, cam.height, recalled=entry is not None
    )


def objects_in_view(
    ctx: MissionContext,
    image: np.ndarray,
    altitude_m: float,
    debug: PerceptionDebug,
    *,
    unrefined: bool = False,
    top: int | None = None,
) -> list[SalientObject]:
    """The plausible objects of interest (eq. 9-11), the appearance recalled for ``altitude_m``.

    ``unrefined`` appends the plausible objects of the single threshold too: re-acquiring
    a candidate takes either (the refinement can pick a piece of a halo beside a large
    object, a few metres off it). ``top`` keeps only the leading objects of each list.
    """
    maps = saliency(ctx, image, altitude_m, debug)
    entry = ctx.perception.memory.recall(altitude_m)
    recalled = recalled_box(entry, altitude_m)
    objects = find_objects(maps, recalled_box_px=recalled, params=ctx.params.objects)
    debug.objects = objects
    out = plausible(ctx, objects, entry)[:top]
    if unrefined and ctx.params.objects.refine_fractions:
        single = dataclasses.replace(ctx.params.objects, refine_fractions=())
        out += plausible(ctx, find_objects(maps, recalled_box_px=recalled, params=single), entry)[
            :top
        ]
    return out


def best_near(
    ctx: MissionContext, state: VehicleState, objects, anchor: np.ndarray, altitude_m: float
) -> tuple[SalientObject, np.ndarray] | None:
    """The highest-valued of ``objects`` seen within ``acquire_radius_m`` of ``anchor`` (2,),
    with its ground point, or None."""
    best = None
    for obj in objects:
        ground = motion.ground_point(ctx, state, obj.centroid_px, altitude_m)
        if float(np.hypot(*(ground - anchor))) < ctx.params.mission.acquire_radius_m and (
            best is None or obj.value > best[0].value
        ):
            best = (obj, ground)
    return best


def object_near(
    ctx: MissionContext,
    state: VehicleState,
    anchor: np.ndarray,
    altitude_m: float,
    debug: PerceptionDebug,
) -> tuple[SalientObject, np.ndarray] | None:
    """The best object near ``anchor`` in this frame's saliency thresholded in its own window.

    The window is ``acquire_window_m`` around ``anchor`` in ``debug.maps``; the object
    within ``acquire_radius_m`` of it, or None (docs/decisions/0028-acquire-window-m.md).
    The objects' threshold is a fraction of the frame's peak saliency: a bright patch of
    glint elsewhere in view can set it above a hull right below. Only where the nadir is
    clear of the glint (in it, the sea around any point holds some object), and only
    objects plausible and worth ``min_object_value``.
    """
    mp = ctx.params.mission
    maps = debug.maps
    if mp.acquire_window_m <= 0 or maps is None or ctx.nadir_in_glint():
        return None
    height = max(0.5, float(state.position_enu_m[2]))
    uv = ctx.camera.ground_to_pixel(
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
    entry = ctx.perception.memory.recall(altitude_m)
    objects = find_objects(
        dataclasses.replace(maps, saliency=local),
        recalled_box_px=recalled_box(entry, altitude_m),
        params=ctx.params.objects,
    )
    leading = plausible(ctx, objects, entry)[: mp.max_objects_per_site]
    worth = [o for o in leading if o.value >= mp.min_object_value]
    return best_near(ctx, state, worth, anchor, altitude_m)


def whole_in_view(ctx: MissionContext, box_px: tuple[int, int, int, int]) -> bool:
    """Whether the box ``(x, y, w, h)`` px lies inside the image, off its border: the
    object is whole in view (a box touching the border may be cut by it)."""
    x, y, bw, bh = box_px
    cam = ctx.camera
    return x > 0 and y > 0 and x + bw < cam.width and y + bh < cam.height


def part_similarity(
    ctx: MissionContext, box_px: tuple[int, int, int, int], recalled_px: tuple[int, int, int, int]
) -> float:
    """Phi of eq. (10) between ``box_px`` and the recalled box, both ``(x, y, w, h)`` px,
    for a box the image border may cut: along a side the border cuts, the box may be shorter
    than the recalled one (a part of it) and counts against it only when longer."""
    x, y, bw, bh = box_px
    _, _, rw, rh = recalled_px
    cam = ctx.camera
    cut_x = x <= 0 or x + bw >= cam.width
    cut_y = y <= 0 or y + bh >= cam.height
    fx = min(1.0, rw / bw) if cut_x else min(bw, rw) / max(bw, rw)
    fy = min(1.0, rh / bh) if cut_y else min(bh, rh) / max(bh, rh)
    return float(fx * fy)


def look_for_objects(
    ctx: MissionContext,
    t: float,
    state: VehicleState,
    image: np.ndarray,
    debug: PerceptionDebug,
    *,
    source: str,
) -> None:
    """Rank the objects in view (eq. 9-11) and add them, geo-located, to the candidate book.

    What each object added to the book is in ``ctx.site.last_views``.
    """
    mp = ctx.params.mission
    book = ctx.book
    found = objects_in_view(ctx, image, ctx.altitude(state), debug)
    height = float(state.position_enu_m[2])
    uav = np.asarray(state.position_enu_m[:2], dtype=np.float64)
    ctx.site.last_objects = [
        (motion.ground_point(ctx, state, o.centroid_px, height), o) for o in found
    ]
    ctx.site.last_views = []
    altitude = ctx.altitude(state)
    recalled = recalled_box(ctx.perception.memory.recall(altitude), altitude)
    book.new_frame()
    for enu, obj in ctx.site.last_objects[: mp.max_objects_per_site]:
        if obj.value < mp.min_object_value:
            continue
        # a view cut by the border is clear only when what is left of it is helipad-sized
        # (a hull between two vantage points is cut by the border of both)
        whole = whole_in_view(ctx, obj.box_px)
        clear = (
            whole or obj.box_similarity >= mp.border_min_box_similarity
        ) and ctx.glint_tilt_deg(state, enu) >= ctx.glint.radius_deg
        track = book.observe(
            t, enu, obj.value, uav, source, surround_ratio=obj.surround_ratio, clear=clear
        )
        if track is None:
            continue
        part = (
            not whole
            and recalled is not None
            and part_similarity(ctx, obj.box_px, recalled) >= PART_MIN_SIMILARITY
        )
        ctx.site.last_views.append((track.track_id, float(obj.value), whole, part))
        if track.observations == book.min_observations:
            ctx.event(
                t,
                EventKind.OBJECT,
                source=source,
                enu_m=[round(float(v), 2) for v in track.enu_m],
                value=round(float(track.value), 4),
            )
        if (
            clear
            and track.clear_observations == book.min_observations
            and not book.confirmed(track)
        ):
            sighting(ctx, t, track.enu_m)
    book.mark_in_view(lambda enu_m: motion.well_in_view(ctx, state, enu_m), t)
    book.expire(t)


def sighting(ctx: MissionContext, t: float, enu_m: np.ndarray) -> None:
    """Tell the search of an object seen clear often enough, not yet confirmed (eq. 4).

    A pass too short for the baseline is still positive information (see
    docs/decisions/0008-sighting-sigma.md), unless such sightings have been common
    (docs/decisions/0009-sighting-rate.md).
    """
    ctx.log.sightings += 1
    if ctx.log.sightings <= ctx.allowance() and ctx.search.sighting(enu_m):
        ctx.event(t, EventKind.SIGHTING, enu_m=[round(float(v), 2) for v in enu_m])


def overfly(ctx: MissionContext, state: VehicleState) -> None:
    """Tell the search about a cell whose centre the UAV is passing over at a_h, once a pass.

    Not when the sun's glint covers the nadir (the UAV hovers beside vantage points
    then): the cell's centre was not seen clear. See docs/decisions/0033-overfly-radius-m.md.
    """
    radius = ctx.params.mission.overfly_radius_m
    if radius <= 0 or abs(ctx.altitude(state) - ctx.params.mission.a_h) > 3.0:
        return
    if ctx.nadir_in_glint():
        return
    x, y = float(state.position_enu_m[0]), float(state.position_enu_m[1])
    cell = ctx.grid.enu_to_cell(x, y)
    if cell is None or cell == ctx.site.overflown_cell:
        return
    cx, cy = ctx.grid.cell_to_enu(*cell)
    if math.hypot(x - float(cx), y - float(cy)) <= radius:
        ctx.search.overfly((x, y))
        ctx.site.overflown_cell = cell


def seen_lately(ctx: MissionContext, enu_m, since_s: float, at_s: float) -> bool:
    """Whether an object was observed within ``acquire_radius_m`` of ``enu_m`` after ``since_s``
    (a track of the book, where it is at ``at_s`` if it moves, or a plausible object of the
    last frame)."""
    radius = ctx.params.mission.acquire_radius_m
    p = np.asarray(enu_m, dtype=np.float64)
    return any(
        tr.last_s >= since_s and float(np.hypot(*(tr.position_at(at_s) - p))) < radius
        for tr in ctx.book.tracks
    ) or any(float(np.hypot(*(enu - p))) < radius for enu, _ in ctx.site.last_objects)


def still_there(ctx: MissionContext, t: float, state: VehicleState, c: Candidate) -> bool:
    """Look before flying: a candidate now well inside the view must have shown up lately.

    Returns False (and forgets the candidate for ``soft_reject_memory_s``) when no
    frame has observed it for ``gone_after_s`` and no plausible object of the last
    frame lies within ``acquire_radius_m`` of it; candidates out of view are kept.
    A single frame is not enough: the object extraction misses a real hull in some. See
    docs/decisions/0026-gone-after-s.md.
    """
    mp = ctx.params.mission
    now = c.at(t)  # a moving candidate, where it has gone
    if not motion.well_in_view(ctx, state, now):
        return True
    # the candidate's own track is in the book: its last sighting counts
    if seen_lately(ctx, now, t - mp.gone_after_s, t):
        return True
    ctx.book.reject(t, now, memory_s=mp.soft_reject_memory_s)
    ctx.event(t, EventKind.GONE, enu_m=[round(float(v), 2) for v in now])
    return False
