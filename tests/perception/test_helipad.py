import math

import cv2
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
from saliency_landing.perception.helipad import hu_log_moments

from . import scenes

CAM = downward_camera()
F = CAM.focal_px

# The documented geometry, in units of the helipad's side L (perception.helipad's docstring).
DOC_RING_OUTER, DOC_RING_WIDTH = 0.45, 0.05
DOC_BAR_WIDTH, DOC_BAR_HEIGHT, DOC_BAR_OFFSET, DOC_CROSS_HEIGHT = 0.10, 0.50, 0.17, 0.10


@pytest.fixture(scope="module")
def detector():
    return HelipadDetector(CAM)


def pad_on_deck(rng, centre, altitude_m, angle_rad, *, noise=5.0, blur=1.0):
    size = F / altitude_m
    img = scenes.sea(rng)
    scenes.draw_hull(img, centre, 3 * size, 2 * size, angle_rad + 0.1)
    scenes.draw_helipad(img, centre, size, angle_rad)
    return scenes.degrade(img, rng, noise_std=noise, blur_sigma=blur)


def _white_runs(line: np.ndarray) -> list[tuple[float, float]]:
    """White runs of a pattern's row or column: (start, end) edges in units of L from the centre."""
    n = line.size
    c = (n - 1) / 2
    white = np.concatenate([[False], line >= 128, [False]])
    edges = np.flatnonzero(np.diff(white.astype(np.int8)))
    return [
        ((a - 0.5 - c) / n, (b - 0.5 - c) / n) for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def test_the_pattern_has_its_documented_geometry():
    n = 800
    img = helipad_pattern(n)
    c = (n - 1) / 2
    tol = 1.5 / n
    inner = DOC_RING_OUTER - DOC_RING_WIDTH
    bar_in, bar_out = DOC_BAR_OFFSET - DOC_BAR_WIDTH / 2, DOC_BAR_OFFSET + DOC_BAR_WIDTH / 2
    # The centre column: ring, crossbar, ring.
    expected = [
        (-DOC_RING_OUTER, -inner),
        (-DOC_CROSS_HEIGHT / 2, DOC_CROSS_HEIGHT / 2),
        (inner, DOC_RING_OUTER),
    ]
    np.testing.assert_allclose(_white_runs(img[:, n // 2]), expected, atol=tol)
    # A row through the bars above the crossbar (y = -0.15 L): ring, bar, bar, ring.
    y = -0.15
    ring_x = (math.sqrt(DOC_RING_OUTER**2 - y**2), math.sqrt(inner**2 - y**2))
    expected = [(-ring_x[0], -ring_x[1]), (-bar_out, -bar_in), (bar_in, bar_out), ring_x[::-1]]
    np.testing.assert_allclose(_white_runs(img[round(c + y * n)]), expected, atol=tol)
    # A bar's centre column: the bar's full height between the ring's two arcs.
    runs = _white_runs(img[:, round(c + DOC_BAR_OFFSET * n)])
    assert runs[1] == pytest.approx((-DOC_BAR_HEIGHT / 2, DOC_BAR_HEIGHT / 2), abs=tol)
    # A black square: nothing white beyond the ring, and the white area is ring + H.
    yy, xx = np.mgrid[0:n, 0:n]
    outside = np.hypot(xx - c, yy - c) > (DOC_RING_OUTER * n + 2)
    assert img[outside].max() == 0 and img[n // 2, n // 2 - round(0.3 * n)] == 0
    ring_area = math.pi * (DOC_RING_OUTER**2 - inner**2)
    h_area = 2 * DOC_BAR_WIDTH * DOC_BAR_HEIGHT + 2 * bar_in * DOC_CROSS_HEIGHT
    assert img.mean() / 255 == pytest.approx(ring_area + h_area, abs=2e-3)


def draw_pad_with_cv2(img, centre, size_px, angle_rad, *, interior="H"):
    """Draw a helipad from the documented geometry with plain cv2 calls, 8x supersampled.

    ``interior``: "H" (the helipad), "plus" (a + of the same bars) or "bar" (one bar).
    """
    ss, shift = 8, 4
    h, w = img.shape[:2]
    big = cv2.resize(img, (w * ss, h * ss), interpolation=cv2.INTER_NEAREST)
    cx, cy = ((centre[0] + 0.5) * ss - 0.5, (centre[1] + 0.5) * ss - 0.5)
    side = size_px * ss
    cos, sin = math.cos(angle_rad), math.sin(angle_rad)

    def poly(points):
        pts = [
            (cx + side * (x * cos - y * sin), cy + side * (x * sin + y * cos)) for x, y in points
        ]
        return np.round(np.array(pts) * (1 << shift)).astype(np.int32)

    def box(x0, y0, x1, y1):
        return poly([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])

    black, white = (20, 20, 20), (245, 245, 245)
    cv2.fillPoly(big, [box(-0.5, -0.5, 0.5, 0.5)], black, cv2.LINE_8, shift)
    centre_fx = (round(cx * (1 << shift)), round(cy * (1 << shift)))
    r_mid = (DOC_RING_OUTER - DOC_RING_WIDTH / 2) * side
    thickness = round(DOC_RING_WIDTH * side)
    cv2.circle(big, centre_fx, round(r_mid * (1 << shift)), white, thickness, cv2.LINE_8, shift)
    half_w, half_h = DOC_BAR_WIDTH / 2, DOC_BAR_HEIGHT / 2
    if interior == "H":
        for sx in (-1, 1):
            x = sx * DOC_BAR_OFFSET
            cv2.fillPoly(big, [box(x - half_w, -half_h, x + half_w, half_h)], white, 8, shift)
        cross = box(-DOC_BAR_OFFSET, -DOC_CROSS_HEIGHT / 2, DOC_BAR_OFFSET, DOC_CROSS_HEIGHT / 2)
        cv2.fillPoly(big, [cross], white, cv2.LINE_8, shift)
    elif interior == "plus":
        cv2.fillPoly(big, [box(-half_w, -half_h, half_w, half_h)], white, cv2.LINE_8, shift)
        cv2.fillPoly(big, [box(-half_h, -half_w, half_h, half_w)], white, cv2.LINE_8, shift)
    else:
        cv2.fillPoly(big, [box(-half_w, -half_h, half_w, half_h)], white, cv2.LINE_8, shift)
    img[:] = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)


@pytest.mark.parametrize(("altitude_m", "angle_deg"), [(14.0, 10.0), (9.0, 47.0), (5.0, 80.0)])
def test_a_pad_drawn_with_cv2_is_found_at_its_centre_and_radius(detector, altitude_m, angle_deg):
    rng = np.random.default_rng(int(altitude_m * 10))
    centre = (287.3, 231.8)
    img = scenes.sea(rng)
    draw_pad_with_cv2(img, centre, F / altitude_m, math.radians(angle_deg))
    img = scenes.degrade(img, rng, noise_std=4.0, blur_sigma=0.8)
    found = detector.detect(img, altitude_m)
    assert found is not None
    assert math.dist(found.center_px, centre) < 1.0
    assert found.radius_px == pytest.approx(F * DOC_RING_OUTER / altitude_m, rel=0.05)


@pytest.mark.parametrize("interior", ["plus", "bar"])
def test_a_ringed_pad_without_an_h_is_rejected(detector, interior):
    rng = np.random.default_rng(len(interior))
    for altitude_m in (12.0, 8.0, 5.0):
        img = scenes.sea(rng)
        draw_pad_with_cv2(img, (320.0, 240.0), F / altitude_m, 0.2, interior=interior)
        img = scenes.degrade(img, rng, noise_std=4.0, blur_sigma=0.8)
        assert detector.detect(img, altitude_m) is None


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
    expected = F * DOC_RING_OUTER / altitude_m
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
    decision = InspectionDecision(HelipadParams())  # xi = 0.8, alpha = 0.3
    decision.reset()
    for k in range(10):
        decision.add(detection(0.2) if k % 4 == 0 else None)  # 3 hits in 10 frames
    verdict = decision.decide()
    assert verdict.mean_similarity == pytest.approx(0.75)  # 1 - 0.2 / 0.8
    assert verdict.score == pytest.approx(0.615)  # 0.7 * 0.75 + 0.3 * 0.3
    assert (verdict.hits, verdict.frames, verdict.accepted) == (3, 10, True)
    # One hit in ten frames at d = 0.4: 0.7 * 0.5 + 0.3 * 0.1 = 0.38, rejected.
    decision.reset()
    for k in range(10):
        decision.add(detection(0.4) if k == 0 else None)
    verdict = decision.decide()
    assert verdict.score == pytest.approx(0.38) and not verdict.accepted


def test_xi_is_the_one_threshold_of_eq_13_and_15():
    # Moving xi moves both the detector's acceptance and the decision's similarity scale.
    rng = np.random.default_rng(5)
    img = pad_on_deck(rng, (300.0, 250.0), 6.0, 0.3)
    found = HelipadDetector(CAM).detect(img, 6.0)
    assert found is not None and 0 < found.dissimilarity < 0.8
    tight = HelipadParams(xi=found.dissimilarity * 0.99)
    assert HelipadDetector(CAM, tight).threshold == tight.xi
    assert HelipadDetector(CAM, tight).detect(img, 6.0) is None
    loose = HelipadParams(xi=1.6)
    assert HelipadDetector(CAM, loose).detect(img, 6.0) == found
    decision = InspectionDecision(loose)
    decision.add(detection(0.4))
    assert decision.decide().mean_similarity == pytest.approx(0.75)  # 1 - 0.4 / 1.6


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
