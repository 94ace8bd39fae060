import json

import cv2
import numpy as np
import pytest

from saliency_landing.config import AppearanceParams
from saliency_landing.perception import (
    AppearanceMemory,
    SaliencyMaps,
    SaliencyModel,
    instantaneous_weights,
)

from . import scenes

RED_BGR = (40, 40, 190)
BLUE_BGR = (190, 40, 40)  # the same intensity as RED_BGR


def synthetic_maps() -> SaliencyMaps:
    """I is 1 exactly on map pixels 10..19 x 5..14, RG is uniform, BY is 1 everywhere else."""
    shape = (30, 40)
    i = np.zeros(shape, np.float32)
    i[5:15, 10:20] = 1.0
    rg = np.full(shape, 0.5, np.float32)
    by = 1.0 - i
    return SaliencyMaps(i.copy(), {"I": i, "RG": rg, "BY": by}, 4, (120, 160))


def test_instantaneous_weights_are_the_clamped_vocus_ratio():
    maps = synthetic_maps()
    p = AppearanceParams()
    # Map pixel u is centred on full-image pixel 4u: (40, 20, 40, 40) covers u 10..19, v 5..14.
    w = instantaneous_weights(maps, (38, 18, 40, 40), p)
    np.testing.assert_allclose(w, [p.weight_max, 1.0, p.weight_min])
    loose = AppearanceParams(weight_min=1e-6, weight_max=1e6)
    w = instantaneous_weights(maps, (38, 18, 40, 40), loose)
    np.testing.assert_allclose(w, [(1 + 1e-3) / 1e-3, 1.0, 1e-3 / (1 + 1e-3)])


def test_eq7_smooths_with_beta_and_eq8_appends_one_tuple_per_frame():
    maps = synthetic_maps()
    beta = 0.25
    mem = AppearanceMemory(AppearanceParams(beta=beta))
    w = instantaneous_weights(maps, (38, 18, 40, 40), mem.params)
    for k in range(3):
        assert mem.observe(maps, (38, 18, 40, 40), 2.0 + k)
    expected = (1 - beta) ** 3 * np.ones(3) + (1 - (1 - beta) ** 3) * w
    np.testing.assert_allclose(mem.current_weights, expected)
    assert len(mem) == 3
    assert [e.altitude_m for e in mem.entries] == [2.0, 3.0, 4.0]
    np.testing.assert_allclose(mem.entries[0].weights, (1 - beta) + beta * w)
    assert mem.entries[0].box_px == (38, 18, 40, 40)


def learn_red_on_grass(seed: int) -> tuple[AppearanceMemory, SaliencyModel]:
    """Takeoff over grass: the helipad stand-in is red, a blue object of equal intensity nearby."""
    rng = np.random.default_rng(seed)
    model = SaliencyModel()
    mem = AppearanceMemory()
    img = scenes.grass(rng)
    cv2.rectangle(img, (300, 200), (340, 240), RED_BGR, -1)
    cv2.rectangle(img, (480, 300), (520, 340), BLUE_BGR, -1)
    for k in range(6):
        maps = model.compute(img, mem.current_weights)
        assert mem.observe(maps, (300, 200, 41, 41), 1.0 + k)
    return mem, model


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_learning_a_red_object_raises_rg_and_makes_it_beat_an_equally_bright_blue_one(seed):
    mem, model = learn_red_on_grass(seed)
    share = mem.current_weights / mem.current_weights.sum()
    # Uniform weights give each map 1/3: RG is raised, I and BY lowered.
    assert share[1] > 1 / 3 > max(share[0], share[2])
    rng = np.random.default_rng(100 + seed)
    img = scenes.grass(rng)
    cv2.rectangle(img, (100, 200), (140, 240), RED_BGR, -1)
    cv2.rectangle(img, (420, 160), (460, 200), BLUE_BGR, -1)

    def red_and_blue(weights):
        s = model.compute(img, weights).saliency
        return float(s[50:61, 25:36].max()), float(s[40:51, 105:116].max())

    red, blue = red_and_blue(None)
    # Bottom-up, on a green-yellow field the blue one is as salient as the red one, or more.
    assert red - blue < 0.1
    red, blue = red_and_blue(mem.current_weights)
    assert red == pytest.approx(1.0) and blue < 0.5


def test_recall_returns_the_entry_of_the_nearest_altitude():
    maps = synthetic_maps()
    mem = AppearanceMemory()
    assert mem.recall(10.0) is None
    for alt, x in [(1.0, 30), (4.0, 34), (9.0, 38), (4.0, 42)]:
        mem.observe(maps, (x, 18, 40, 40), alt)
    assert mem.recall(0.5).box_px[0] == 30
    assert mem.recall(8.0).box_px[0] == 38
    assert mem.recall(100.0).altitude_m == 9.0
    # Ties go to the latest entry: it has been smoothed over the most frames.
    assert mem.recall(4.2).box_px[0] == 42
    assert mem.recall(6.5).box_px[0] == 42  # 2.5 from 4 and from 9


def test_learning_freezes_when_the_box_drifts_off_the_salient_object():
    maps = synthetic_maps()
    mem = AppearanceMemory()
    before = mem.current_weights
    # A box over the map's dark part: its saliency ratio is ~0 < freeze_ratio.
    assert not mem.observe(maps, (100, 80, 20, 20), 3.0)
    assert not mem.observe(maps, (38, 18, 40, 40), 3.0, tracker_lost=True)
    assert len(mem) == 0
    np.testing.assert_array_equal(mem.current_weights, before)
    # map pixels 25..29 x 20..24 hold 0; the other 1175 hold the I blob's 100 ones
    eps = mem.params.eps
    assert mem.box_ratio(maps, (100, 80, 20, 20)) == pytest.approx(eps / (100 / 1175 + eps))


def test_save_and_load_round_trip(tmp_path):
    mem, _ = learn_red_on_grass(0)
    path = tmp_path / "appearance.json"
    mem.save(path)
    data = json.loads(path.read_text())
    assert data["map_names"] == ["I", "RG", "BY"] and len(data["entries"]) == 6
    back = AppearanceMemory.load(path)
    np.testing.assert_array_equal(back.current_weights, mem.current_weights)
    assert back.params == mem.params and back.map_names == mem.map_names
    for a, b in zip(back.entries, mem.entries, strict=True):
        np.testing.assert_array_equal(a.weights, b.weights)
        assert (a.box_px, a.altitude_m) == (b.box_px, b.altitude_m)
    assert back.recall(3.4).altitude_m == 3.0


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d.update(format="x"),
            "format = 'x': expected 'saliency-landing/appearance-memory'",
        ),
        (lambda d: d["params"].update(beta=2.0), "params.beta = 2.0: must be in (0, 1]"),
        (
            lambda d: d.update(current_weights=[1.0]),
            "current_weights = [1.0]: must be a list of 3 numbers",
        ),
        (
            lambda d: d["entries"][1].update(altitude_m=-2),
            "entries[1].altitude_m = -2: must be a finite number > 0",
        ),
        (
            lambda d: d["entries"][0].update(weights=[1, 2, -3]),
            "entries[0].weights = [1, 2, -3]: must be finite and >= 0",
        ),
        (
            lambda d: d["entries"][0].update(box_px=[0, 0, 0, 5]),
            "entries[0].box_px must have positive width and height, got [0, 0, 0, 5]",
        ),
    ],
)
def test_from_dict_names_the_bad_key(edit, message):
    maps = synthetic_maps()
    mem = AppearanceMemory()
    mem.observe(maps, (38, 18, 40, 40), 2.0)
    mem.observe(maps, (38, 18, 40, 40), 3.0)
    d = json.loads(json.dumps(mem.to_dict()))
    edit(d)
    with pytest.raises(ValueError) as info:
        AppearanceMemory.from_dict(d)
    assert str(info.value) == message


def test_load_names_a_missing_or_broken_file(tmp_path):
    with pytest.raises(ValueError, match=r"nope.json: no such file"):
        AppearanceMemory.load(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(ValueError, match=r"bad.json: not valid JSON"):
        AppearanceMemory.load(bad)


@pytest.mark.parametrize(
    ("box", "alt", "message"),
    [
        ((0, 0, 0, 10), 2.0, "box_px must have positive width and height, got (0, 0, 0, 10)"),
        ((500, 10, 10, 10), 2.0, "box_px = (500, 10, 10, 10) lies outside the 160x120 image"),
        ((10, 10, 10, 10), 0.0, "altitude_m must be a finite number > 0, got 0.0"),
        ((10, 10, 10, 10), float("nan"), "altitude_m must be a finite number > 0, got nan"),
    ],
)
def test_observe_rejects_bad_boxes_and_altitudes(box, alt, message):
    with pytest.raises(ValueError) as info:
        AppearanceMemory().observe(synthetic_maps(), box, alt)
    assert str(info.value) == message
