"""The box recalled for an altitude the takeoff's learning never reached: eq. (10)'s Phi must
compare objects with the pad's size at the altitude flown, not at the last one learned."""

import numpy as np
from mission_helpers import BLACK, context

from saliency_landing.mission import looking
from saliency_landing.mission.phases import PerceptionDebug
from saliency_landing.perception.appearance import AppearanceEntry
from saliency_landing.perception.saliency import SaliencyMaps

HULL = (300, 220, 40, 40)  # the pad's box at 30 m (px)
CLUTTER = (100, 60, 60, 60)  # a sea patch the size of the pad at 20 m (px)
#: the last entry learned: the tracker was lost at 20 m, where the pad is 60 px wide
AT_20 = AppearanceEntry(np.ones(3), (290, 210, 60, 60), 20.0)


def _maps() -> SaliencyMaps:
    """A 160 x 120 saliency map (4 image pixels a map pixel): faint sea, the hull and the
    clutter patch equally salient (0.5)."""
    s = 0.02 + 0.01 * np.random.default_rng(5).random((120, 160))
    for x, y, w, h in (HULL, CLUTTER):
        s[y // 4 : (y + h) // 4, x // 4 : (x + w) // 4] = 0.5
    return SaliencyMaps(s.astype(np.float32), {}, 4, (480, 640))


def test_a_box_learned_far_below_is_scaled_to_the_altitude_flown():
    # f L / a: 60 px at 20 m is 40 px at 30 m, about the same centre
    assert looking.recalled_box(AT_20, 30.0) == (300, 220, 40, 40)
    assert looking.recalled_box(AT_20, 10.0) == (260, 180, 120, 120)
    # learned within RESIZE_GAP of the altitude: the box as learned
    near = AppearanceEntry(np.ones(3), (290, 210, 57, 57), 29.8)
    assert looking.recalled_box(near, 30.0) == (290, 210, 57, 57)
    assert looking.recalled_box(None, 30.0) is None


def test_the_hull_outranks_clutter_the_size_of_the_stale_box(monkeypatch):
    ctx = context()
    monkeypatch.setattr(ctx.perception.memory, "recall", lambda altitude_m: AT_20)
    monkeypatch.setattr(looking, "saliency", lambda ctx, image, altitude_m, debug: _maps())
    found = looking.objects_in_view(ctx, BLACK, 30.0, PerceptionDebug())
    best, second = found[:2]
    # boxes come from the map (4 px a pixel): offset by up to 2 px, of the same sizes
    assert best.box_px[2:] == HULL[2:] and best.box_similarity == 1.0
    assert np.hypot(best.centroid_px[0] - 320, best.centroid_px[1] - 240) < 4.0
    assert second.box_px[2:] == CLUTTER[2:] and second.box_similarity == (40 / 60) ** 2
    assert best.value > second.value
