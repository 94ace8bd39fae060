"""The rendered cameras: exact geometry, physically sensible appearance, determinism."""

import math

import cv2
import numpy as np
import pytest

from saliency_landing.camera import CAM_FROM_DECK, PinholeCamera, downward_camera, nadir_rotation
from saliency_landing.sim.render import (
    DownCameraRenderer,
    UpCameraRenderer,
    save_preview,
    scene_appearance,
)
from saliency_landing.sim.render.raster import line_kernel
from saliency_landing.sim.scenario import load_scenario, scenario_from_dict
from saliency_landing.sim.world import World, rotation_rpy, sea_state_params

# The helipad's documented geometry (perception.helipad's docstring), a 1 m square (the
# scenarios' default): a black square with a white ring of outer radius 0.45 and width 0.05
# sides, stated here independently of the renderer's constants.
PAD_SIDE_M = 1.0
DOC_RING_OUTER, DOC_RING_WIDTH = 0.45, 0.05


def world_of(seed=0, **sections):
    return World(scenario_from_dict({"name": "test", **sections}), np.random.default_rng(seed))


@pytest.fixture(scope="module")
def calm():
    """Sea state 0 (a level deck), a flat disc buoy (no side, no shadow) 6 m east."""
    return world_of(
        decoys=[
            {"kind": "buoy", "position": [6.0, 2.0], "radius_m": 0.5, "deck_height_m": 0.0},
            {"kind": "asv", "position": [60.0, 0.0]},
        ],
        surface={"sea_state": 0, "sun_elevation_deg": 30.0},
    )


@pytest.fixture(scope="module")
def calm_down(calm):
    return DownCameraRenderer(calm, noise=False)


def gray(img):
    return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float64)


def deck_square_mask(renderer, C, yaw, centre, R, half_m):
    """Pixels whose ray meets the deck plane within ``half_m`` of the centre (deck frame)."""
    K = renderer.camera.K
    W, H = renderer.camera.width, renderer.camera.height
    xs, ys = np.meshgrid(np.arange(W), np.arange(H))
    rays = np.stack([(xs - K[0, 2]) / K[0, 0], (ys - K[1, 2]) / K[1, 1], np.ones((H, W))], -1)
    rays = rays @ nadir_rotation(yaw)  # camera -> world directions
    n = R[:, 2]
    lam = ((centre - C) @ n) / (rays @ n)
    uv = (C + rays * lam[..., None] - centre) @ R[:, :2]
    inside = (np.abs(uv[..., 0]) <= half_m) & (np.abs(uv[..., 1]) <= half_m)
    edge = inside & ((np.abs(uv[..., 0]) > half_m - 0.05) | (np.abs(uv[..., 1]) > half_m - 0.05))
    return inside, edge, xs, ys


def darkness(img, renderer, C, yaw, centre, R):
    """The helipad's darkness against the deck around it: its sum (DN px), its centroid
    (px) and the deck's level (DN)."""
    g = gray(img)
    inside, edge, xs, ys = deck_square_mask(renderer, C, yaw, centre, R, 0.58)
    deck = float(np.median(g[edge]))
    dark = np.clip(deck - g, 0, None) * inside
    return dark.sum(), np.array([(dark * xs).sum(), (dark * ys).sum()]) / dark.sum(), deck


@pytest.fixture(scope="module")
def pad_contrast(calm, calm_down):
    """The helipad's mean darkness per pixel of its area, per DN of deck level: measured
    2 m above the level deck, where its area is the camera model's projection of the
    documented square ((f side / 2 m)^2 px)."""
    centre, R = calm.helipad_pose(0.0)
    C = centre + np.array([0.06, -0.04, 2.0])
    img, _ = calm_down.render(0.0, C, 0.0, [0, 0, 0], np.random.default_rng(0))
    total, _, deck = darkness(img, calm_down, C, 0.0, centre, R)
    corners = centre + (R[:, :2] @ (np.array([[-1, 1], [1, 1], [1, -1], [-1, -1]]) / 2).T).T
    px = calm_down.camera.project((corners - C) @ nadir_rotation(0.0).T)
    return total / cv2.contourArea(px.astype(np.float32)) / deck


def helipad_darkness(img, renderer, C, yaw, centre, R, contrast):
    """Area (px) and centroid of the helipad's darkness against the deck around it."""
    total, centroid, deck = darkness(img, renderer, C, yaw, centre, R)
    return total / (contrast * deck), centroid


# ============================================================================ downward


@pytest.mark.parametrize("altitude", [30.0, 15.0, 4.0])
@pytest.mark.parametrize("yaw", [0.0, 0.7, 2.5])
def test_helipad_size_is_f_size_over_distance(calm, calm_down, pad_contrast, altitude, yaw):
    centre, R = calm.helipad_pose(0.0)
    C = centre + np.array([0.03 * altitude, -0.02 * altitude, altitude])
    img, truth = calm_down.render(0.0, C, yaw, [0, 0, 0], np.random.default_rng(0))
    f = calm_down.camera.focal_px
    area, _ = helipad_darkness(img, calm_down, C, yaw, centre, R, pad_contrast)
    side_px = math.sqrt(area)
    assert side_px == pytest.approx(f * PAD_SIDE_M / altitude, rel=0.02)
    assert truth.helipad_distance_m == pytest.approx(altitude)
    # the ring's outer radius: 0.45 of the side measured in the image, f r / Z in closed form
    assert truth.helipad_radius_px == pytest.approx(DOC_RING_OUTER * side_px, rel=0.02)
    assert truth.helipad_radius_px == pytest.approx(f * DOC_RING_OUTER * PAD_SIDE_M / altitude)


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.2])
def test_world_points_land_where_the_camera_model_puts_them(calm, calm_down, pad_contrast, yaw):
    cam = calm_down.camera
    centre, R = calm.helipad_pose(0.0)
    C = centre + np.array([1.5, -1.0, 15.0])
    img, truth = calm_down.render(0.0, C, yaw, [0, 0, 0], np.random.default_rng(0))
    # The helipad (symmetric: its darkness centroid is its centre).
    _, centroid = helipad_darkness(img, calm_down, C, yaw, centre, R, pad_contrast)
    predicted = cam.ground_to_pixel(centre[:2], altitude_m=15.0, position_enu=C[:2], yaw_rad=yaw)
    np.testing.assert_allclose(centroid, predicted[0], atol=0.15)
    np.testing.assert_allclose(truth.helipad_center_px, predicted[0], atol=1e-9)
    # A flat orange disc 6 m east, 2 m north, on the water: near the image's edge.
    disc = cam.ground_to_pixel([6.0, 2.0], altitude_m=C[2], position_enu=C[:2], yaw_rad=yaw)
    r_px = 0.5 * cam.focal_px / C[2]
    x0, y0 = (int(v - r_px - 8) for v in disc[0])
    window = img[y0 : y0 + int(2 * r_px + 16), x0 : x0 + int(2 * r_px + 16)].astype(int)
    orange = (window[..., 2] - window[..., 0]) > 30
    ys, xs = np.nonzero(orange)
    np.testing.assert_allclose([xs.mean() + x0, ys.mean() + y0], disc[0], atol=0.3)
    # Its diameter: f 2r / distance (to the pixel: a thresholded, shaded disc).
    assert 2 * math.sqrt(orange.sum() / math.pi) == pytest.approx(2 * r_px, abs=1.0)
    box = truth.decoy_boxes_px[0]
    assert box is not None and box[0] <= disc[0, 0] <= box[0] + box[2]
    assert truth.decoy_boxes_px[1] is None  # the ASV 60 m away is out of view


def deck_edge_offsets(img, cam, C, yaw, centre, R, edges):
    """Signed distances (px) from the camera model's projection of edges on the deck plane
    to the rendered 50 % crossing. ``edges``: ``(point, inner, outer)`` deck-frame (u, v)
    metres: a point of the edge and two points either side of it."""
    g = gray(img).astype(np.float32)

    def px(uv):
        P = centre + np.asarray(uv, dtype=np.float64) @ R[:, :2].T
        return cam.project((P - C) @ nadir_rotation(yaw).T)

    offsets = []
    for edge, inner, outer in edges:
        e, i, o = px([edge, inner, outer])
        normal = (o - i) / np.linalg.norm(o - i)
        steps = np.arange(-3.0, 3.0, 0.02)
        pts = (e[None, :] + steps[:, None] * normal[None, :]).astype(np.float32)
        prof = cv2.remap(
            g, pts[:, :1].reshape(1, -1), pts[:, 1:].reshape(1, -1), cv2.INTER_LINEAR
        ).ravel()
        lo, hi = (
            cv2.remap(g, *[np.float32([[c]]) for c in q], cv2.INTER_LINEAR)[0, 0] for q in (i, o)
        )
        rising = prof > (lo + hi) / 2 if hi > lo else prof < (lo + hi) / 2
        offsets.append(steps[np.argmax(rising)])
    return np.array(offsets)


def test_tilted_heaving_deck_is_the_exact_homography():
    # Sea state 4: the deck rolls, pitches and heaves. The edges of the helipad's square
    # (black inside, deck outside) and of its ring (white inside, black outside) sit where
    # the camera model (cv2.projectPoints) puts the documented pad on the tilted plane.
    world = world_of(surface={"sea_state": 4, "sun_elevation_deg": 30.0})
    down = DownCameraRenderer(world, noise=False)
    cam = down.camera
    half, ring = PAD_SIDE_M / 2, DOC_RING_OUTER * PAD_SIDE_M
    d = DOC_RING_WIDTH * PAD_SIDE_M / 2  # half a ring width: inside the ring, inside the margin
    edges = []
    for a in (-0.25, 0.0, 0.25):  # the square's four edges
        for n, t in (((1, 0), (0, 1)), ((-1, 0), (0, 1)), ((0, 1), (1, 0)), ((0, -1), (1, 0))):
            p = half * np.array(n) + a * np.array(t)
            edges.append((p, p - d * np.array(n), p + d * np.array(n)))
    for ang in np.radians(np.arange(0.0, 360.0, 45.0)):  # the ring's outer edge
        n = np.array([math.cos(ang), math.sin(ang)])
        edges.append((ring * n, (ring - d) * n, (ring + d) * n))
    for t, yaw in ((3.0, 0.0), (7.5, 0.7)):
        centre, R = world.helipad_pose(t)
        roll, pitch, heave = world.deck_motion(t)
        assert abs(heave) > 0.01 and max(abs(roll), abs(pitch)) > math.radians(1)
        C = centre + np.array([0.4, -0.3, 4.0])
        img, truth = down.render(t, C, yaw, [0, 0, 0], np.random.default_rng(0))
        offsets = deck_edge_offsets(img, cam, C, yaw, centre, R, edges)
        assert np.abs(offsets).max() < 0.35
        # The tilt shows: the level square's corners would be pixels away.
        square = np.array([[-1, 1], [1, 1], [1, -1], [-1, -1]]) * half
        heading = math.atan2(R[1, 0], R[0, 0])
        level = rotation_rpy(0.0, 0.0, heading)
        tilted_px, level_px = (
            cam.project(((centre + square @ M[:, :2].T) - C) @ nadir_rotation(yaw).T)
            for M in (R, level)
        )
        assert np.abs(tilted_px - level_px).max() > 1.0
        np.testing.assert_allclose(truth.helipad_corners_px, tilted_px, atol=1e-9)


def test_view_flags_and_boxes(calm, calm_down):
    centre, _ = calm.helipad_pose(0.0)
    rng = np.random.default_rng(0)
    _, t = calm_down.render(0.0, centre + np.array([0, 0, 30]), 0.0, [0, 0, 0], rng)
    assert t.helipad_in_view and t.helipad_fully_in_view
    x, y, w, h = t.target_box_px
    assert np.all(t.helipad_corners_px >= [x, y]) and np.all(t.helipad_corners_px <= [x + w, y + h])
    # 3 m long, 2 m wide hull at 30 m: its box is between 2 m and 3.6 m (its diagonal) wide.
    f = calm_down.camera.focal_px
    assert 2.0 * f / 29.5 <= max(w, h) <= 3.7 * f / 29.5
    # Helipad cut by the image's top edge (image top = east at yaw 0).
    half_height_m = 0.5 * 480 * 30.0 / f
    _, t = calm_down.render(0.0, centre + np.array([-half_height_m, 0, 30]), 0.0, [0, 0, 0], rng)
    assert t.helipad_in_view and not t.helipad_fully_in_view
    assert t.target_box_px[1] == 0
    _, t = calm_down.render(0.0, centre + np.array([40, 40, 30]), 0.0, [0, 0, 0], rng)
    assert not t.helipad_in_view and t.target_box_px is None


def test_motion_blur_along_the_image_velocity(calm):
    down = DownCameraRenderer(calm, noise=False)
    C = np.array([6.0, 2.0, 6.0])  # above the flat disc

    def moments(img):
        # Red minus blue is linear in the blur; the water's level is subtracted.
        m = img[..., 2].astype(float) - img[..., 0].astype(float)
        m = (m - np.median(m))[160:320, 240:400]
        ys, xs = np.mgrid[160:320, 240:400]
        cx, cy = (m * xs).sum() / m.sum(), (m * ys).sum() / m.sum()
        return ((m * (xs - cx) ** 2).sum() / m.sum(), (m * (ys - cy) ** 2).sum() / m.sum())

    rng = np.random.default_rng(0)
    still, _ = down.render(0.0, C, 0.0, [0, 0, 0], rng)
    # Yaw 0: east is the image's top; 20 m/s east for 4 ms at 6 m: a 7.8 px streak along y.
    moving, _ = down.render(0.0, C, 0.0, [20.0, 0, 0], rng)
    blur = 20.0 * down.shutter_s * down.camera.focal_px / C[2]
    (vx0, vy0), (vx1, vy1) = moments(still), moments(moving)
    assert vy1 - vy0 == pytest.approx(blur**2 / 12, rel=0.15)
    assert vx1 == pytest.approx(vx0, rel=0.03)
    # At 5 m/s and 30 m the streak is 0.4 px: no blur is applied.
    a, _ = down.render(0.0, [0, 0, 30], 0.0, [0, 0, 0], np.random.default_rng(1))
    b, _ = down.render(0.0, [0, 0, 30], 0.0, [5, 0, 0], np.random.default_rng(1))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("where", ["above the disc", "open water", "low over the deck"])
def test_motion_blur_by_layers_matches_blurring_the_whole_frame(calm, where):
    # The surface is blurred layer by layer (the fine layer, the colour layer at half
    # resolution by half the streak) and the bodies around them only: the frame is the
    # still frame blurred once along the streak, within a DN, and exactly that on the
    # bodies. With the bodies over more than a quarter of the frame the whole frame is
    # blurred at once: exactly the blurred still frame.
    down = DownCameraRenderer(calm, noise=False)
    centre, _ = calm.helipad_pose(0.0)
    C = {
        "above the disc": np.array([6.0, 2.0, 6.0]),
        "open water": np.array([30.0, -30.0, 6.0]),
        "low over the deck": centre + np.array([0.3, 0.2, 4.0]),
    }[where]
    yaw, v = 0.3, np.array([12.0, 5.0])
    rng = np.random.default_rng(0)
    still, _ = down.render(0.0, C, yaw, [0, 0, 0], rng)
    moving, truth = down.render(0.0, C, yaw, v, rng)
    streak = down.streak_px(v, yaw, C[2])
    # The ground's image velocity -(R_cam[:2, :2] v) f / z over the shutter time.
    image_v = -(nadir_rotation(yaw)[:2, :2] @ v) * down.camera.focal_px / C[2]
    np.testing.assert_allclose(streak, image_v * down.shutter_s, rtol=1e-12)
    assert np.hypot(*streak) == pytest.approx(13.0 * down.shutter_s * down.camera.focal_px / C[2])
    ref = cv2.filter2D(still, -1, line_kernel(streak))
    if where == "low over the deck":
        assert truth.target_box_px[2] * truth.target_box_px[3] > still.shape[0] * still.shape[1] / 4
        np.testing.assert_array_equal(moving, ref)
        return
    d = np.abs(moving.astype(int) - ref)
    assert d.max() <= 1 and d.mean() < 0.05
    if where == "above the disc":
        x, y, w, h = truth.decoy_boxes_px[0]
        np.testing.assert_array_equal(moving[y : y + h, x : x + w], ref[y : y + h, x : x + w])
    else:
        assert truth.target_box_px is None and truth.decoy_boxes_px == (None, None)


def test_exposure_scales_brightness_before_saturation(calm, calm_down):
    C = [30.0, 30.0, 30.0]
    a, _ = calm_down.render(0.0, C, 0.0, [0, 0, 0], np.random.default_rng(0))
    b, _ = calm_down.render(0.0, C, 0.0, [0, 0, 0], np.random.default_rng(0), exposure=2.0)
    assert b.mean() / a.mean() == pytest.approx(2.0, rel=0.03)
    c, _ = calm_down.render(0.0, C, 0.0, [0, 0, 0], np.random.default_rng(0), exposure=8.0)
    assert (c == 255).mean() > 0.3  # over-exposed: saturated


def test_sea_states_waves_and_whitecaps():
    stds, covers = [], []
    for state in range(6):
        world = world_of(seed=1, surface={"sea_state": state, "sun_elevation_deg": 15.0})
        down = DownCameraRenderer(world, noise=False)
        img, _ = down.render(0.0, [200, 100, 50], 0.3, [0, 0, 0], np.random.default_rng(0))
        stds.append(gray(img).std())
        # whitecaps come and go: their cover averaged over a period (10 s)
        cover = [
            (down.render(t, [200, 100, 50], 0.3, [0, 0, 0], None)[0].min(axis=2) > 150).mean()
            for t in np.arange(0.0, 10.0, 0.5)
        ]
        covers.append(float(np.mean(cover)))
    assert np.all(np.diff(stds) > 0)  # rougher sea, more texture
    assert covers[0] == covers[1] == 0.0
    expected = sea_state_params(5).whitecap_fraction
    assert 0.6 * expected < covers[5] < 1.5 * expected  # Monahan's whitecap cover


def test_waves_move_at_their_phase_speed():
    world = world_of(surface={"sea_state": 2, "sun_elevation_deg": 15.0})
    down = DownCameraRenderer(world, noise=False)
    C = [200.0, 100.0, 30.0]
    a, _ = down.render(0.0, C, 0.0, [0, 0, 0], np.random.default_rng(0))
    b, _ = down.render(0.5, C, 0.0, [0, 0, 0], np.random.default_rng(0))
    shift, response = cv2.phaseCorrelate(
        gray(a), gray(b), cv2.createHanningWindow((640, 480), cv2.CV_64F)
    )
    # Short waves of 2.1 m (15 % of the 14 m peak) travel at sqrt(g lambda / 2 pi) = 1.8 m/s
    # downwind (east), i.e. up the image at yaw 0.
    speed = math.sqrt(9.81 * 0.15 * sea_state_params(2).peak_wavelength_m / (2 * math.pi))
    expected = -speed * 0.5 * down.camera.focal_px / 30.0
    assert response > 0.5
    assert shift == pytest.approx((0.0, expected), abs=0.5)


def test_glint_sits_at_the_sun_s_mirror_point():
    # Sun 80 deg up in the east, calm sea: its mirror image is 10 deg east of the nadir.
    world = world_of(surface={"sea_state": 0, "sun_elevation_deg": 80.0, "sun_azimuth_deg": 90.0})
    cam = downward_camera()
    C = np.array([200.0, 100.0, 30.0])
    off = C[2] * math.tan(math.radians(10.0))
    for yaw in (0.0, math.pi / 2):
        rng = np.random.default_rng(0)
        lit = DownCameraRenderer(world, noise=False, glint_gain=0.01).render(
            0, C, yaw, [0] * 3, rng
        )
        dark = DownCameraRenderer(world, noise=False, glint_gain=0.0).render(
            0, C, yaw, [0] * 3, rng
        )
        g = np.clip(gray(lit[0]) - gray(dark[0]), 0, None)
        ys, xs = np.mgrid[0:480, 0:640]
        centroid = [(g * xs).sum() / g.sum(), (g * ys).sum() / g.sum()]
        mirror = cam.ground_to_pixel(
            [C[0] + off, C[1]], altitude_m=C[2], position_enu=C[:2], yaw_rad=yaw
        )
        np.testing.assert_allclose(centroid, mirror[0], atol=12.0)
    # With the sun 20 deg up its mirror point is 70 deg off the nadir: no glint in view.
    low = world_of(surface={"sea_state": 0, "sun_elevation_deg": 20.0})
    frames = [
        DownCameraRenderer(low, noise=False, glint_gain=gain).render(0, C, 0.0, [0] * 3, rng)[0]
        for gain in (1.0, 0.0)
    ]
    np.testing.assert_array_equal(*frames)


def test_grass_patches_and_no_glint():
    def dark_fraction(density):
        world = world_of(surface={"kind": "grass", "patches_per_100m2": density})
        img, _ = DownCameraRenderer(world, noise=False).render(
            0.0, [200, 100, 30], 0.0, [0, 0, 0], np.random.default_rng(0)
        )
        return (gray(img) < 60).mean()

    assert dark_fraction(0.0) < 0.005
    # 5 clumps of ~1.3 m across per 100 m^2 cover a few percent of the ground.
    assert 0.02 < dark_fraction(5.0) < 0.10
    grass = world_of(surface={"kind": "grass", "sun_elevation_deg": 90.0})  # sun at the zenith
    frames = [
        DownCameraRenderer(grass, noise=False, glint_gain=gain).render(
            0.0, [200, 100, 30], 0.0, [0, 0, 0], np.random.default_rng(0)
        )[0]
        for gain in (1.0, 0.0)
    ]
    np.testing.assert_array_equal(*frames)  # grass does not mirror the sun


def test_distorted_camera_puts_the_helipad_where_project_does(calm):
    base = downward_camera()
    cam = PinholeCamera(K=base.K, width=640, height=480, dist=[-0.12, 0.02, 0.0, 0.0, 0.0])
    down = DownCameraRenderer(calm, cam, noise=False)
    centre, _ = calm.helipad_pose(0.0)
    C = centre + np.array([4.0, 3.0, 15.0])  # the helipad far off-axis, where distortion is strong
    img, truth = down.render(0.0, C, 0.4, [0, 0, 0], np.random.default_rng(0))
    ideal = downward_camera().ground_to_pixel(
        centre[:2], altitude_m=15, position_enu=C[:2], yaw_rad=0.4
    )
    assert np.hypot(*(np.array(truth.helipad_center_px) - ideal[0])) > 2  # distortion shows
    g = gray(img)
    cx, cy = (round(v) for v in truth.helipad_center_px)
    r = 20  # about 0.55 m: on the pad and the deck around it, not the equipment
    roi = g[cy - r : cy + r + 1, cx - r : cx + r + 1]
    dark = np.clip(np.median(roi) - roi, 0, None) * (roi < 150)
    ys, xs = np.mgrid[cy - r : cy + r + 1, cx - r : cx + r + 1]
    centroid = [(dark * xs).sum() / dark.sum(), (dark * ys).sum() / dark.sum()]
    np.testing.assert_allclose(centroid, truth.helipad_center_px, atol=0.5)


def test_uav_in_the_water_sees_nothing(calm, calm_down):
    img, truth = calm_down.render(0.0, [5, 5, 0.0], 0.0, [0, 0, 0], np.random.default_rng(0))
    assert img.max() < 40 and truth.helipad_center_px is None and not truth.helipad_in_view


def test_bad_arguments(calm, calm_down):
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"position_enu must be 3 finite numbers, got \[1, 2\]"):
        calm_down.render(0.0, [1, 2], 0.0, [0, 0, 0], rng)
    with pytest.raises(ValueError, match=r"exposure must be a finite number > 0, got 0.0"):
        calm_down.render(0.0, [1, 2, 3], 0.0, [0, 0, 0], rng, exposure=0.0)
    with pytest.raises(ValueError, match=r"camera must be a PinholeCamera, got FisheyeCamera"):
        DownCameraRenderer(calm, UpCameraRenderer(calm, marker_size_m=0.3).camera)
    with pytest.raises(ValueError, match=r"marker_id must be in 0\.\.49, got 50"):
        UpCameraRenderer(calm, marker_size_m=0.3, marker_id=50)


# ============================================================================ upward


@pytest.fixture(scope="module")
def up(calm):
    return UpCameraRenderer(calm, marker_size_m=0.3, noise=False)


def marker_edges(renderer, uav, rpy, t=0.0, world=None):
    """Signed distances (px) from each marker edge's true position to the rendered 50 %
    crossing between the black border and the white quiet zone, at 3 points per edge."""
    world = world or renderer.world
    img, truth = renderer.render(t, uav, rpy, np.random.default_rng(0))
    g = gray(img).astype(np.float32)
    cam_pos, R_deck = world.helipad_pose(t)
    R_cw = CAM_FROM_DECK @ R_deck.T
    R_bw = rotation_rpy(*rpy)
    ax, ay = R_cw @ R_bw[:, 0], R_cw @ -R_bw[:, 1]
    p0 = R_cw @ (np.asarray(uav) - cam_pos)
    s = renderer.marker_size_m / 2
    cell = renderer.marker_size_m / 6

    def px(u, v):
        return renderer.camera.project(p0 + np.outer(u, ax) + np.outer(v, ay))

    offsets = []
    for du, dv in ((0, 1), (1, 0), (0, -1), (-1, 0)):  # top, right, bottom, left edges
        for a in (-0.5, 0.0, 0.5):
            edge = np.array([du, dv]) * s + a * s * np.array([abs(dv), abs(du)])
            inner = edge - np.array([du, dv]) * cell / 2  # centre of the black border cell
            outer = edge + np.array([du, dv]) * cell / 2  # centre of the white quiet zone
            e, i, o = px(*np.array([edge, inner, outer]).T)
            normal = (o - i) / np.linalg.norm(o - i)
            steps = np.arange(-3.0, 3.0, 0.02)
            pts = (e[None, :] + steps[:, None] * normal[None, :]).astype(np.float32)
            prof = cv2.remap(
                g, pts[:, :1].reshape(1, -1), pts[:, 1:].reshape(1, -1), cv2.INTER_LINEAR
            ).ravel()
            lo = cv2.remap(g, *[np.float32([[c]]) for c in i], cv2.INTER_LINEAR)[0, 0]
            hi = cv2.remap(g, *[np.float32([[c]]) for c in o], cv2.INTER_LINEAR)[0, 0]
            crossing = steps[np.argmax(prof > (lo + hi) / 2)]
            offsets.append(crossing)
    return np.array(offsets), truth, img


@pytest.mark.parametrize(
    ("offset", "rpy"),
    [
        ((0.0, 0.0, 1.0), (0.0, 0.0, 0.3)),
        ((0.4, -0.2, 2.0), (0.12, -0.05, 2.0)),
        ((-0.3, 0.5, 3.0), (-0.05, 0.1, -1.2)),
        ((1.0, 0.6, 1.5), (0.2, 0.1, 0.8)),  # far off-axis: strong fisheye distortion
    ],
)
def test_marker_edges_are_where_the_fisheye_projects_them(calm, up, offset, rpy):
    centre, _ = calm.helipad_pose(0.0)
    offsets, truth, _ = marker_edges(up, centre + offset, rpy)
    assert truth.marker_visible
    assert np.abs(offsets).max() < 0.3  # the rendered edges, within 0.3 px of the model


@pytest.mark.parametrize(
    ("offset", "rpy", "marker_id"),
    [
        ((0.0, 0.0, 1.0), (0.0, 0.0, 0.3), 0),
        ((0.4, -0.2, 2.0), (0.12, -0.05, 2.0), 0),
        ((0.2, 0.3, 3.0), (-0.05, 0.05, -1.2), 7),
    ],
)
def test_aruco_finds_the_marker_at_its_projected_corners(calm, offset, rpy, marker_id):
    up = UpCameraRenderer(calm, marker_size_m=0.3, marker_id=marker_id)  # with sensor noise
    centre, _ = calm.helipad_pose(0.0)
    img, truth = up.render(0.0, centre + offset, rpy, np.random.default_rng(1))
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), params
    )
    corners, ids, _ = detector.detectMarkers(img)
    assert ids is not None and ids.ravel().tolist() == [marker_id]
    # Its corners are those cv2.fisheye.projectPoints (FisheyeCamera.project) gives the true
    # corners, to the detector's precision (the rendering itself: the edge test above).
    atol = 0.5 if offset[2] <= 2.0 else 1.5
    np.testing.assert_allclose(corners[0].reshape(4, 2), truth.marker_corners_px, atol=atol)


@pytest.mark.parametrize(
    ("offset", "rpy"),
    [
        ((0.2, -0.1, 1.0), (0.03, -0.05, 0.4)),
        ((0.0, 0.0, 0.4), (0.0, 0.0, 0.0)),  # close: the lattice is too coarse, exact maps
        ((1.0, 0.6, 1.5), (0.2, 0.1, 0.8)),  # far off-axis: strong fisheye distortion
        ((-0.3, 0.5, 3.0), (-0.05, 0.1, -1.2)),
    ],
)
def test_marker_texel_maps_between_lattice_nodes_match_the_exact_ones(calm, up, offset, rpy):
    # The underside's texel maps are exact on a lattice and bilinear in between (within
    # 0.03 texel); with a negative tolerance every pixel's map is exact. 0.03 texel across
    # the marker's black-white edge (221 DN a texel) is at most 7 DN, on a few pixels.
    centre, _ = calm.helipad_pose(0.0)
    uav = centre + np.array(offset)
    fast, truth = up.render(0.0, uav, rpy, np.random.default_rng(0))
    exact_up = UpCameraRenderer(calm, marker_size_m=0.3, noise=False, map_tol_texels=-1.0)
    exact, truth_exact = exact_up.render(0.0, uav, rpy, np.random.default_rng(0))
    diff = np.abs(fast.astype(int) - exact.astype(int))
    assert diff.max() <= 8 and (diff > 2).mean() < 1e-3
    np.testing.assert_array_equal(truth.marker_corners_px, truth_exact.marker_corners_px)


def test_deck_motion_moves_the_upward_camera():
    # Tilt and heave the deck: a UAV placed at the same deck-relative pose looks the same.
    rough = world_of(surface={"sea_state": 4})
    up = UpCameraRenderer(rough, marker_size_m=0.3, noise=False)
    rel = np.array([0.3, -0.2, 2.0])
    seen = []
    for t in (0.0, 4.0):
        centre, R = rough.helipad_pose(t)
        body = R @ rotation_rpy(0.05, -0.02, 0.4)
        rpy = (
            math.atan2(body[2, 1], body[2, 2]),
            -math.asin(body[2, 0]),
            math.atan2(body[1, 0], body[0, 0]),
        )
        offsets, truth, _ = marker_edges(up, centre + R @ rel, rpy, t=t)
        assert np.abs(offsets).max() < 0.3
        seen.append(truth.marker_corners_px)
    np.testing.assert_allclose(seen[0], seen[1], atol=1e-6)
    assert not np.allclose(rough.helipad_pose(0.0)[1], rough.helipad_pose(4.0)[1])


def test_sun_beside_the_uav_washes_out_the_marker():
    # Sun 60 deg up in the south. The UAV 2 m from the camera, heading south (its arms
    # at +-30 deg off its nose), seen 9 deg north of the sun: the sun shines into the lens
    # just beside the marker's plate (8.2 deg wide), between two arms. Its veiling glare
    # lifts the marker's blacks.
    world = world_of(surface={"sea_state": 0, "sun_elevation_deg": 60.0, "sun_azimuth_deg": 180.0})
    up = UpCameraRenderer(world, marker_size_m=0.3, noise=False)
    cam, _ = world.helipad_pose(0.0)
    sun = world.sun_direction_enu
    north_of_sun = np.cross(sun, [1.0, 0.0, 0.0])  # up the sky, towards the north

    def michelson(angle_deg):
        a = math.radians(angle_deg)
        uav = cam + 2.0 * (math.cos(a) * sun + math.sin(a) * north_of_sun)
        img, truth = up.render(0.0, uav, (0.0, 0.0, -math.pi / 2), np.random.default_rng(0))
        assert truth.marker_visible
        g = gray(img)
        inside = np.zeros(g.shape, np.uint8)
        cv2.fillConvexPoly(inside, np.round(truth.marker_corners_px).astype(np.int32), 1)
        inner = cv2.erode(inside, np.ones((5, 5), np.uint8)).astype(bool)
        black, white = np.percentile(g[inner], [10, 90])
        return (white - black) / (white + black)

    beside, behind, away = michelson(9.0), michelson(0.0), michelson(80.0)
    assert beside < 0.65 * away  # washed out
    assert beside < behind < away  # the UAV shading the lens helps, but the sky still glares


def test_occluded_marker_is_not_found_and_covered_camera_is_dark(calm):
    up = UpCameraRenderer(calm, marker_size_m=0.3)
    centre, _ = calm.helipad_pose(0.0)
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    img, truth = up.render(
        0.0, centre + np.array([0, 0, 1.5]), (0, 0, 0), np.random.default_rng(0), occluded=True
    )
    assert not truth.marker_visible and truth.marker_corners_px is not None
    ids = detector.detectMarkers(img)[1]
    assert ids is None or len(ids) == 0
    img, truth = up.render(
        0.0, centre + np.array([0, 0, 0.02]), (0, 0, 0), np.random.default_rng(0)
    )
    assert img.mean() < 20 and not truth.marker_visible


# ============================================================================ determinism


def test_same_seed_same_frames_different_seed_different_frames():
    sc = load_scenario("quick")

    def frames(world_seed, render_seed):
        world = World(sc, np.random.default_rng(world_seed))
        rng = np.random.default_rng(render_seed)
        centre, _ = world.helipad_pose(12.0)
        down, _ = DownCameraRenderer(world).render(
            12.0, centre + np.array([1, 1, 20]), 0.5, [1, 0, 0], rng
        )
        up, _ = UpCameraRenderer(world, marker_size_m=0.3).render(
            12.0, centre + np.array([0.1, 0, 2]), (0.02, 0.01, 0.3), rng
        )
        return down, up

    a, b = frames(3, 4), frames(3, 4)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    c = frames(5, 4)  # another world: other textures, other deck motion
    assert not np.array_equal(a[0], c[0]) and not np.array_equal(a[1], c[1])
    d = frames(3, 6)  # the same world, other sensor noise
    assert not np.array_equal(a[0], d[0])
    assert np.abs(a[0].astype(int) - d[0].astype(int)).mean() < 4


def test_appearance_is_built_once_per_world(calm):
    assert scene_appearance(calm) is scene_appearance(calm)
    assert DownCameraRenderer(calm).appearance is scene_appearance(calm)


# ============================================================================ previews


def test_save_preview_writes_pngs(tmp_path):
    paths = save_preview(
        "quick", tmp_path / "a", seed=2, altitudes_m=(30.0, 4.0), up_heights_m=(2.0,)
    )
    names = sorted(p.name for p in paths)
    assert names == ["down_30m.png", "down_4m.png", "down_decoy0_30m.png", "up_2m.png"]
    for p in paths:
        img = cv2.imread(str(p))
        assert img.shape == (480, 640, 3) and img.std() > 5


def test_whitecaps_last_seconds_and_break_elsewhere():
    """Whitecap foam (sea state 3) holds for a second or two, is gone a period later, and
    its time-averaged cover is Monahan's within a factor of two."""
    world = world_of(surface={"sea_state": 3, "sun_elevation_deg": 25.0})
    down = DownCameraRenderer(world, noise=False)
    caps = down.appearance.whitecaps
    assert caps

    def foam(t, xy):
        frames = []
        for layers in (caps, []):
            down.appearance.whitecaps = layers
            img, _ = down.render(t, (*xy, 30.0), 0.0, (0.0, 0.0), None)
            frames.append(img.astype(np.int16))
        down.appearance.whitecaps = caps
        return (frames[0] - frames[1]).max(axis=2) > 25

    def iou(a, b):
        return (a & b).sum() / max(1, (a | b).sum())

    ious_short, ious_period = [], []
    for xy in ((200.0, 100.0), (600.0, -300.0), (-100.0, 50.0)):
        now = foam(101.0, xy)
        assert now.mean() > 0.001
        ious_short.append(iou(now, foam(101.3, xy)))
        ious_period.append(iou(now, foam(111.0, xy)))
    assert min(ious_short) > 0.8
    assert max(ious_period) < 0.1
    cover = np.mean([foam(100.0 + 0.5 * k, (500.0 + 3.7 * k, 300.0)).mean() for k in range(40)])
    assert 0.5 < cover / world.sea.whitecap_fraction < 2.0
