"""Re-finding a candidate before CamShift takes it (close-in's acquire step): a bright glint
elsewhere in view must not hide a hull right below, and a candidate that is not found again
is a soft rejection (retried, then a sighting for the search)."""

import numpy as np
import pytest
from mission_helpers import BLACK, context, events, inspecting, state

from saliency_landing.interfaces.ports import EventKind
from saliency_landing.mission import inspection, looking, motion
from saliency_landing.mission.phases import CloseInStep, PerceptionDebug, Phase
from saliency_landing.mission.states.close_in import CloseIn
from saliency_landing.perception.appearance import AppearanceEntry
from saliency_landing.perception.objects import find_objects
from saliency_landing.perception.saliency import SaliencyMaps

BOX = (300, 220, 40, 40)  # the hull's box in the image, as recalled from takeoff


def _glint_and_hull(hull: float = 0.4) -> SaliencyMaps:
    """A 160 x 120 saliency map (4 image pixels a map pixel): faint sea, a glint patch at
    1.0 in the bottom-right corner and a hull at ``hull`` in the box BOX."""
    s = 0.02 + 0.01 * np.random.default_rng(3).random((120, 160))
    s[100:118, 128:158] = 1.0
    x, y, w, h = BOX
    s[y // 4 : (y + h) // 4, x // 4 : (x + w) // 4] = hull
    return SaliencyMaps(s.astype(np.float32), {}, 4, (480, 640))


def _ready(ctx, monkeypatch):
    entry = AppearanceEntry(np.ones(3), BOX, 30.0)
    monkeypatch.setattr(ctx.perception.memory, "recall", lambda altitude_m: entry)
    uav = state(0.0, 0.0)
    hull = motion.ground_point(ctx, uav, (BOX[0] + BOX[2] / 2, BOX[1] + BOX[3] / 2), 30.0)
    return uav, hull


def test_a_hull_under_a_glint_brighter_than_it_is_found_in_its_own_window(monkeypatch):
    ctx = context()  # sea state 2: the nadir is clear
    uav, hull = _ready(ctx, monkeypatch)
    maps = _glint_and_hull()
    # the failure: the frame's threshold (half the glint's peak) lies above the hull
    objects = find_objects(maps, recalled_box_px=BOX, params=ctx.params.objects)
    assert objects and all(
        np.hypot(*(motion.ground_point(ctx, uav, o.centroid_px, 30.0) - hull)) > 4.0
        for o in objects
    )
    debug = PerceptionDebug(maps=maps)
    found = looking.object_near(ctx, uav, hull + np.array((1.0, -0.5)), 30.0, debug)
    assert found is not None
    obj, ground = found
    assert np.hypot(*(ground - hull)) < 0.5 and obj.box_similarity > 0.9
    # the window is the anchor's: the hull is 12 m away from this one
    assert looking.object_near(ctx, uav, hull + np.array((12.0, 0.0)), 30.0, debug) is None


@pytest.mark.parametrize(
    "radius_deg, mission, hull",
    [
        (26.0, {}, 0.4),  # the glint covers the nadir: the sea around any point has objects
        (18.0, {"acquire_window_m": 0.0}, 0.4),  # off
        (18.0, {}, 0.03),  # nothing there but sea: below min_object_value
    ],
)
def test_no_object_from_the_window_in_the_glint_when_off_or_on_bare_sea(
    monkeypatch, radius_deg, mission, hull
):
    ctx = context(radius_deg, **mission)
    uav, anchor = _ready(ctx, monkeypatch)
    debug = PerceptionDebug(maps=_glint_and_hull(hull))
    assert looking.object_near(ctx, uav, anchor, 30.0, debug) is None


def _not_found(ctx, t0: float) -> None:
    """Three close-in ticks in the acquire step from ``t0``, nothing found."""
    ctx.sub = CloseInStep.ACQUIRE
    for k in range(3):
        CloseIn().step(ctx, t0 + k, state(60.0, 40.0), BLACK, PerceptionDebug())


def test_a_candidate_not_found_again_is_retried_then_becomes_a_sighting(monkeypatch):
    monkeypatch.setattr(looking, "objects_in_view", lambda *a, **k: [])
    monkeypatch.setattr(looking, "object_near", lambda *a, **k: None)
    ctx = context(acquire_frames=3)
    first = inspecting(ctx)
    for attempt in range(2):
        _not_found(ctx, 201.0 + 10 * attempt)
        assert ctx.sub is CloseInStep.CLIMB and ctx.phase is Phase.CLOSE_IN
        if attempt == 0:
            assert not ctx.book.is_rejected(205.0, first.enu_m)  # once more
            inspection.next_after_rejection(ctx, 206.0, (0.0, 0.0, 30.0))  # after the climb
            assert ctx.inspection.current.retries == 1
    assert ctx.book.is_rejected(215.0, first.enu_m)
    assert ctx.search.sightings_applied == 1  # the search should come back
    kinds = [e["event"] for e in events(ctx, "lost_object", "retry", "rejected")]
    assert kinds == ["lost_object", "retry", "lost_object", "rejected"]
    rough = context(26.0, acquire_frames=3)  # in the glint: mostly a whitecap, let go
    first = inspecting(rough)
    _not_found(rough, 201.0)
    assert rough.sub is CloseInStep.CLIMB and rough.book.is_rejected(204.0, first.enu_m)
    assert rough.inspection.retry is None and rough.search.sightings_applied == 0
    assert [e["event"] for e in events(rough, EventKind.LOST_OBJECT, EventKind.RETRY)] == [
        "lost_object"
    ]
