"""Helipad templates: the built-in pad, pads measured from images, and where they are named."""

import math

import cv2
import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import HelipadParams, Params, dump_params_toml, load_params
from saliency_landing.errors import ConfigError, ScenarioError
from saliency_landing.mission.motion import pad_box
from saliency_landing.perception import HelipadDetection, HelipadDetector, HelipadTemplate
from saliency_landing.perception.helipad import helipad_pattern
from saliency_landing.sim.scenario import load_scenario

from . import scenes

CAM = downward_camera()
F = CAM.focal_px


def draw_pad(n, ring_outer, ring_width, bar_w, bar_h, bar_off, cross_h, *, symbol="H",
             square=(20, 20, 20), mark=(245, 245, 245)):  # fmt: skip
    """A pad of the paper's kind, ``n`` px a side, BGR, geometry in units of the side."""
    m = 4 * n
    img = np.empty((m, m, 3), np.uint8)
    img[:] = square
    c = (m - 1) / 2
    mid = (ring_outer - ring_width / 2) * m
    cv2.circle(img, (round(c), round(c)), round(mid), mark, round(ring_width * m))

    def rect(x0, y0, x1, y1):
        cv2.rectangle(img, (round(c + x0 * m), round(c + y0 * m)),
                      (round(c + x1 * m), round(c + y1 * m)), mark, -1)  # fmt: skip

    if symbol == "H":
        for sx in (-1, 1):
            rect(sx * bar_off - bar_w / 2, -bar_h / 2, sx * bar_off + bar_w / 2, bar_h / 2)
        rect(-bar_off, -cross_h / 2, bar_off, cross_h / 2)
    elif symbol == "plus":
        rect(-bar_w / 2, -bar_h / 2, bar_w / 2, bar_h / 2)
        rect(-bar_h / 2, -bar_w / 2, bar_h / 2, bar_w / 2)
    return cv2.resize(img, (n, n), interpolation=cv2.INTER_AREA)


#: A pad of other proportions: ring at 0.40 of the side, 0.07 wide, bars 0.08 wide.
OTHER = dict(ring_outer=0.40, ring_width=0.07, bar_w=0.08, bar_h=0.44, bar_off=0.15, cross_h=0.08)


def plant(rng, pad, centre, altitude_m, angle_rad):
    """``pad`` (BGR) on a sea frame, its square ``F / altitude_m`` px a side, rotated."""
    img = scenes.sea(rng).astype(np.float32)
    n, side = pad.shape[0], F / altitude_m
    M = cv2.getRotationMatrix2D(((n - 1) / 2, (n - 1) / 2), math.degrees(angle_rad), side / n)
    M[:, 2] += np.asarray(centre) - (n - 1) / 2
    size = img.shape[1::-1]
    cover = cv2.warpAffine(np.ones((n, n), np.float32), M, size)[:, :, None]
    img = img * (1 - cover) + cv2.warpAffine(pad.astype(np.float32), M, size)
    return scenes.degrade(np.clip(img, 0, 255).astype(np.uint8), rng, noise_std=4, blur_sigma=0.8)


def test_the_default_template_is_the_built_in_pad():
    t = HelipadTemplate.default(0.7)
    assert (t.size_m, t.ring_outer, t.ring_width, t.light) == (0.7, 0.45, 0.05, True)
    assert t.ring_outer_m == pytest.approx(0.315)
    np.testing.assert_array_equal(t.binary, helipad_pattern(256) >= 128)
    np.testing.assert_array_equal(t.pattern(64), helipad_pattern(64))
    a, b = HelipadDetector(CAM), HelipadDetector(CAM, template=HelipadTemplate.default())
    np.testing.assert_array_equal(a.reference_log_moments, b.reference_log_moments)
    assert a.reference_fill == b.reference_fill
    img = plant(np.random.default_rng(1), cv2.cvtColor(helipad_pattern(400), cv2.COLOR_GRAY2BGR),
                (300.5, 250.2), 9.0, 0.4)  # fmt: skip
    assert a.detect(img, 9.0) == b.detect(img, 9.0) is not None
    assert a.expected_radius_px(10.0) == pytest.approx(F * 0.045)


def test_the_built_in_pad_measured_from_its_image_has_its_geometry():
    t = HelipadTemplate.from_image(helipad_pattern(1000), 1.0)
    assert t.ring_outer == pytest.approx(0.45, abs=0.002)
    assert t.ring_width == pytest.approx(0.05, abs=0.002)
    assert t.ring_center == pytest.approx((0.5, 0.5), abs=0.002)
    corner = math.hypot(0.17 + 0.05, 0.25)
    assert t.symbol_radius == pytest.approx(corner, abs=0.003)
    default = HelipadTemplate.default()
    assert np.linalg.norm(t.reference_log_moments - default.reference_log_moments) < 0.05
    assert t.fill == pytest.approx(default.fill, rel=0.06)


def test_a_pad_of_other_proportions_is_measured_and_found():
    pad = draw_pad(900, **OTHER)
    t = HelipadTemplate.from_image(pad, 1.2)
    assert t.ring_outer == pytest.approx(0.40, abs=0.003)
    assert t.ring_width == pytest.approx(0.07, abs=0.003)
    det = HelipadDetector(CAM, template=t)
    assert det.expected_radius_px(6.0) == pytest.approx(F * 0.40 * 1.2 / 6.0, rel=1e-3)
    rng = np.random.default_rng(5)
    for altitude_m, angle in ((13.0, 0.3), (8.0, 1.1), (5.0, 2.0)):
        centre = (rng.uniform(250, 390), rng.uniform(190, 290))
        found = det.detect(plant(rng, pad, centre, altitude_m / 1.2, angle), altitude_m)
        assert found is not None
        assert math.dist(found.center_px, centre) < 1.5
        assert found.radius_px == pytest.approx(F * 0.40 * 1.2 / altitude_m, rel=0.06)
        assert found.side_px == pytest.approx(found.radius_px / t.ring_outer)
    # The built-in reference does not take this pad at every altitude; its template does.
    assert HelipadDetector(CAM).template.ring_outer == 0.45


@pytest.mark.parametrize("symbol", ["none", "plus"])
def test_look_alikes_of_a_template_are_refused(symbol):
    det = HelipadDetector(CAM, template=HelipadTemplate.from_image(draw_pad(900, **OTHER), 1.0))
    rng = np.random.default_rng(len(symbol))
    look = draw_pad(900, **OTHER, symbol=symbol)
    for altitude_m in (12.0, 8.0, 5.0):
        img = plant(rng, look, (320.0, 240.0), altitude_m, 0.3)
        assert det.detect(img, altitude_m) is None


def test_a_coloured_and_a_dark_pad_are_found():
    rng = np.random.default_rng(9)
    blue = draw_pad(600, **OTHER, square=(150, 70, 20))
    dark = draw_pad(600, **OTHER, square=(235, 235, 235), mark=(25, 25, 25))
    for pad, light in ((blue, True), (dark, False)):
        t = HelipadTemplate.from_image(pad, 1.0)
        assert t.light is light and t.coloured is light
        assert t.pattern(32, colour=True).shape == ((32, 32, 3) if light else (32, 32))
        found = HelipadDetector(CAM, template=t).detect(plant(rng, pad, (310, 230), 7, 0.5), 7)
        assert found is not None and math.dist(found.center_px, (310, 230)) < 1.5


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((100, 100), np.float32), "image dtype = float32: must be a uint8"),
        (np.zeros((100, 120), np.uint8), "image size = 120x100 px: must be square"),
        (np.zeros((100, 100, 2), np.uint8), "image shape = (100, 100, 2): must be"),
        (np.full((100, 100), 30, np.uint8), "image: no ring or symbol stands out"),
        (draw_pad(300, **OTHER, symbol="none"), "image: nothing inside the ring"),
        (draw_pad(300, 0.0, 0.0, 0.1, 0.5, 0.17, 0.1), "image: no ring found"),
    ],
)
def test_images_that_are_not_pads_are_refused_saying_what_is_missing(image, message):
    with pytest.raises(ConfigError) as info:
        HelipadTemplate.from_image(image, 1.0)
    assert str(info.value).startswith(message)


def test_load_reads_an_image_file_and_names_a_bad_one(tmp_path):
    path = tmp_path / "pad.png"
    cv2.imwrite(str(path), draw_pad(400, **OTHER))
    assert HelipadTemplate.load(path, 1.0).ring_outer == pytest.approx(0.40, abs=0.004)
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(ConfigError, match=r"^helipad.template = '.*bad.png': not a readable"):
        HelipadTemplate.load(tmp_path / "bad.png", 1.0)
    with pytest.raises(ConfigError, match=r"^helipad.template = '.*pad.png': size_m = 0: must be"):
        HelipadTemplate.load(path, 0)


def test_the_params_template_is_relative_to_the_parameter_file(tmp_path):
    (tmp_path / "pads").mkdir()
    cv2.imwrite(str(tmp_path / "pads" / "pad.png"), draw_pad(400, **OTHER))
    path = tmp_path / "p.toml"
    path.write_text('[helipad]\ntemplate = "pads/pad.png"\nsize_m = 0.8\n')
    params = load_params(path)
    assert params.helipad.template == str((tmp_path / "pads" / "pad.png").resolve())
    assert HelipadDetector(CAM, params.helipad).template.ring_outer_m == pytest.approx(0.32, 0.01)
    again = tmp_path / "again.toml"
    again.write_text(dump_params_toml(params))
    assert load_params(again) == params
    assert "template" not in dump_params_toml(Params())
    path.write_text('[helipad]\ntemplate = "missing.png"\n')
    with pytest.raises(ConfigError, match=r"^helipad.template = 'missing.png': no such file"):
        load_params(path)
    with pytest.raises(ConfigError, match=r"^template = '': must be an image file's path"):
        HelipadParams(template="")


def test_the_scenario_helipad_image_is_relative_and_validated(tmp_path):
    cv2.imwrite(str(tmp_path / "pad.png"), draw_pad(400, **OTHER))
    cv2.imwrite(str(tmp_path / "ring.png"), draw_pad(400, **OTHER, symbol="none"))
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\n[target]\nhelipad_image = "pad.png"\n')
    assert load_scenario(path).target.helipad_image == str((tmp_path / "pad.png").resolve())
    path.write_text('name = "s"\n[target]\nhelipad_image = "ring.png"\n')
    with pytest.raises(ScenarioError, match=r"target.helipad_image = '.*ring.png': image: nothing"):
        load_scenario(path)
    path.write_text('name = "s"\n[target]\nhelipad_image = "none.png"\n')
    with pytest.raises(ScenarioError, match=r"target.helipad_image = '.*none.png': not a readable"):
        load_scenario(path)


def test_the_pad_box_follows_the_template_ring():
    det = HelipadDetection((100.0, 80.0), 20.0, 0.1, ring_outer=0.4)
    assert pad_box(det) == (75, 55, 50, 50)
    with pytest.raises(ValueError, match="ring_outer = None"):
        pad_box(HelipadDetection((100.0, 80.0), 20.0, 0.1))


def test_the_simulator_draws_the_scenario_pad_and_its_template_finds_it(tmp_path):
    from saliency_landing.sim.render import DownCameraRenderer
    from saliency_landing.sim.render.scene import helipad_template
    from saliency_landing.sim.world import World

    cv2.imwrite(str(tmp_path / "pad.png"), draw_pad(600, **OTHER, square=(150, 70, 20)))
    path = tmp_path / "s.toml"
    path.write_text('name = "s"\n[surface]\nsea_state = 1\n[target]\nhelipad_image = "pad.png"\n')
    world = World(load_scenario(path), np.random.default_rng(0))
    template = helipad_template(world)
    assert template.ring_outer == pytest.approx(0.40, abs=0.004)
    centre, _ = world.helipad_pose(1.0)
    altitude_m = 7.0
    frame, truth = DownCameraRenderer(world).render(
        1.0,
        centre + np.array([0.4, -0.3, altitude_m]),
        0.3,
        [0.0, 0.0, 0.0],
        np.random.default_rng(1),
    )
    assert truth.helipad_radius_px == pytest.approx(F * template.ring_outer / altitude_m, 0.02)
    # The square is drawn in its colour: blue between the ring and each corner.
    c = np.asarray(truth.helipad_center_px)
    for corner in truth.helipad_corners_px:
        x, y = np.round(c + 0.8 * (corner - c)).astype(int)
        b, g, r = frame[y, x].astype(int)
        assert b > r + 40 and b > g + 20, (x, y, b, g, r)
    found = HelipadDetector(CAM, template=template).detect(frame, altitude_m)
    assert found is not None
    assert math.dist(found.center_px, truth.helipad_center_px) < 2.0


def test_a_measured_template_works_at_the_frame_scale_and_the_built_in_does_not():
    t = HelipadTemplate.from_image(draw_pad(900, **OTHER), 1.0)
    assert t.at_scale and not HelipadTemplate.default().at_scale
    # Resampled to a large disk the fill is the full-resolution one; blurred at a few pixels
    # a side, thin strokes take a larger share of the disk.
    disk_px = 0.85 * t.ring_mid * 1000
    assert t.fill_at(0.85, disk_px) == pytest.approx(t.fill, rel=0.03)
    assert t.fill_at(0.85, 0.85 * t.ring_mid * 40) > 1.1 * t.fill


def test_a_thin_ring_is_expected_to_stand_out_less_when_seen_a_pixel_wide():
    thin = dict(OTHER, ring_width=0.03)
    t = HelipadTemplate.from_image(draw_pad(900, **thin), 1.0)
    large = 0.85 * t.ring_mid * 1000  # the ring ~30 px wide: as sharp as the symbol
    small = 0.85 * t.ring_mid * 40  # the ring ~1.2 px wide, smoothed like a frame
    fill, ring = t.appearance_at(0.85, large)
    assert fill == t.fill_at(0.85, large)
    assert ring == pytest.approx(1.0, abs=0.03)
    assert t.appearance_at(0.85, small)[1] < 0.85
    # A thick ring still stands out fully at the same scale.
    thick = HelipadTemplate.from_image(draw_pad(900, **dict(OTHER, ring_width=0.08)), 1.0)
    assert thick.appearance_at(0.85, 0.85 * thick.ring_mid * 40)[1] > 0.9


def test_the_symbol_at_the_frame_scale_is_the_sharp_one_large_and_thickened_small():
    t = HelipadTemplate.from_image(draw_pad(900, **OTHER), 1.0)
    _, sharp, fill = t.reference(0.85, 1e-4)
    logm, f = t.symbol_at(0.85, 0.85 * t.ring_mid * 1000, 1e-4)
    assert np.linalg.norm(logm - sharp) < 0.02
    assert f == pytest.approx(fill, rel=0.01)
    # ~30 px a side the bars are ~2 px wide: smoothed and binarised, they cover more.
    small = 0.85 * t.ring_mid * 30
    logm, f = t.symbol_at(0.85, small, 1e-4)
    assert np.linalg.norm(logm - sharp) > 0.05
    assert f > 1.05 * fill
    again = t.symbol_at(0.85, small, 1e-4)
    np.testing.assert_array_equal(again[0], logm)
    assert again[1] == f
    # A disk too small to measure (< 16 px): the full-resolution values.
    logm, f = t.symbol_at(0.85, 1.2, 1e-4)
    np.testing.assert_array_equal(logm, sharp)
    assert f == fill


def test_a_tall_narrow_h_is_found_where_its_bars_are_under_three_pixels_wide():
    geo = dict(ring_outer=0.45, ring_width=0.05, bar_w=0.07, bar_h=0.58, bar_off=0.14, cross_h=0.1)
    pad = draw_pad(800, **geo)
    det = HelipadDetector(CAM, template=HelipadTemplate.from_image(pad, 1.0))
    rng = np.random.default_rng(3)
    ds = []
    for k in range(8):
        altitude_m = 13.5 + 0.2 * k  # bars 0.07 F / altitude_m = 2.7-3.0 px wide
        centre = (rng.uniform(250, 390), rng.uniform(190, 290))
        found = det.detect(plant(rng, pad, centre, altitude_m, rng.uniform(0, 6.3)), altitude_m)
        assert found is not None, altitude_m
        assert math.dist(found.center_px, centre) < 1.5
        ds.append(found.dissimilarity)
    # Against the symbol as seen at this scale, not only the sharp one (about 0.2 here).
    assert np.median(ds) < 0.1
