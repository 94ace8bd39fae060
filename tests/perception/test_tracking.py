import math

import numpy as np
import pytest

from saliency_landing.config import TrackerParams
from saliency_landing.perception import SaliencyMaps, SaliencyModel, SaliencyTracker
from saliency_landing.perception.tracking import suppress_background

from . import scenes


def gaussian_maps(cx_map: float, cy_map: float, sigma: float = 3.0, floor: float = 0.2):
    yy, xx = np.mgrid[0:120, 0:160].astype(np.float32)
    s = floor + (1 - floor) * np.exp(-((xx - cx_map) ** 2 + (yy - cy_map) ** 2) / (2 * sigma**2))
    s = s.astype(np.float32)
    return SaliencyMaps(s, {"I": s}, 4, (480, 640))


def test_camshift_follows_a_moving_blob_on_a_saliency_floor():
    tracker = SaliencyTracker()
    tracker.init((4 * 40 - 2, 4 * 50 - 2, 40, 40))
    for k in range(25):
        cx, cy = 50 + 1.5 * k, 60 + 0.8 * k  # map pixels per frame
        result = tracker.update(gaussian_maps(cx, cy))
        assert not result.lost and result.reason == "tracking"
        assert math.hypot(result.center_px[0] - 4 * cx, result.center_px[1] - 4 * cy) < 4
    # The floor is suppressed, so the window stays the blob's size, not the map's.
    _x, _y, w, h = result.box_px
    assert w < 80 and h < 80


def test_the_suppressed_map_removes_the_floor():
    s = gaussian_maps(30, 30).saliency
    assert suppress_background(s, TrackerParams())[0, 0] == 0.0
    thr = suppress_background(s, TrackerParams(suppression="threshold", suppression_tau=0.5))
    assert thr[0, 0] == 0.0 and thr[30, 30] == pytest.approx(1.0)


def test_a_hull_crossing_the_sea_is_tracked():
    model = SaliencyModel()
    tracker = SaliencyTracker()
    tracker.init((160 - 35, 200 - 20, 70, 40))
    for k in range(12):
        rng = np.random.default_rng(k)
        img = scenes.sea(rng)
        cx, cy = 160 + 20 * k, 200 + 6 * k
        scenes.draw_hull(img, (cx, cy), 60, 30, 0.3)
        img = scenes.degrade(img, rng, noise_std=3, blur_sigma=0.6)
        result = tracker.update(model.compute(img))
        assert not result.lost
        # The track stays on the 60 px hull.
        assert math.hypot(result.center_px[0] - cx, result.center_px[1] - cy) < 25


def test_the_helipad_asv_is_not_confused_with_a_decoy_beside_it():
    # At 30 m: the 3 m x 2 m ASV with its pad, and an identical hull 7 m away.
    model = SaliencyModel()
    tracker = SaliencyTracker()
    tracker.init((160 - 29, 200 - 20, 58, 39))
    for k in range(12):
        rng = np.random.default_rng(50 + k)
        img = scenes.sea(rng, glints=100, whitecaps=12)
        cx, cy = 160 + 15 * k, 200 + 6 * k
        scenes.draw_hull(img, (cx, cy), 58, 39, 0.3)
        scenes.draw_helipad(img, (cx, cy), 19.4, 0.3)
        scenes.draw_hull(img, (cx + 110, cy - 90), 58, 39, 1.0)
        img = scenes.degrade(img, rng, noise_std=4, blur_sigma=0.7)
        result = tracker.update(model.compute(img))
        assert not result.lost
        # On the helipad's hull (58 px long), and sized like one hull, not the pair.
        assert math.hypot(result.center_px[0] - cx, result.center_px[1] - cy) < 25
        assert result.box_px[2] < 170 and result.box_px[3] < 140


def test_an_empty_map_is_a_loss_and_the_tracker_needs_init_again():
    tracker = SaliencyTracker()
    assert tracker.update(gaussian_maps(20, 20)).reason == "not initialised"
    tracker.init((70, 70, 20, 20))
    flat = np.zeros((120, 160), np.float32)
    result = tracker.update(SaliencyMaps(flat, {"I": flat}, 4, (480, 640)))
    assert result.lost and result.reason == "empty saliency map" and tracker.lost
    assert result.box_px == (70, 70, 20, 20)  # the last good box
    assert tracker.update(gaussian_maps(20, 20)).lost
    tracker.init((4 * 20 - 10, 4 * 20 - 10, 20, 20))
    assert not tracker.update(gaussian_maps(20, 20)).lost


def test_a_target_that_leaves_the_view_is_lost():
    tracker = SaliencyTracker()
    tracker.init((4 * 40 - 10, 4 * 40 - 10, 20, 20))
    assert not tracker.update(gaussian_maps(40, 40)).lost
    # The target is gone; the most salient thing is now far away.
    result = tracker.update(gaussian_maps(140, 100, sigma=2.0))
    assert result.lost
    assert result.reason in (
        "no mass in the window",
        "window peak below min_peak_fraction of the frame's peak",
    )


def test_init_rejects_a_bad_box():
    with pytest.raises(
        ValueError, match=r"box_px must have positive width and height, got \(1, 2, 0, 3\)"
    ):
        SaliencyTracker().init((1, 2, 0, 3))
