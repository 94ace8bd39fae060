"""A hover's best object cut by the image border gets a look: a hop that brings it whole
into view, so a hull on the boundary of two cells is confirmed and inspected."""

import math

import numpy as np
import pytest
from mission_helpers import BLACK, context, events, hover_state

from saliency_landing.interfaces.ports import EventKind
from saliency_landing.mission import looking, sites
from saliency_landing.mission.phases import PerceptionDebug, Phase
from saliency_landing.mission.states.local_search import LocalSearch
from saliency_landing.perception.appearance import AppearanceEntry
from saliency_landing.perception.objects import SalientObject, box_similarity

RECALLED = (292, 212, 57, 57)  #: the hull's box learned at a_h (px)
HALF_M = (1.6, 1.2)  #: the hull's half length and half beam (m), along east and north
HOVER = np.array([75.0, 0.0])  #: a cell centre (25 m cells)


def _hull_box(ctx, st, hull_enu):
    """The box (x, y, w, h) px of the hull at ``hull_enu`` seen from ``st``, clipped to the
    image (its part in view), or None out of view."""
    hx, hy = HALF_M
    corners = np.array(hull_enu) + np.array([(-hx, -hy), (-hx, hy), (hx, -hy), (hx, hy)])
    uv = ctx.camera.ground_to_pixel(
        corners,
        altitude_m=float(st.position_enu_m[2]),
        position_enu=st.position_enu_m[:2],
        yaw_rad=float(st.yaw_rad),
    )
    x0, y0 = max(0, math.floor(uv[:, 0].min())), max(0, math.floor(uv[:, 1].min()))
    x1 = min(ctx.camera.width, math.ceil(uv[:, 0].max()))
    y1 = min(ctx.camera.height, math.ceil(uv[:, 1].max()))
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    return (x0, y0, x1 - x0, y1 - y0)


def _fly(ctx, monkeypatch, hull_enu, ticks=120, extra=()):
    """Hold at HOVER's local search, the camera seeing the hull at ``hull_enu`` (and the
    objects ``extra``, each a fixed box in the image and its ground point), the UAV flying at
    5 m/s to each commanded position; returns the positions flown."""
    entry = AppearanceEntry(np.ones(3), RECALLED, 30.0)
    monkeypatch.setattr(ctx.perception.memory, "recall", lambda altitude_m: entry)
    now = {}

    def in_view(ctx, image, altitude_m, debug):
        out = []
        box = _hull_box(ctx, now["state"], hull_enu)
        if box is not None:
            x, y, w, h = box
            phi = box_similarity(box, RECALLED)
            out.append(SalientObject(box, (x + w / 2, y + h / 2), w * h, 0.8, phi, 0.8, 0.4))
        for box, value in extra:
            x, y, w, h = box
            phi = box_similarity(box, RECALLED)
            out.append(SalientObject(box, (x + w / 2, y + h / 2), w * h, 0.8, phi, value, 0.4))
        return sorted(out, key=lambda o: -o.value)

    monkeypatch.setattr(looking, "objects_in_view", in_view)
    ctx.yaw_rad = ctx.search_yaw
    ctx.book.min_baseline_m = ctx.params.mission.confirm_baseline_m
    sites.arrive_at_site(ctx, 100.0, HOVER.copy(), "test")
    uav, path = HOVER.copy(), []
    for k in range(ticks):
        if ctx.phase is not Phase.LOCAL_SEARCH:
            break
        now["state"] = hover_state(uav, ctx.yaw_rad)
        cmd = LocalSearch().step(ctx, 101.0 + 0.2 * k, now["state"], BLACK, PerceptionDebug())
        step = cmd.position_enu_m[:2] - uav
        uav = uav + step * min(1.0, 1.0 / max(float(np.hypot(*step)), 1e-9))
        path.append(uav.copy())
    return path


def _on_the_edge(ctx) -> np.ndarray:
    """A hull 0.6 m inside the hover's footprint along its short side (the image's height):
    its far end is cut by the border, and from the next cell's hover its near end."""
    w, h = ctx.camera.footprint_m(ctx.params.mission.a_h)
    assert h < w and ctx.grid.cell_m == 25.0 and h < ctx.grid.cell_m
    up = np.array([math.cos(ctx.search_yaw), math.sin(ctx.search_yaw)])  # the image top
    return HOVER + (h / 2 - 0.6) * up


def test_a_hull_cut_by_the_border_at_a_hover_is_looked_at_then_inspected(monkeypatch):
    ctx = context()  # the nadir clear of the glint
    hull = _on_the_edge(ctx)
    st = hover_state(HOVER, ctx.search_yaw)
    assert not looking.whole_in_view(ctx, _hull_box(ctx, st, hull))  # cut at the hover
    neighbour = hover_state(HOVER + 2 * (hull - HOVER) / np.hypot(*(hull - HOVER)) * 12.5)
    next_box = _hull_box(ctx, neighbour, hull)  # the next cell's hover: cut too
    assert next_box is not None and not looking.whole_in_view(ctx, next_box)
    path = _fly(ctx, monkeypatch, hull)
    (look,) = events(ctx, EventKind.CONFIRM_HOP)
    assert look["cut_by_border"] and ctx.log.border_looks == 1
    assert np.hypot(*(np.array(look["to_enu_m"]) - hull)) < 1.0  # over the hull
    assert any(np.hypot(*(p - hull)) < 2.5 for p in path)
    assert ctx.phase is Phase.CLOSE_IN  # seen whole on the way: confirmed, inspected
    assert np.hypot(*(ctx.inspection.current.enu_m - hull)) < 1.0


def test_without_the_look_the_cut_hull_is_never_confirmed(monkeypatch):
    ctx = context(border_look=False)
    hull = _on_the_edge(ctx)
    _fly(ctx, monkeypatch, hull)
    assert not events(ctx, EventKind.CONFIRM_HOP)
    assert ctx.phase is Phase.GLOBAL_SEARCH and ctx.inspection.current is None
    (track,) = ctx.book.tracks
    assert track.clear_observations == 0 and not ctx.book.queue(110.0)


@pytest.mark.parametrize("patch_px", [(30, 0, 132, 86), (22, 0, 108, 58)])
def test_no_look_at_a_cut_patch_unlike_the_helipad_nor_at_a_whole_object(monkeypatch, patch_px):
    ctx = context()
    hull = HOVER + np.array((3.0, 2.0))  # whole in view near the nadir
    # worth more, along the image top: a patch wider than the helipad (the sun's glint)
    assert looking.part_similarity(ctx, patch_px, RECALLED) < looking.PART_MIN_SIMILARITY
    _fly(ctx, monkeypatch, hull, extra=[(patch_px, 0.9)])
    assert not [e for e in events(ctx, EventKind.CONFIRM_HOP) if e.get("cut_by_border")]
    assert ctx.log.border_looks == 0


def test_no_look_when_off_in_the_glint_or_over_the_allowance(monkeypatch):
    for name, ctx in (
        ("glint", context(26.0)),  # the glint covers the nadir
        ("allowance", context()),
    ):
        if name == "allowance":
            ctx.log.border_looks = 3  # > 2 + 0.25 x 1 vantage point
        _fly(ctx, monkeypatch, _on_the_edge(ctx))
        assert ctx.log.border_looks == (3 if name == "allowance" else 0), name
        assert not events(ctx, EventKind.CONFIRM_HOP), name


def test_part_similarity_lets_a_cut_side_be_shorter_than_the_recalled_box():
    ctx = context()
    rec = (0, 0, 57, 57)
    # cut at the top: the height is what is left; only the width compares
    assert looking.part_similarity(ctx, (230, 0, 44, 38), rec) == pytest.approx(44 / 57)
    # a cut side longer than the whole box is no part of it
    assert looking.part_similarity(ctx, (30, 0, 132, 86), rec) == pytest.approx(57 / 132 * 57 / 86)
    # cut at the right and the bottom: both sides may be short
    assert looking.part_similarity(ctx, (620, 460, 20, 20), rec) == 1.0
    # off the border: Phi of eq. (10)
    whole = (300, 200, 40, 70)
    assert looking.part_similarity(ctx, whole, rec) == pytest.approx(box_similarity(whole, rec))
