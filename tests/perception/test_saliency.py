import math
from dataclasses import replace

import cv2
import numpy as np
import pytest

from saliency_landing.camera import downward_camera, nadir_rotation
from saliency_landing.config import SaliencyParams
from saliency_landing.perception import SaliencyMaps, SaliencyModel
from saliency_landing.perception.saliency import (
    opponent_channels,
    pyr_down,
    pyr_up,
    scale_maps,
)
from saliency_landing.sim.render import DownCameraRenderer
from saliency_landing.sim.scenario import scenario_from_dict
from saliency_landing.sim.world import World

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


def rendered_boat(
    sea_state: int,
    hull_rgb,
    boat_px,
    yaw_rad: float,
    t: float,
    seed: int,
    *,
    surface=None,
    heading_deg: float = 40.0,
    glint_gain: float = 1.0,
):
    """The simulator's frame from 30 m with the target ASV's deck centre at ``boat_px``, and
    the boat's silhouette ``(N, 2)`` px (hull of the projected deck outline and waterline).

    ``surface``: extra ``[surface]`` keys (sun); ``glint_gain = 0``: the glint out of view."""
    scenario = scenario_from_dict(
        {
            "name": "peak",
            "surface": {"sea_state": sea_state, **(surface or {})},
            "target": {"hull_color": list(hull_rgb), "heading_deg": heading_deg},
        }
    )
    world = World(scenario, np.random.default_rng(seed))
    renderer = DownCameraRenderer(world, glint_gain=glint_gain)
    cam = renderer.camera
    centre, R = world.helipad_pose(t)
    R_cam = nadir_rotation(yaw_rad)
    ray = np.linalg.solve(cam.K, [boat_px[0], boat_px[1], 1.0])
    offset = R_cam.T @ (ray * (30.0 - centre[2]))
    C = np.array([centre[0] - offset[0], centre[1] - offset[1], 30.0])
    deck = centre + world.target_outline() @ R[:, :2].T
    water = deck - R[:, 2] * scenario.target.deck_height_m
    px = cam.project((np.vstack([deck, water]) - C) @ R_cam.T).astype(np.float32)
    image, _ = renderer.render(t, C, yaw_rad, [0.0, 0.0, 0.0], np.random.default_rng(seed))
    return image, cv2.convexHull(px).reshape(-1, 2)


# Sea state, hull RGB, boat pixel, yaw, time, seed: a white hull with the sun's glint in
# view on a calm sea, and coloured hulls in sea states 1 and 2 (the default sun).
RENDERED = {
    "white-beside-glint": (0, (250, 250, 245), (380, 367), 4.87, 22.5, 5),
    "teal-sea-1": (1, (60, 160, 150), (499, 82), 5.16, 79.7, 30),
    "orange-sea-2": (2, (230, 120, 30), (257, 81), 5.21, 15.4, 53),
}


@pytest.mark.parametrize("name", sorted(RENDERED))
def test_the_peak_is_on_the_rendered_boat_at_30_m(name):
    image, poly = rendered_boat(*RENDERED[name])
    maps = SaliencyModel().compute(image)
    assert inside(poly, peak_px(maps), margin=maps.scale / 2)


def test_a_hull_beside_the_frame_edge_is_the_peak_not_the_edge():
    # A red hull 8 px below the top edge, the sun high and out of view: with a mirrored
    # border the sea between hull and edge has the hull twice in its surround (peak at y = 0).
    sun = {"sun_elevation_deg": 61.7, "sun_azimuth_deg": 13.5}
    image, poly = rendered_boat(
        1, (173, 84, 67), (298, 23), 1.54, 68.9, 64, surface=sun, heading_deg=34.9, glint_gain=0
    )
    maps = SaliencyModel().compute(image)
    assert inside(poly, peak_px(maps), margin=maps.scale / 2)


def test_a_linear_ramp_has_no_contrast_at_the_frame_edges():
    # I = 0.25 + 0.3 u / W + 0.15 v / H and constant chroma: c - s of an affine image is 0,
    # so every on-off and off-on map holds uint8 rounding only, at the edges as inside.
    u = np.linspace(0.0, 1.0, 640)[None, :]
    v = np.linspace(0.0, 1.0, 480)[:, None]
    grey = 255.0 * (0.25 + 0.3 * u + 0.15 * v)
    img = np.round(np.dstack([grey, grey, grey])).astype(np.uint8)
    x = pyr_down(cv2.pyrDown(cv2.pyrDown(img)).astype(np.float32) / 255.0)
    for _ in range(4):
        x = pyr_down(x)
    h, w = 60, 80  # level 3
    surround = pyr_up(pyr_up(pyr_up(pyr_up(x, (10, 8)), (20, 15)), (40, 30)), (w, h))
    centre = cv2.pyrDown(cv2.pyrDown(cv2.pyrDown(img))).astype(np.float32) / 255.0
    assert np.abs(centre - surround).max() < 3e-3  # mirrored borders: 0.06 at the corners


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
    odd = SaliencyModel().compute(scenes.flat((479, 641)))  # pyrDown rounds sizes up
    assert odd.saliency.shape == (120, 161) and odd.image_shape == (479, 641)


def test_the_default_pairs_are_centre_4_against_surrounds_5_to_7():
    assert SaliencyModel().pairs == ((4, 5), (4, 6), (4, 7))
    itti = SaliencyParams(center_scales=(2, 3, 4), surround_deltas=(3, 4))
    assert SaliencyModel(itti).pairs == ((2, 5), (2, 6), (3, 6), (3, 7), (4, 7))
    assert len(SaliencyModel(replace(itti, levels=9)).pairs) == 6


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


def test_a_polarity_without_contrast_stays_below_the_other():
    # A bright square: its on-off contrast is 102 grey levels; the off-on halo around it is
    # the square's share of the surround only, so it keeps a fraction of the shared range.
    img = scenes.flat(colour_bgr=(128, 128, 128))
    cv2.rectangle(img, (300, 200), (331, 231), (230, 230, 230), -1)
    maps = SaliencyModel(SaliencyParams(weight_maps="on-off")).compute(img)
    on, off = maps.conspicuity["I_on"], maps.conspicuity["I_off"]
    # The on map peaks on the square (its one maximum: uniqueness gain 1), smoothed a little
    # on its way from centre scale 4 up to the common scale 2.
    v, u = np.unravel_index(int(np.argmax(on)), on.shape)
    assert abs(4 * u - 315.5) <= 4 and abs(4 * v - 215.5) <= 4
    assert float(on.max()) > 0.5
    assert float(off.max()) < 0.5 * float(on.max())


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


def test_polarities_share_one_range_and_itti_uses_the_peak_height():
    # On maps 0-2, off maps 3-5: a single peak of 2.0 (on) against 0.5 (off) in channel 0.
    x = np.zeros((6, 40, 40), np.float32)
    x[0, 10, 10] = 2.0
    x[3, 30, 30] = 0.5
    x[1, 5, 5] = x[4, 25, 25] = 1.0  # channel 1: equal heights
    # The off map has M = 0.25 of the shared range: M (M - 0)^2 = 0.25^3 under Itti's N(.).
    itti = scale_maps(x, "itti", polarities=True)
    assert itti[0].max() == pytest.approx(1.0) and itti[3].max() == pytest.approx(0.25**3)
    assert itti[1].max() == pytest.approx(1.0) and itti[4].max() == pytest.approx(1.0)
    assert not np.any(itti[2]) and not np.any(itti[5])
    uniq = scale_maps(x, "uniqueness", polarities=True)
    assert uniq[3].max() == pytest.approx(0.25)
    mm = scale_maps(x, "minmax", polarities=True)
    assert mm[0].max() == pytest.approx(1.0) and mm[3].max() == pytest.approx(0.25)
    with pytest.raises(ValueError, match="polarities=True needs 6 maps"):
        scale_maps(x[:3], "itti", polarities=True)


@pytest.mark.parametrize("method", ["itti", "uniqueness", "minmax"])
def test_a_stack_of_polarity_groups_scales_each_group_as_its_own_call(method):
    rng = np.random.default_rng(4)
    x = np.maximum(rng.normal(0.0, 1.0, (18, 30, 40)), 0.0).astype(np.float32)
    x[7] = 0.0  # a flat map inside the second group
    x[14] *= 0.1  # a polarity with little contrast in the third
    stacked = scale_maps(x, method, polarities=True)
    one_by_one = np.concatenate(
        [scale_maps(x[i : i + 6], method, polarities=True) for i in (0, 6, 12)]
    )
    assert stacked.tobytes() == one_by_one.tobytes()
    assert not np.any(stacked[7])
    with pytest.raises(ValueError, match="polarities=True needs 6 maps"):
        scale_maps(x[:9], method, polarities=True)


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


# Coloured hulls at sea state 2 beside a whitecap, the sun out of view: the Itti setting
# (linear I, chroma of r/I) puts the peak on the whitecap, the default on the boat.
WHITECAP = {
    "green": (2, (47, 125, 93), (409, 168), 5.49, 66.2, 40, 68.4, 77.4, 47.4),
    "purple": (2, (84, 42, 165), (472, 245), 4.56, 22.6, 19, 20.7, 226.2, 130.7),
    "sky-blue": (2, (86, 164, 201), (412, 318), 3.95, 97.2, 29, 32.5, 290.2, 143.4),
}


@pytest.mark.parametrize("name", sorted(WHITECAP))
def test_a_coloured_hull_beside_a_whitecap_is_the_peak(name):
    *args, elevation, azimuth, heading = WHITECAP[name]
    sun = {"sun_elevation_deg": elevation, "sun_azimuth_deg": azimuth}
    image, poly = rendered_boat(*args, surface=sun, heading_deg=heading, glint_gain=0)
    maps = SaliencyModel().compute(image)
    assert inside(poly, peak_px(maps), margin=maps.scale / 2)
    itti = SaliencyModel(SaliencyParams(intensity="linear", chroma="itti")).compute(image)
    assert not inside(poly, peak_px(itti), margin=maps.scale / 2)


def test_opponent_channels_default_to_log_intensity_and_absolute_opponents():
    rng = np.random.default_rng(1)
    bgr = rng.integers(0, 256, (40, 50, 3)).astype(np.uint8)
    out = opponent_channels(bgr, floor=0.05)
    f = bgr.astype(np.float64) / 255
    b, g, r = f[..., 0], f[..., 1], f[..., 2]
    red, green, blue = r - (g + b) / 2, g - (r + b) / 2, b - (r + g) / 2
    yellow = (r + g) / 2 - np.abs(r - g) / 2 - b
    np.testing.assert_allclose(out[..., 0], np.log((r + g + b) / 3 + 0.05), atol=1e-5)
    np.testing.assert_allclose(out[..., 1], red - green, atol=1e-5)
    np.testing.assert_allclose(out[..., 2], blue - yellow, atol=1e-5)


def test_white_foam_over_the_sea_scales_the_absolute_opponents_down():
    # A pixel (1 - a) sea + a white has (1 - a) times the sea's opponents: foam only takes
    # colour away. Itti's r/I chroma of the same pixel falls faster, by (1 - a) I_sea / I.
    sea = np.array([[[80, 70, 30]]], np.float64)  # (1 - a) sea + a 255 is whole: no rounding
    a = 0.6
    foam = np.rint((1 - a) * sea + a * 255.0)
    ours = opponent_channels(np.vstack([sea, foam]).astype(np.uint8))
    np.testing.assert_allclose(ours[1, 0, 1:], (1 - a) * ours[0, 0, 1:], rtol=1e-5)
    itti = opponent_channels(np.vstack([sea, foam]).astype(np.uint8), chroma="itti")
    ratio = (1 - a) * sea.mean() / foam.mean()
    np.testing.assert_allclose(itti[1, 0, 1:], ratio * itti[0, 0, 1:], rtol=1e-5)


def test_opponent_channels_are_the_itti_formulas_in_float64():
    rng = np.random.default_rng(0)
    bgr = rng.integers(0, 256, (40, 50, 3)).astype(np.uint8)
    bgr[:5, :5] = 3  # dark pixels: colour is undefined there and set to 0
    out = opponent_channels(bgr, intensity="linear", chroma="itti")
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
