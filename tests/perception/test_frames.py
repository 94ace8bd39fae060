"""A blank, over-exposed or torn frame is refused; rendered frames are not, nor a real edge
across the view."""

import numpy as np
import pytest

from saliency_landing.perception.frames import frame_defect, torn_row
from saliency_landing.sim.faults import FrameFault, corrupt_frame

from . import scenes


@pytest.fixture(scope="module")
def sea_frame():
    rng = np.random.default_rng(3)
    img = scenes.sea(rng, glints=150, whitecaps=20)
    scenes.draw_hull(img, (320, 240), 58.0, 39.0, 0.4)
    return img


def test_a_scene_is_used(sea_frame):
    assert frame_defect(sea_frame) is None
    assert frame_defect(sea_frame[:, :, 0]) is None  # grey too


@pytest.mark.parametrize(("kind", "defect"), [("black", "blank"), ("saturated", "saturated")])
def test_the_simulators_blank_and_overexposed_frames_are_refused(sea_frame, kind, defect):
    assert frame_defect(corrupt_frame(sea_frame, FrameFault(kind))) == defect


@pytest.mark.parametrize(("row", "shift"), [(200, 40), (37, 300), (450, 90)])
def test_a_torn_frame_is_refused_and_its_tear_found(sea_frame, row, shift):
    torn = corrupt_frame(sea_frame, FrameFault("torn", tear_row=row, tear_shift_px=shift))
    assert torn_row(torn) == row
    assert frame_defect(torn) == "torn"
    assert frame_defect(torn[:, :, 1]) == "torn"


def test_a_real_edge_across_the_view_is_not_a_tear(sea_frame):
    img = sea_frame.copy()
    img[260:] = np.clip(img[260:].astype(int) + 120, 0, 255).astype(np.uint8)  # a deck's rim
    assert torn_row(img) is None and frame_defect(img) is None


def test_a_frame_half_saturated_is_still_used(sea_frame):
    img = sea_frame.copy()
    img[:, : img.shape[1] // 2] = 255  # the sun's bloom over half the view
    assert frame_defect(img) is None
    img[:, : int(img.shape[1] * 0.7)] = 255
    assert frame_defect(img) == "saturated"


@pytest.mark.parametrize("size", [(479, 641), (480, 636), (7, 640)])
def test_frames_of_any_size_are_judged(sea_frame, size):
    h, w = size
    img = np.ascontiguousarray(sea_frame[:h, :w])
    assert frame_defect(img) is None
    assert frame_defect(corrupt_frame(img, FrameFault("black"))) == "blank"
    if h > 100:
        assert frame_defect(corrupt_frame(img, FrameFault("saturated"))) == "saturated"
        torn = corrupt_frame(img, FrameFault("torn", tear_row=200, tear_shift_px=60))
        assert torn_row(torn) == 200 and frame_defect(torn) == "torn"


@pytest.mark.parametrize("size", [(480, 640), (479, 641)])
def test_the_checks_read_every_8th_pixel_from_the_corner(size):
    rng = np.random.default_rng(8)
    textured = rng.integers(0, 256, (*size, 3), dtype=np.uint8)
    flat_grid = textured.copy()
    flat_grid[::8, ::8] = 90  # the subsample is uniform: blank, whatever lies between
    assert frame_defect(flat_grid) == "blank"
    only_grid = np.full_like(textured, 90)
    only_grid[::8, ::8] = textured[::8, ::8]  # texture on the subsample alone
    assert frame_defect(only_grid) is None


@pytest.fixture(scope="module")
def smooth_frame():
    """An evenly lit, smooth view (a gentle ramp) with a hull: most of each row is flat."""
    img = np.repeat(np.linspace(60, 120, 640, dtype=np.uint8)[None, :, None], 480, 0)
    img = np.ascontiguousarray(img.repeat(3, 2))
    scenes.draw_hull(img, (320, 240), 120.0, 60.0, 0.3)
    return img


@pytest.mark.parametrize(("row", "shift"), [(100, 80), (150, 33), (420, 200)])
def test_a_tear_whose_step_is_not_the_frames_largest_is_found(sea_frame, row, shift):
    img = sea_frame.copy()
    img[300:] = np.clip(img[300:].astype(int) + 60, 0, 255).astype(np.uint8)  # a deck's rim
    torn = corrupt_frame(img, FrameFault("torn", tear_row=row, tear_shift_px=shift))
    sub = torn[:, ::4, 1].astype(int)
    steps = np.abs(np.diff(sub, axis=0)).mean(axis=1)
    assert steps[row - 1] < steps[299]  # the rim's step is the largest
    assert torn_row(img) is None
    assert torn_row(torn) == row and frame_defect(torn) == "torn"


@pytest.mark.parametrize(("row", "shift"), [(240, 12), (230, 30), (255, 20)])
def test_a_tear_through_a_smooth_view_is_found(smooth_frame, row, shift):
    torn = corrupt_frame(smooth_frame, FrameFault("torn", tear_row=row, tear_shift_px=shift))
    assert np.median(np.abs(torn[row].astype(int) - torn[row - 1])) < 4  # few columns change
    assert torn_row(torn) == row and frame_defect(torn) == "torn"


@pytest.mark.parametrize("view", ["smooth", "sea"])
def test_edges_across_part_of_the_view_are_not_tears(smooth_frame, sea_frame, view):
    base = smooth_frame if view == "smooth" else sea_frame
    assert frame_defect(base) is None
    deck = base.copy()
    deck[200:300, 250:400] = 230  # a bright deck seen from above: its near edge is one spike
    bars = base.copy()
    bars[200:, 100:300], bars[200:, 400:600] = 20, 230  # two bars starting on one row
    shade = base.copy()
    shade[240:] //= 2  # a shadow over the lower half
    for img in (deck, bars, shade):
        assert torn_row(img) is None and frame_defect(img) is None
