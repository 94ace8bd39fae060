import math

import cv2
import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import SaliencyParams
from saliency_landing.perception import SaliencyMaps, SaliencyModel
from saliency_landing.perception.saliency import opponent_channels, scale_maps

from . import scenes


def peak_px(maps: SaliencyMaps) -> tuple[float, float]:
    v, u = np.unravel_index(int(np.argmax(maps.saliency)), maps.saliency.shape)
    return maps.to_image_px((u, v))


def inside(poly: np.ndarray, point, margin: float) -> bool:
    return cv2.pointPolygonTest(poly.astype(np.float32), point, True) >= -margin


@pytest.mark.parametrize("scaling", ["itti", "uniqueness"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_hull_on_a_textured_sea_is_the_peak(scaling, seed):
    rng = np.random.default_rng(seed)
    img = scenes.sea(rng)
    centre = (rng.uniform(120, 520), rng.uniform(100, 380))
    colour = [(245, 250, 250), (60, 60, 60), (0, 110, 240)][seed]
    poly = scenes.draw_hull(img, centre, 70, 30, rng.uniform(0, math.pi), colour)
    img = scenes.degrade(img, rng, noise_std=3, blur_sigma=0.6)
    maps = SaliencyModel(SaliencyParams(scaling=scaling)).compute(img)
    assert inside(poly, peak_px(maps), margin=4)


def test_the_helipad_asv_at_30_m_is_the_peak_among_glint_and_whitecaps():
    cam = downward_camera()
    metres = cam.size_px(1.0, 30.0)  # ~19.4 px: the pad; the ASV is 3 m x 2 m
    model = SaliencyModel()
    for seed in range(4):
        rng = np.random.default_rng(10 + seed)
        img = scenes.sea(rng, glints=120, whitecaps=15)
        centre = (rng.uniform(100, 540), rng.uniform(80, 400))
        angle = rng.uniform(0, 2 * math.pi)
        poly = scenes.draw_hull(img, centre, 3 * metres, 2 * metres, angle)
        scenes.draw_helipad(img, centre, metres, angle)
        img = scenes.degrade(img, rng, noise_std=4, blur_sigma=0.8, motion_px=2)
        assert inside(poly, peak_px(model.compute(img)), margin=4)


@pytest.mark.parametrize("scaling", ["itti", "uniqueness"])
@pytest.mark.parametrize("value", [230, 20])
def test_bright_and_dark_squares_are_found_where_they_are(value, scaling):
    # On-off maps catch the bright square, off-on maps the dark one.
    img = scenes.flat(colour_bgr=(128, 128, 128))
    cv2.rectangle(img, (400, 100), (415, 115), (value,) * 3, -1)
    maps = SaliencyModel(SaliencyParams(scaling=scaling)).compute(img)
    x, y = peak_px(maps)
    assert abs(x - 407.5) <= maps.scale and abs(y - 107.5) <= maps.scale
    assert maps.saliency.max() == pytest.approx(1.0)


def test_a_flat_image_has_no_saliency():
    maps = SaliencyModel().compute(scenes.flat())
    assert not np.any(maps.saliency)
    assert all(not np.any(m) for m in maps.conspicuity.values())


def test_maps_have_the_common_scale_and_the_documented_layout():
    img = scenes.flat((480, 640))
    maps = SaliencyModel().compute(img)
    assert maps.saliency.shape == (120, 160) and maps.saliency.dtype == np.float32
    assert (maps.scale, maps.image_shape) == (4, (480, 640))
    assert tuple(maps.conspicuity) == ("I", "RG", "BY")
    m6 = SaliencyModel(SaliencyParams(weight_maps="on-off")).compute(img)
    assert tuple(m6.conspicuity) == ("I_on", "I_off", "RG_on", "RG_off", "BY_on", "BY_off")
    m2 = SaliencyModel(SaliencyParams(weight_maps="intensity-colour", common_scale=3))
    assert m2.map_names == ("I", "C")
    assert m2.compute(img).saliency.shape == (60, 80)


def test_eight_levels_give_five_centre_surround_pairs_and_nine_give_six():
    assert SaliencyModel().pairs == ((2, 5), (2, 6), (3, 6), (3, 7), (4, 7))
    assert len(SaliencyModel(SaliencyParams(levels=9)).pairs) == 6


def test_colour_channels_see_colour_that_intensity_does_not():
    # An isoluminant red square on grey: invisible to I, obvious to RG.
    img = scenes.flat(colour_bgr=(100, 100, 100))
    cv2.rectangle(img, (200, 200), (230, 230), (60, 60, 180), -1)  # I = (60+60+180)/3 = 100
    maps = SaliencyModel().compute(img)
    rg = maps.conspicuity["RG"]
    v, u = np.unravel_index(int(np.argmax(rg)), rg.shape)
    assert abs(u * 4 - 215) <= 8 and abs(v * 4 - 215) <= 8
    x, y = peak_px(maps)
    assert abs(x - 215) <= 8 and abs(y - 215) <= 8
    # Only uint8 rounding is left in I, and Itti's N(.) flattens its many equal peaks.
    assert float(maps.conspicuity["I"].max()) < 0.2


def test_fuse_reweights_without_recomputing():
    rng = np.random.default_rng(5)
    img = scenes.sea(rng)
    scenes.draw_hull(img, (300, 200), 60, 30, 0.3, (0, 110, 240))
    model = SaliencyModel()
    w = [0.2, 3.0, 1.5]
    direct = model.compute(img, w)
    refused = model.fuse(model.compute(img), w)
    np.testing.assert_array_equal(direct.saliency, refused.saliency)
    # S = sum w_k C_k / sum w_k, min-maxed to [0, 1].
    c = direct.conspicuity
    s = (0.2 * c["I"] + 3.0 * c["RG"] + 1.5 * c["BY"]) / 4.7
    np.testing.assert_allclose(direct.saliency, (s - s.min()) / (s.max() - s.min()), atol=1e-6)


def test_scale_maps_implements_the_three_operators():
    x = np.zeros((3, 40, 40), np.float32)
    one = np.zeros((40, 40), np.float32)
    one[10, 10] = 2.0
    two = one.copy()
    two[30, 30] = 2.0
    x[0], x[1] = one, two
    itti = scale_maps(x, "itti")
    assert itti[0].max() == pytest.approx(1.0)  # a single peak keeps its gain
    assert itti[1].max() == pytest.approx(0.0)  # two equal peaks: (1 - 1)^2
    assert not np.any(itti[2])  # a flat map stays zero
    uniq = scale_maps(x, "uniqueness")
    assert uniq[0].max() == pytest.approx(1.0) and uniq[1].max() == pytest.approx(1 / math.sqrt(2))
    mm = scale_maps(x, "minmax")
    assert mm[0].max() == pytest.approx(1.0) and mm[1].max() == pytest.approx(1.0)


def test_excitation_inhibition_subtracts_maps_weighted_below_one():
    shape = (30, 40)
    c = {k: np.zeros(shape, np.float32) for k in ("I", "RG", "BY")}
    c["I"][5, 5] = 1.0
    c["RG"][20, 30] = 1.0
    c["BY"][20, 30] = 0.5
    c["BY"][10, 20] = 0.8
    maps = SaliencyMaps(c["I"], c, 4, (120, 160))
    ei = SaliencyModel(SaliencyParams(fusion="excitation-inhibition"))
    out = ei.fuse(maps, [2.0, 0.25, 1.0]).saliency
    # (2 I + BY) / 3 - 4 RG / 3, clipped at 0 and min-maxed: RG's location is inhibited.
    assert out[5, 5] == pytest.approx(1.0)
    assert out[10, 20] == pytest.approx(0.4)
    assert out[20, 30] == 0.0
    averaged = SaliencyModel().fuse(maps, [2.0, 0.25, 1.0]).saliency
    assert averaged[20, 30] > 0


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (
            np.zeros((48, 64), np.uint8),
            "image must be an HxWx3 uint8 BGR array, got shape (48, 64)",
        ),
        (
            np.zeros((48, 64, 3), np.float32),
            "image must be an HxWx3 uint8 BGR array, got dtype float32",
        ),
        ([[1, 2, 3]], "image must be an HxWx3 uint8 BGR array, got shape None"),
    ],
)
def test_bad_images_are_rejected(image, message):
    with pytest.raises(ValueError) as info:
        SaliencyModel().compute(image)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        (
            [1.0, 2.0],
            "weights must have 3 elements, one per map ('I', 'RG', 'BY'), got [1.0, 2.0]",
        ),
        ([1.0, -2.0, 1.0], "weights must be finite and >= 0, got [1.0, -2.0, 1.0]"),
        ([1.0, float("nan"), 1.0], "weights must be finite and >= 0, got [1.0, nan, 1.0]"),
        ([0, 0, 0], "weights must not all be zero, got [0.0, 0.0, 0.0]"),
    ],
)
def test_bad_weights_are_rejected(weights, message):
    with pytest.raises(ValueError) as info:
        SaliencyModel().compute(scenes.flat((64, 64)), weights)
    assert str(info.value) == message


def test_fuse_refuses_maps_of_another_model():
    maps = SaliencyModel(SaliencyParams(weight_maps="intensity-colour")).compute(
        scenes.flat((64, 64))
    )
    with pytest.raises(ValueError, match=r"maps.conspicuity has maps \('I', 'C'\)"):
        SaliencyModel().fuse(maps, [1, 1, 1])


def test_opponent_channels_are_the_itti_formulas_in_float64():
    rng = np.random.default_rng(0)
    bgr = rng.integers(0, 256, (40, 50, 3)).astype(np.uint8)
    bgr[:5, :5] = 3  # dark pixels: colour is undefined there and set to 0
    out = opponent_channels(bgr)
    f = bgr.astype(np.float64) / 255
    b, g, r = f[..., 0], f[..., 1], f[..., 2]
    i = (r + g + b) / 3
    valid = i > i.max() / 10
    inv = np.where(valid, 1 / np.where(valid, i, 1), 0)
    r, g, b = r * inv, g * inv, b * inv
    red, green, blue = r - (g + b) / 2, g - (r + b) / 2, b - (r + g) / 2
    yellow = (r + g) / 2 - np.abs(r - g) / 2 - b
    np.testing.assert_allclose(out[..., 0], i, atol=1e-6)
    np.testing.assert_allclose(out[..., 1], red - green, atol=1e-5)
    np.testing.assert_allclose(out[..., 2], blue - yellow, atol=1e-5)
    assert not np.any(out[:5, :5, 1:])
