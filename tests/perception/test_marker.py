import math

import cv2
import numpy as np
import pytest

from saliency_landing.camera import downward_camera, upward_camera
from saliency_landing.config import MarkerParams
from saliency_landing.perception import MarkerPose, MarkerPoseEstimator
from saliency_landing.perception.marker import marker_object_points

from . import scenes

SIZE_M = 0.3


def rotation_error_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip((np.trace(a @ b.T) - 1) / 2, -1, 1)))


def random_pose(rng: np.random.Generator, distance_m: float, max_off_axis_deg: float):
    """The UAV's marker facing down at the deck camera: tilted up to 25 deg, any yaw."""
    axis = rng.normal(size=3)
    tilt, _ = cv2.Rodrigues(axis / np.linalg.norm(axis) * math.radians(rng.uniform(3, 25)))
    yaw = rng.uniform(-math.pi, math.pi)
    rz = np.array(
        [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    )
    R = tilt @ rz @ np.diag([1.0, -1.0, -1.0])  # marker z (out of its face) points at the camera
    off, az = math.radians(rng.uniform(0, max_off_axis_deg)), rng.uniform(-math.pi, math.pi)
    t = distance_m * np.array(
        [math.sin(off) * math.cos(az), math.sin(off) * math.sin(az), math.cos(off)]
    )
    return R, t


def pose_errors(camera, max_off_axis_deg, n=24, seed=0, **kw):
    estimator = MarkerPoseEstimator(camera, SIZE_M, **kw)
    rng = np.random.default_rng(seed)
    pos, rot = [], []
    for _ in range(n):
        R, t = random_pose(rng, rng.uniform(1.0, 3.0), max_off_axis_deg)
        img = scenes.render_marker(camera, R, t, marker_size_m=SIZE_M)
        img = np.clip(img + rng.normal(0, 2.0, img.shape), 0, 255).astype(np.uint8)
        pose = estimator.estimate(img)
        assert isinstance(pose, MarkerPose)
        assert pose.marker_id == 7 and pose.reprojection_error_px < 1.0
        pos.append(float(np.linalg.norm(pose.position_m - t)))
        rot.append(rotation_error_deg(pose.rotation, R))
    return np.array(pos), np.array(rot)


def test_pose_through_the_wide_angle_deck_camera_within_1_cm_and_1_deg():
    pos, rot = pose_errors(upward_camera(), max_off_axis_deg=30)
    assert np.median(pos) < 0.01 and np.median(rot) < 1.0
    assert pos.max() < 0.03 and rot.max() < 3.0


def test_pose_through_a_pinhole_camera():
    pos, rot = pose_errors(downward_camera(), max_off_axis_deg=8, n=6, seed=1)
    assert np.median(pos) < 0.01 and np.median(rot) < 1.0


def test_aruco_corners_alone_are_within_the_requirement_too():
    pos, rot = pose_errors(
        upward_camera(), 30, n=12, seed=2, params=MarkerParams(edge_refinement=False)
    )
    assert np.median(pos) < 0.02 and np.median(rot) < 1.5


def test_rotation_and_position_conventions():
    cam = upward_camera()
    R = np.diag([1.0, -1.0, -1.0])
    t = np.array([0.2, -0.1, 2.0])
    pose = MarkerPoseEstimator(cam, SIZE_M).estimate(
        scenes.render_marker(cam, R, t, marker_size_m=SIZE_M)
    )
    np.testing.assert_allclose(pose.position_m, t, atol=0.005)
    np.testing.assert_allclose(pose.rotation, R, atol=0.01)
    np.testing.assert_allclose(cv2.Rodrigues(pose.rvec)[0], pose.rotation, atol=1e-9)
    # Corners come in ArUco's order TL, TR, BR, BL of the object model.
    expected = cam.project(marker_object_points(SIZE_M) @ R.T + t)
    np.testing.assert_allclose(pose.corners_px, expected, atol=0.5)


def test_bgr_frames_the_marker_id_filter_and_no_marker():
    cam = upward_camera()
    R, t = np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 1.5])
    grey = scenes.render_marker(cam, R, t, marker_size_m=SIZE_M, marker_id=3)
    bgr = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    assert MarkerPoseEstimator(cam, SIZE_M).estimate(bgr).marker_id == 3
    assert MarkerPoseEstimator(cam, SIZE_M, params=MarkerParams(marker_id=4)).estimate(bgr) is None
    assert MarkerPoseEstimator(cam, SIZE_M).estimate(np.full((480, 640), 170, np.uint8)) is None


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"marker_size_m": 0.0}, "marker_size_m must be a finite number > 0, got 0.0"),
        (
            {"dictionary": "DICT_9X9_1"},
            "dictionary = 'DICT_9X9_1': not a cv2.aruco predefined dictionary",
        ),
        ({"camera": "cam"}, "camera must be a PinholeCamera or FisheyeCamera, got str"),
    ],
)
def test_constructor_rejects_bad_arguments(kwargs, message):
    args = {"camera": upward_camera(), "marker_size_m": SIZE_M, **kwargs}
    with pytest.raises(ValueError) as info:
        MarkerPoseEstimator(**args)
    assert str(info.value) == message


def test_estimate_rejects_a_bad_image():
    with pytest.raises(ValueError) as info:
        MarkerPoseEstimator(upward_camera(), SIZE_M).estimate(np.zeros((48, 64), np.float32))
    assert str(info.value) == (
        "image must be an HxWx3 BGR or HxW grey uint8 array, got shape (48, 64) dtype float32"
    )
