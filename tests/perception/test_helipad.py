import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import HelipadParams
from saliency_landing.perception import (
    HelipadDetection,
    HelipadDetector,
    InspectionDecision,
    helipad_pattern,
)
from saliency_landing.perception.helipad import RING_OUTER, hu_log_moments

from . import scenes

CAM = downward_camera()
F = CAM.focal_px


@pytest.fixture(scope="module")
def detector():
    return HelipadDetector(CAM)


def pad_on_deck(rng, centre, altitude_m, angle_rad, *, noise=5.0, blur=1.0):
    size = F / altitude_m
    img = scenes.sea(rng)
    scenes.draw_hull(img, centre, 3 * size, 2 * size, angle_rad + 0.1)
    scenes.draw_helipad(img, centre, size, angle_rad)
    return scenes.degrade(img, rng, noise_std=noise, blur_sigma=blur)


def test_the_reference_comes_from_the_rendered_template(detector):
    # The H's log-Hu moments: phi1 and phi2 carry the shape; phi3..phi7 vanish (central symmetry).
    m = detector.reference_log_moments
    assert m[0] == pytest.approx(-math.log10(detector.reference_moments[0]))
    assert 0.3 < m[0] < 0.6 and 2.0 < m[1] < 2.8
    np.testing.assert_array_equal(m[2:], -math.log10(detector.params.hu_floor))
    # The same shape drawn at another size has the same moments (scale invariance).
    small = helipad_pattern(120) >= 128
    c = 59.5
    grid = np.arange(120) - c
    disk = np.hypot(grid[None, :], grid[:, None]) <= 0.85 * 0.425 * 120
    assert np.linalg.norm(hu_log_moments(small & disk) - m) < 0.05


@pytest.mark.parametrize("altitude_m", [15.0, 4.0])
@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 71.0])
def test_the_pad_is_found_within_2_px_at_15_and_4_m(detector, altitude_m, angle_deg):
    rng = np.random.default_rng(int(altitude_m * 100 + angle_deg))
    centre = (rng.uniform(200, 440), rng.uniform(170, 310))
    img = pad_on_deck(rng, centre, altitude_m, math.radians(angle_deg))
    found = detector.detect(img, altitude_m)
    assert isinstance(found, HelipadDetection)
    assert math.dist(found.center_px, centre) < 2.0
    expected = F * RING_OUTER / altitude_m
    assert found.radius_px == pytest.approx(expected, rel=0.1)
    assert found.dissimilarity < 0.3


def test_hit_rate_across_conditions_from_15_to_4_m(detector):
    # Rotation, noise, blur, motion blur, illumination ramps and shadows, the pad near the
    # border, on a white deck or on grass: the accepted circle must lie on the pad.
    rng = np.random.default_rng(7)
    hits = frames = 0
    for altitude_m in (15.0, 12.0, 9.0, 6.5, 4.0):
        for variant in (
            {},
            {"near_border": True},
            {"shade": True},
            {"surface": "grass"},
            {"harsh": True},
        ):
            for _ in range(2):
                img, centre, _size = scenes.inspection_scene(rng, "pad", altitude_m, F, **variant)
                found = detector.detect(img, altitude_m)
                frames += 1
                hits += found is not None and math.dist(found.center_px, centre) < 2.0
    assert hits / frames >= 0.93


@pytest.mark.parametrize("kind", ["ring", "buoy", "lifebuoy", "deck", "empty"])
def test_look_alikes_and_empty_scenes_give_no_detection(detector, kind):
    rng = np.random.default_rng(sum(map(ord, kind)))
    for altitude_m in (15.0, 11.0, 7.0, 4.0):
        for variant in ({}, {"harsh": True}):
            img, _, _ = scenes.inspection_scene(rng, kind, altitude_m, F, **variant)
            assert detector.detect(img, altitude_m) is None


def test_empty_grass_gives_no_detection(detector):
    rng = np.random.default_rng(3)
    for altitude_m in (15.0, 8.0, 4.0):
        img, _, _ = scenes.inspection_scene(rng, "empty", altitude_m, F, surface="grass")
        assert detector.detect(img, altitude_m) is None


def test_the_pad_is_only_searched_at_the_expected_size(detector):
    # A pad seen from 4 m is far outside the radii searched for at 15 m.
    rng = np.random.default_rng(11)
    img = pad_on_deck(rng, (320, 240), 4.0, 0.4)
    assert detector.detect(img, 4.0) is not None
    assert detector.detect(img, 15.0) is None


def test_expected_radius_is_f_r_over_a(detector):
    assert detector.expected_radius_px(15.0) == pytest.approx(F * 0.45 / 15.0)
    assert 15 * 0.75 < detector.expected_radius_px(15.0) < 24


@pytest.mark.parametrize(
    ("altitude_m", "message"),
    [
        (0.0, "altitude_m must be a finite number > 0, got 0.0"),
        (float("nan"), "altitude_m must be a finite number > 0, got nan"),
        (-4, "altitude_m must be a finite number > 0, got -4"),
    ],
)
def test_detect_rejects_a_bad_altitude(detector, altitude_m, message):
    with pytest.raises(ValueError) as info:
        detector.detect(scenes.flat(), altitude_m)
    assert str(info.value) == message


def test_detect_rejects_a_bad_image(detector):
    with pytest.raises(
        ValueError, match=r"image must be an HxWx3 uint8 BGR array, got shape \(480, 640\)"
    ):
        detector.detect(np.zeros((480, 640), np.uint8), 10.0)


def detection(d: float) -> HelipadDetection:
    return HelipadDetection((320.0, 240.0), 30.0, d)


def test_decision_is_eq_15_with_the_similarity():
    p = HelipadParams()
    xi = min(p.xi, p.max_dissimilarity)
    decision = InspectionDecision(p)
    decision.reset()
    for k in range(10):
        decision.add(detection(0.2) if k % 4 == 0 else None)  # 3 hits in 10 frames
    verdict = decision.decide()
    s = 1 - 0.2 / xi
    assert verdict.mean_similarity == pytest.approx(s)
    assert verdict.score == pytest.approx((1 - p.alpha) * s + p.alpha * 0.3)
    assert (verdict.hits, verdict.frames) == (3, 10)
    assert verdict.accepted == (verdict.score > 0.5)


def test_decision_rejects_weak_matches_and_an_empty_d():
    decision = InspectionDecision()
    assert decision.decide().reason == "no frames processed"
    for _ in range(5):
        decision.add(None)
    verdict = decision.decide()
    assert not verdict.accepted and verdict.reason == "no detection (D is empty)"
    decision.reset()
    for _ in range(20):
        decision.add(detection(0.75))  # s = 1 - 0.75 / 0.8 = 0.0625, every frame a hit
    verdict = decision.decide()
    assert verdict.score == pytest.approx(0.7 * 0.0625 + 0.3) and not verdict.accepted


def test_min_hit_ratio_requires_enough_hits():
    decision = InspectionDecision(HelipadParams(min_hit_ratio=0.5))
    decision.add(detection(0.1))
    for _ in range(3):
        decision.add(None)
    verdict = decision.decide()
    assert not verdict.accepted and verdict.reason == "hit ratio 0.25 < min_hit_ratio 0.5"
    assert InspectionDecision().decide().accepted is False


def test_a_descent_over_the_pad_is_accepted_and_one_over_a_decoy_is_not(detector):
    rng = np.random.default_rng(21)
    for kind, accepted in (("pad", True), ("ring", False), ("deck", False)):
        decision = InspectionDecision()
        decision.reset()
        for altitude_m in np.linspace(15.0, 4.0, 12):
            img, _, _ = scenes.inspection_scene(rng, kind, float(altitude_m), F)
            decision.add(detector.detect(img, float(altitude_m)))
        assert decision.decide().accepted is accepted
