import math

import numpy as np
import pytest

from saliency_landing.camera import (
    FisheyeCamera,
    PinholeCamera,
    downward_camera,
    nadir_rotation,
    upward_camera,
    zenith_rotation,
)


def test_downward_camera_is_the_papers():
    cam = downward_camera()
    assert (cam.width, cam.height) == (640, 480)
    # 69 deg diagonal over an 800 px diagonal: f = 400 / tan(34.5 deg) = 582.0 px.
    assert cam.focal_px == pytest.approx(400 / math.tan(math.radians(34.5)), rel=1e-12)
    assert cam.focal_px == pytest.approx(582.0, abs=0.5)
    assert cam.center_px == (319.5, 239.5)


def test_footprint_and_apparent_size_at_the_search_altitude():
    cam = downward_camera()
    w, h = cam.footprint_m(30.0)
    # About 33 m x 25 m from the search altitude of 30 m, hence the 30 m grid cells.
    assert w == pytest.approx(640 * 30 / cam.focal_px) and w == pytest.approx(33.0, abs=0.1)
    assert h == pytest.approx(480 * 30 / cam.focal_px) and h == pytest.approx(24.7, abs=0.1)
    # The 1 m helipad: ~19 px at 30 m, ~39 px at 15 m, ~145 px at 4 m.
    assert cam.size_px(1.0, 30.0) == pytest.approx(19.4, abs=0.05)
    assert cam.size_px(1.0, 4.0) == pytest.approx(145.5, abs=0.05)


def test_nadir_image_top_is_the_heading_and_x_is_to_its_right():
    cam = downward_camera()
    for yaw in (0.0, 0.7, math.pi / 2, -2.0):
        heading = np.array([math.cos(yaw), math.sin(yaw)])
        right = np.array([math.sin(yaw), -math.cos(yaw)])  # heading turned clockwise
        origin = np.array([5.0, -3.0])
        px = cam.ground_to_pixel(
            np.stack([origin + 10 * heading, origin + 10 * right]),
            altitude_m=20.0,
            position_enu=(5.0, -3.0),
            yaw_rad=yaw,
        )
        f = cam.focal_px
        np.testing.assert_allclose(px[0], [319.5, 239.5 - f * 10 / 20], atol=1e-9)
        np.testing.assert_allclose(px[1], [319.5 + f * 10 / 20, 239.5], atol=1e-9)


def test_ground_pixel_round_trip():
    cam = downward_camera()
    rng = np.random.default_rng(0)
    for _ in range(20):
        pts = rng.uniform(-30, 30, (50, 2))
        kw = dict(
            altitude_m=rng.uniform(2, 40),
            position_enu=tuple(rng.uniform(-100, 100, 2)),
            yaw_rad=rng.uniform(-math.pi, math.pi),
        )
        back = cam.pixel_to_ground(cam.ground_to_pixel(pts, **kw), **kw)
        np.testing.assert_allclose(back, pts, atol=1e-9)


def test_ground_to_pixel_agrees_with_project_through_nadir_rotation():
    cam = downward_camera()
    rng = np.random.default_rng(1)
    for _ in range(10):
        yaw = rng.uniform(-math.pi, math.pi)
        centre = np.array([*rng.uniform(-50, 50, 2), rng.uniform(3, 40)])
        ground = centre[:2] + rng.uniform(-10, 10, (30, 2))
        world = np.c_[ground, np.zeros(len(ground))]
        in_cam = (world - centre) @ nadir_rotation(yaw).T
        assert np.all(in_cam[:, 2] > 0)
        np.testing.assert_allclose(
            cam.project(in_cam),
            cam.ground_to_pixel(ground, altitude_m=centre[2], position_enu=centre[:2], yaw_rad=yaw),
            atol=1e-6,
        )


def test_rotations_are_proper():
    for a in (0.0, 1.0, -2.5):
        for R in (nadir_rotation(a), zenith_rotation(a)):
            np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
            assert np.linalg.det(R) == pytest.approx(1.0)


def test_zenith_camera_sees_the_bow_at_the_top_and_the_zenith_at_the_centre():
    cam = upward_camera()
    heading = 0.9
    R = zenith_rotation(heading)
    up = R @ np.array([0.0, 0.0, 5.0])
    bow = R @ np.array([math.cos(heading), math.sin(heading), 5.0])
    port = R @ np.array([-math.sin(heading), math.cos(heading), 5.0])
    np.testing.assert_allclose(cam.project(up)[0], cam.K[:2, 2], atol=1e-9)
    u, v = cam.project(bow)[0]
    assert v < cam.K[1, 2] - 50 and abs(u - cam.K[0, 2]) < 1e-6
    u, v = cam.project(port)[0]
    assert u > cam.K[0, 2] + 50 and abs(v - cam.K[1, 2]) < 1e-6


def test_fisheye_spans_the_stated_horizontal_field_of_view():
    cam = upward_camera()
    assert isinstance(cam, FisheyeCamera)
    theta = math.radians(60)
    edge = cam.project([[math.sin(theta), 0.0, math.cos(theta)]])[0]
    assert edge[0] == pytest.approx(cam.K[0, 2] + 320, abs=1e-6)
    # Vertically: the top edge, 239.5 px above the centre, is theta_d = 239.5 / f; invert
    # theta_d = theta (1 + k1 theta^2 + k2 theta^4) by bisection (D = (-0.02, 0.003, 0, 0)).
    lo, hi = 0.0, math.pi / 2
    for _ in range(60):
        mid = (lo + hi) / 2
        below = mid * (1 - 0.02 * mid**2 + 0.003 * mid**4) < 239.5 / cam.focal_px
        lo, hi = (mid, hi) if below else (lo, mid)
    assert cam.vertical_fov_deg == pytest.approx(2 * math.degrees(lo), abs=1e-4)
    assert 80 < cam.vertical_fov_deg < 100  # far beyond the paper's 71 deg (module docstring)


def test_fisheye_project_undistort_round_trip():
    cam = upward_camera()
    rng = np.random.default_rng(2)
    # Directions up to 58 deg off-axis.
    theta = rng.uniform(0, math.radians(58), 200)
    phi = rng.uniform(-math.pi, math.pi, 200)
    rays = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], 1)
    pts = rays * rng.uniform(0.5, 5, (200, 1))
    normalised = cam.undistort_points(cam.project(pts))
    np.testing.assert_allclose(normalised, pts[:, :2] / pts[:, 2:], atol=1e-6)


def test_pinhole_distortion_round_trip():
    K = [[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]]
    cam = PinholeCamera(K=K, width=640, height=480, dist=[-0.2, 0.05, 0.001, -0.001, 0.0])
    rng = np.random.default_rng(3)
    pts = np.c_[rng.uniform(-0.4, 0.4, (100, 2)), np.ones(100)]
    np.testing.assert_allclose(cam.undistort_points(cam.project(pts)), pts[:, :2], atol=1e-6)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: downward_camera().footprint_m(0.0),
            "altitude_m must be a finite number > 0, got 0.0",
        ),
        (
            lambda: downward_camera().size_px(1.0, float("nan")),
            "altitude_m must be a finite number > 0, got nan",
        ),
        (
            lambda: downward_camera().pixel_to_ground([[1.0, 2.0]], altitude_m=-3.0),
            "altitude_m must be a finite number > 0, got -3.0",
        ),
        (
            lambda: downward_camera().project([[1.0, 2.0]]),
            "points_cam must have shape (N, 3), got (1, 2)",
        ),
        (
            lambda: downward_camera().ground_to_pixel([[1.0, float("inf")]], altitude_m=3.0),
            "points_enu must be finite, got [[1.0, inf]]",
        ),
        (
            lambda: PinholeCamera.from_fov(640, 480, 180),
            "diagonal_fov_deg must be in (0, 180), got 180",
        ),
        (
            lambda: PinholeCamera(K=np.eye(2), width=640, height=480),
            "K must be a finite 3x3 intrinsic matrix",
        ),
        (
            lambda: FisheyeCamera(K=np.eye(3), D=[0.1, 0.2], width=640, height=480),
            "D must hold 4 finite fisheye coefficients, got [0.1, 0.2]",
        ),
        (
            lambda: FisheyeCamera.from_fov(horizontal_fov_deg=-5),
            "horizontal_fov_deg must be in (0, 180), got -5",
        ),
    ],
)
def test_bad_inputs_name_the_argument_and_value(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert str(info.value).startswith(message)
