import cv2
import numpy as np
import pytest

from saliency_landing.config import ObjectParams
from saliency_landing.perception import SaliencyMaps, SaliencyModel, box_similarity, find_objects

from . import scenes


def blob_maps(blobs, shape=(120, 160)) -> SaliencyMaps:
    """A saliency map (scale 4) holding flat rectangles ``(u, v, w, h, value)`` in map pixels."""
    s = np.zeros(shape, np.float32)
    for u, v, w, h, value in blobs:
        s[v : v + h, u : u + w] = value
    return SaliencyMaps(s, {"I": s}, 4, (shape[0] * 4, shape[1] * 4))


def test_box_similarity_is_eq_10():
    assert box_similarity((0, 0, 10, 20), (300, 7, 10, 20)) == 1.0
    assert box_similarity((0, 0, 10, 20), (0, 0, 20, 10)) == pytest.approx(0.25)
    assert box_similarity((5, 5, 30, 40), (0, 0, 15, 10)) == pytest.approx(0.5 * 0.25)
    with pytest.raises(
        ValueError, match=r"b must have positive width and height, got \(0, 0, 0, 4\)"
    ):
        box_similarity((0, 0, 1, 1), (0, 0, 0, 4))


def test_planted_objects_are_found_at_their_positions_with_their_own_mean_saliency():
    maps = blob_maps([(10, 20, 8, 6, 1.0), (100, 70, 12, 12, 0.6), (50, 100, 1, 1, 0.9)])
    objects = find_objects(maps)
    # The 1x1 blob covers 16 full-image px < min_area_px = 30 and is dropped.
    assert len(objects) == 2
    first, second = objects
    # Map pixel u spans full-image pixels 4u - 2 .. 4u + 1.
    assert first.box_px == (38, 78, 32, 24)
    assert first.centroid_px == pytest.approx((4 * 13.5, 4 * 22.5))
    assert first.area_px == 8 * 6 * 16
    assert first.mean_saliency == pytest.approx(1.0)
    assert second.box_px == (398, 278, 48, 48) and second.mean_saliency == pytest.approx(0.6)
    assert first.box_similarity == 0.0 and first.value == pytest.approx(0.7)


def test_the_recalled_box_reorders_the_ranking_eq_9():
    maps = blob_maps([(10, 20, 8, 6, 1.0), (100, 70, 12, 12, 0.8)])
    recalled = (0, 0, 48, 48)  # the size of the second, less salient object
    p = ObjectParams(alpha_s=0.3)
    first, second = find_objects(maps, recalled_box_px=recalled, params=p)
    assert first.box_px == (398, 278, 48, 48)
    assert first.box_similarity == 1.0
    assert first.value == pytest.approx(0.3 * 0.8 + 0.7 * 1.0)
    assert second.value == pytest.approx(0.3 * 1.0 + 0.7 * (32 / 48) * (24 / 48))
    # Without a recalled box, saliency alone ranks them.
    assert find_objects(maps, params=p)[0].mean_saliency == pytest.approx(1.0)


def test_fraction_and_otsu_thresholds_and_min_area():
    maps = blob_maps([(10, 20, 8, 6, 1.0), (100, 70, 12, 12, 0.4)])
    assert len(find_objects(maps)) == 1  # 0.4 < 0.5 max(S)
    assert len(find_objects(maps, params=ObjectParams(threshold="otsu"))) == 2
    assert len(find_objects(maps, params=ObjectParams(threshold_fraction=0.3))) == 2
    assert len(find_objects(maps, params=ObjectParams(min_area_px=8 * 6 * 16 + 1))) == 0


def test_a_flat_map_has_no_objects():
    assert find_objects(blob_maps([])) == []


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_asv_at_30_m_is_the_first_object_and_its_box_fits_it(seed):
    metre = 582.0 / 30.0
    rng = np.random.default_rng(seed)
    img = scenes.sea(rng, glints=100, whitecaps=12)
    centre = (rng.uniform(80, 560), rng.uniform(80, 400))
    poly = scenes.draw_hull(img, centre, 3 * metre, 2 * metre, rng.uniform(0, 6.3))
    scenes.draw_helipad(img, centre, metre, 0.3)
    img = scenes.degrade(img, rng, noise_std=4, blur_sigma=0.8, motion_px=2)
    first = find_objects(SaliencyModel().compute(img))[0]
    assert cv2.pointPolygonTest(poly.astype(np.float32), first.centroid_px, True) > -4
    x, y, w, h = first.box_px
    assert x <= centre[0] <= x + w and y <= centre[1] <= y + h
    assert w < 3 * 3 * metre and h < 3 * 3 * metre  # the ASV, not the sea around it


def test_find_objects_rejects_bad_inputs():
    with pytest.raises(ValueError, match="maps must be SaliencyMaps, got ndarray"):
        find_objects(np.zeros((10, 10)))
    with pytest.raises(
        ValueError, match=r"recalled_box_px must be \(x, y, w, h\) in pixels, got 3"
    ):
        find_objects(blob_maps([]), recalled_box_px=3)


def test_refinement_finds_the_hull_inside_its_halo_and_keeps_one_object_per_nest():
    # A 6x6 hull (value 1) inside a 30x30 halo (0.55): one threshold at 0.5 max(S) sees only
    # the halo, whose box is 5x the recalled hull's side.
    maps = blob_maps([(40, 40, 30, 30, 0.55), (52, 52, 6, 6, 1.0)])
    recalled = (0, 0, 24, 24)  # the hull's size in full-image pixels
    single = find_objects(maps, recalled_box_px=recalled, params=ObjectParams(refine_fractions=()))
    assert [o.box_px for o in single] == [(158, 158, 120, 120)]
    refined = find_objects(maps, recalled_box_px=recalled)
    assert [o.box_px for o in refined] == [(206, 206, 24, 24)]  # the halo is nested: dropped
    assert refined[0].box_similarity == 1.0 and refined[0].mean_saliency == pytest.approx(1.0)
    # Without a recalled box there is nothing to refine towards: one threshold.
    assert [o.box_px for o in find_objects(maps)] == [(158, 158, 120, 120)]


def test_the_surround_ratio_tells_an_island_from_a_streak_in_a_field():
    island = find_objects(blob_maps([(40, 40, 8, 8, 1.0)]))[0]
    assert island.surround_ratio == pytest.approx(0.0)
    # The same blob inside a field of 0.45 (below the threshold, so not part of the object).
    field = blob_maps([(20, 20, 60, 60, 0.45), (40, 40, 8, 8, 1.0)])
    inside = find_objects(field)[0]
    assert inside.box_px == island.box_px
    assert inside.surround_ratio == pytest.approx(0.45)


def test_refine_fractions_are_validated():
    with pytest.raises(ValueError, match="refine_fractions"):
        ObjectParams(refine_fractions=(0.6, 1.5))


def test_disjoint_objects_never_suppress_each_other_however_their_boxes_overlap():
    # An L-shaped patch (0.9) whose box covers a separate small blob (1.0) inside its corner.
    maps = blob_maps([(40, 40, 40, 6, 0.9), (40, 40, 6, 40, 0.9), (60, 60, 6, 6, 1.0)])
    recalled = (0, 0, 24, 24)
    single = find_objects(maps, recalled_box_px=recalled, params=ObjectParams(refine_fractions=()))
    refined = find_objects(maps, recalled_box_px=recalled)
    assert sorted(o.box_px for o in refined) == sorted(o.box_px for o in single)
    assert (238, 238, 24, 24) in [o.box_px for o in refined]
