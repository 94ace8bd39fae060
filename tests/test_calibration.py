"""Calibration files: OpenCV FileStorage / ROS camera_info in, the project's camera models out."""

import json
import re

import cv2
import numpy as np
import pytest

from saliency_landing.calibration import load_calibration, save_calibration
from saliency_landing.camera import FisheyeCamera, PinholeCamera, downward_camera, upward_camera
from saliency_landing.errors import ConfigError

W, H = 640, 480

#: A 9x6-corner chessboard of 4 cm squares (N, 3) m, centred on its origin, z = 0.
_BOARD = np.zeros((54, 3))
_BOARD[:, :2] = (np.mgrid[0:9, 0:6].T.reshape(-1, 2) - (4.0, 2.5)) * 0.04

#: Board poses (rvec rad, tvec m) of the synthetic calibration views.
_VIEWS = [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.45)),
    ((0.4, 0.1, 0.0), (0.08, 0.0, 0.45)),
    ((-0.4, 0.2, 0.1), (-0.08, 0.03, 0.45)),
    ((0.1, 0.5, -0.1), (0.0, 0.06, 0.4)),
    ((0.2, -0.5, 0.2), (0.1, -0.05, 0.45)),
    ((-0.3, -0.3, 0.3), (-0.1, -0.05, 0.5)),
]


def _check_points() -> np.ndarray:
    """3-D camera-frame test points (N, 3) m, up to ~45 deg off the axis, 1-6 m away."""
    xs, ys = np.meshgrid(np.linspace(-0.9, 0.9, 7), np.linspace(-0.7, 0.7, 5))
    rays = np.stack([xs.ravel(), ys.ravel(), np.ones(xs.size)], axis=1)
    return rays * np.linspace(1.0, 6.0, rays.shape[0])[:, None]


def _views(project, distance_scale: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Object and image corners of each view (tvec times ``distance_scale``) via ``project``."""
    objs, imgs = [], []
    for rvec, tvec in _VIEWS:
        img = project(
            _BOARD.reshape(-1, 1, 3), np.array(rvec), distance_scale * np.array(tvec)
        ).reshape(-1, 2)
        assert np.all((img >= 0) & (img < (W, H))), "a view leaves the image"
        objs.append(_BOARD.reshape(-1, 1, 3).copy())
        imgs.append(img.reshape(-1, 1, 2))
    return objs, imgs


def _write_storage(path, fields: dict) -> None:
    """Write ``fields`` with cv2.FileStorage, as OpenCV's calibration tutorial does."""
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for key, value in fields.items():
        fs.write(key, value)
    fs.release()


def _assert_same(a, b) -> None:
    assert type(a) is type(b)
    assert (a.width, a.height) == (b.width, b.height)
    assert np.array_equal(a.K, b.K)
    assert np.array_equal(a.dist, b.dist)


# --------------------------------------------------------------------------- calibrated files

_PIN_K = np.array([[600.0, 0.0, 322.0], [0.0, 590.0, 241.0], [0.0, 0.0, 1.0]])
_PIN_DIST = np.array([-0.25, 0.08, 0.001, -0.0005, 0.0])
_FISH_K = np.array([[300.0, 0.0, 318.0], [0.0, 298.0, 243.0], [0.0, 0.0, 1.0]])
_FISH_D = np.array([0.03, -0.01, 0.004, -0.001])


@pytest.fixture(scope="module")
def pinhole_calibration():
    def project(obj, rvec, tvec):
        return cv2.projectPoints(obj, rvec, tvec, _PIN_K, _PIN_DIST)[0]

    objs, imgs = _views(project, 1.5)
    rms, K, dist, _, _ = cv2.calibrateCamera(
        [o.astype(np.float32) for o in objs],
        [i.astype(np.float32) for i in imgs],
        (W, H),
        None,
        None,
    )
    assert rms < 0.1
    return K, dist


@pytest.fixture(scope="module")
def fisheye_calibration():
    def project(obj, rvec, tvec):
        return cv2.fisheye.projectPoints(obj, rvec, tvec, _FISH_K, _FISH_D)[0]

    objs, imgs = _views(project, 1.0)
    flags = cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_FIX_SKEW
    rms, K, D, _, _ = cv2.fisheye.calibrate(
        objs, imgs, (W, H), np.zeros((3, 3)), np.zeros(4), flags=flags
    )
    assert rms < 0.1
    return K, D


@pytest.mark.parametrize("suffix", [".yaml", ".xml", ".json"])
def test_a_calibrate_camera_result_projects_as_the_true_camera(
    tmp_path, pinhole_calibration, suffix
):
    K, dist = pinhole_calibration
    path = tmp_path / f"calib{suffix}"
    _write_storage(
        path,
        {"image_width": W, "image_height": H, "camera_matrix": K, "distortion_coefficients": dist},
    )
    cam = load_calibration(path)
    assert isinstance(cam, PinholeCamera)
    assert (cam.width, cam.height) == (W, H)
    pts = _check_points()
    truth = cv2.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), _PIN_K, _PIN_DIST)
    err = np.linalg.norm(cam.project(pts) - truth[0].reshape(-1, 2), axis=1)
    assert err.max() < 0.5
    # The distortion matters here: without it the same points land pixels away.
    bare = PinholeCamera(K=cam.K, width=W, height=H)
    assert np.linalg.norm(bare.project(pts) - truth[0].reshape(-1, 2), axis=1).max() > 5


@pytest.mark.parametrize(
    "model_fields",
    [
        {"fisheye_model": 1},
        {"distortion_model": "equidistant"},
        {"distortion_model": "fisheye", "fisheye": 1},
    ],
)
def test_a_fisheye_calibration_projects_as_the_true_camera(
    tmp_path, fisheye_calibration, model_fields
):
    K, D = fisheye_calibration
    path = tmp_path / "fisheye.yml"
    fields = {"image_width": W, "image_height": H, "camera_matrix": K, "distortion_coefficients": D}
    _write_storage(path, {**fields, **model_fields})
    cam = load_calibration(path)
    assert isinstance(cam, FisheyeCamera)
    pts = _check_points()
    truth = cv2.fisheye.projectPoints(
        pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), _FISH_K, _FISH_D
    )
    err = np.linalg.norm(cam.project(pts) - truth[0].reshape(-1, 2), axis=1)
    assert err.max() < 0.5


_ROS_YAML = """\
image_width: 752
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [431.5, 0.0, 380.25, 0.0, 432.75, 236.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.2875, 0.0725, 0.00025, -0.0005, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [350.0, 0.0, 377.0, 0.0, 0.0, 395.0, 238.0, 0.0, 0.0, 0.0, 1.0, 0.0]
"""


def test_a_ros_camera_calibration_yaml_loads_field_by_field(tmp_path):
    path = tmp_path / "ost.yaml"
    path.write_text(_ROS_YAML)
    cam = load_calibration(path)
    assert isinstance(cam, PinholeCamera)
    assert (cam.width, cam.height) == (752, 480)
    assert np.array_equal(cam.K, [[431.5, 0.0, 380.25], [0.0, 432.75, 236.5], [0.0, 0.0, 1.0]])
    assert np.array_equal(cam.dist, [-0.2875, 0.0725, 0.00025, -0.0005, 0.0])


def test_a_ros_camera_info_message_with_flat_lists_loads_as_fisheye(tmp_path):
    path = tmp_path / "camera_info.yaml"
    path.write_text(
        "height: 480\nwidth: 640\ndistortion_model: equidistant\n"
        "D: [0.125, -0.0625, 0.0, 0.0]\n"
        "K: [250.0, 0.0, 319.5, 0.0, 250.0, 239.5, 0.0, 0.0, 1.0]\n"
    )
    cam = load_calibration(path)
    assert isinstance(cam, FisheyeCamera)
    assert (cam.width, cam.height) == (640, 480)
    assert np.array_equal(cam.K, [[250.0, 0.0, 319.5], [0.0, 250.0, 239.5], [0.0, 0.0, 1.0]])
    assert np.array_equal(cam.D, [0.125, -0.0625, 0.0, 0.0])


def test_plain_json_with_nested_lists_and_image_size(tmp_path):
    path = tmp_path / "calib.json"
    K = [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]]
    dist = [[0.1, -0.05, 0.0, 0.0, 0.01, 0.001, 0.0, 0.0]]
    path.write_text(json.dumps({"K": K, "dist_coeffs": dist, "image_size": [640, 480]}))
    cam = load_calibration(path)
    assert isinstance(cam, PinholeCamera)
    assert (cam.width, cam.height) == (640, 480)
    assert np.array_equal(cam.K, K) and np.array_equal(cam.dist, dist[0])


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("suffix", [".yaml", ".xml", ".json"])
@pytest.mark.parametrize(
    "camera",
    [
        downward_camera(),
        upward_camera(),
        PinholeCamera(
            K=[[601.1, 0, 300.3], [0, 599.9, 250.7], [0, 0, 1]],
            width=640,
            height=512,
            dist=[-0.3, 0.1, 1e-4, -2e-4, 0.0, 0.01, -0.02, 1 / 3],
        ),
        PinholeCamera(
            K=[[800.0, 0, 400.0], [0, 800.0, 300.0], [0, 0, 1]],
            width=800,
            height=600,
            dist=np.linspace(-0.1, 0.1, 14),
        ),
        FisheyeCamera.from_fov(1280, 720, 150.0, D=(0.1, -0.02, 0.003, -1 / 700)),
    ],
    ids=["downward", "upward", "rational", "pinhole14", "fisheye"],
)
def test_save_then_load_gives_the_same_camera(tmp_path, camera, suffix):
    path = save_calibration(tmp_path / f"cam{suffix}", camera)
    _assert_same(load_calibration(path), camera)


def test_save_writes_opencv_yaml_with_the_model(tmp_path):
    path = save_calibration(tmp_path / "up.yaml", upward_camera())
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.getNode("distortion_model").string() == "equidistant"
    assert np.array_equal(fs.getNode("camera_matrix").mat(), upward_camera().K)
    assert fs.getNode("distortion_coefficients").mat().shape == (1, 4)
    fs.release()
    assert path.read_text().startswith("%YAML")


def test_save_refuses_a_coefficient_count_no_file_can_name(tmp_path):
    cam = PinholeCamera(K=downward_camera().K, width=640, height=480, dist=[0.1, 0.2, 0.3])
    with pytest.raises(
        ValueError, match=r"^camera\.dist must hold 4, 5, 8, 12 or 14 coefficients, got 3$"
    ):
        save_calibration(tmp_path / "x.yaml", cam)


# --------------------------------------------------------------------------- refusals

_GOOD = {
    "image_width": 640,
    "image_height": 480,
    "camera_matrix": {
        "rows": 3,
        "cols": 3,
        "data": [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
    },
    "distortion_model": "plumb_bob",
    "distortion_coefficients": {"rows": 1, "cols": 5, "data": [0.1, -0.05, 0.001, 0.002, 0.0]},
}


def _with(**changes) -> dict:
    out = {**_GOOD, **changes}
    return {k: v for k, v in out.items() if v is not None}


def _k(*rows) -> list:
    return [list(map(float, r)) for r in rows]


_BAD = [
    (
        _with(camera_matrix=_k((500, 0, 320), (0, 500, 240))),
        "camera_matrix = [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0]]: must be 3x3, got 2x3",
    ),
    (
        _with(camera_matrix=_k((500, 0, 320), (0, 500, 240), (0, 0, 2))),
        "camera_matrix[2] = [0.0, 0.0, 2.0]: bottom row must be [0, 0, 1]",
    ),
    (
        _with(camera_matrix=_k((-500, 0, 320), (0, 500, 240), (0, 0, 1))),
        "camera_matrix[0][0] = -500.0: focal length fx must be > 0 px",
    ),
    (
        _with(camera_matrix=_k((500, 0, 320), (0, 0, 240), (0, 0, 1))),
        "camera_matrix[1][1] = 0.0: focal length fy must be > 0 px",
    ),
    (
        _with(camera_matrix=_k((500, 0.5, 320), (0, 500, 240), (0, 0, 1))),
        "camera_matrix[0][1] = 0.5: skew must be 0: the camera models have no skew term",
    ),
    (
        _with(camera_matrix=_k((500, 0, 320), (0.25, 500, 240), (0, 0, 1))),
        "camera_matrix[1][0] = 0.25: must be 0",
    ),
    (
        _with(camera_matrix=_k((500, 0, 700), (0, 500, 240), (0, 0, 1))),
        "camera_matrix[0][2] = 700.0: principal point cx must lie in the image, [0, width = 640)",
    ),
    (
        _with(camera_matrix=_k((500, 0, 320), (0, 500, -3), (0, 0, 1))),
        "camera_matrix[1][2] = -3.0: principal point cy must lie in the image, [0, height = 480)",
    ),
    (
        _with(camera_matrix={"rows": 3, "cols": 3, "data": [500.0, 0.0, 320.0]}),
        "camera_matrix = {'rows': 3, 'cols': 3, 'data': [500.0, 0.0, 320.0]}: "
        "must be a matrix with rows, cols and rows x cols data",
    ),
    (
        _with(camera_matrix=[[500.0, 0.0, 320.0], ["a", 1, 2], [0, 0, 1]]),
        "camera_matrix = [[500.0, 0.0, 320.0], ['a', 1, 2], [0, 0, 1]]: "
        "must hold finite numbers only",
    ),
    (_with(camera_matrix=None), "camera_matrix = None: required: the 3x3 camera matrix, pixels"),
    (
        {**_GOOD, "K": _GOOD["camera_matrix"]},
        "K = {'rows': 3, 'cols': 3, 'data': [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0]}"
        ": "
        "given together with camera_matrix; give one",
    ),
    (
        _with(distortion_model=None, distortion_coefficients=[0.1, 0.2, 0.0, 0.0, 0.0, 0.0]),
        "distortion_coefficients = [0.1, 0.2, 0.0, 0.0, 0.0, 0.0]: "
        "the pinhole model takes 4, 5, 8, 12 or 14 coefficients, got 6",
    ),
    (
        _with(distortion_coefficients=[0.1, 0.2, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0]),
        "distortion_coefficients = [0.1, 0.2, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0]: "
        "plumb_bob takes 4 or 5 coefficients, got 8",
    ),
    (
        _with(
            distortion_model="equidistant", distortion_coefficients=[0.1, 0.2, 0.001, 0.002, 0.0]
        ),
        "distortion_coefficients = [0.1, 0.2, 0.001, 0.002, 0.0]: "
        "the fisheye model takes exactly 4 (k1, k2, k3, k4) coefficients, got 5",
    ),
    (
        _with(distortion_coefficients=[[0.1, 0.2, 0.0], [0.0, 0.0, 0.0]]),
        "distortion_coefficients = [[0.1, 0.2, 0.0], [0.0, 0.0, 0.0]]: "
        "must be a 1xN or Nx1 vector, got 2x3",
    ),
    (
        _with(distortion_coefficients=None),
        "distortion_coefficients = None: required: the distortion coefficients (zeros if none)",
    ),
    (
        _with(image_width=None),
        "image_width = None: required (or image_size = [width, height]), pixels",
    ),
    (
        _with(image_height=None),
        "image_height = None: required (or image_size = [width, height]), pixels",
    ),
    (_with(image_height=0), "image_height = 0: must be a positive whole number of pixels"),
    (_with(image_width=640.5), "image_width = 640.5: must be a positive whole number of pixels"),
    (
        _with(image_width=None, image_height=None, image_size=[640]),
        "image_size = [640]: must be [width, height] in pixels",
    ),
    (
        _with(image_size=[640, 480]),
        "image_size = [640, 480]: given together with image_width; give one",
    ),
    (
        _with(distortion_model="kannala_brandt"),
        "distortion_model = 'kannala_brandt': "
        "must be one of plumb_bob, rational_polynomial, equidistant, fisheye",
    ),
    (
        _with(fisheye=1),
        "fisheye = 1: contradicts distortion_model = 'plumb_bob' (a pinhole model)",
    ),
    (_with(fisheye_model=2), "fisheye_model = 2: must be 0 (pinhole) or 1 (fisheye)"),
]


@pytest.mark.parametrize(
    ("fields", "message"), _BAD, ids=[m.split(" =")[0] + f"-{i}" for i, (_, m) in enumerate(_BAD)]
)
def test_each_bad_field_is_refused_naming_it(tmp_path, fields, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(fields))
    with pytest.raises(ConfigError) as info:
        load_calibration(path)
    assert str(info.value) == f"{path}: {message}"


def test_the_good_base_file_loads(tmp_path):
    path = tmp_path / "good.json"
    path.write_text(json.dumps(_GOOD))
    cam = load_calibration(path)
    assert isinstance(cam, PinholeCamera) and np.array_equal(
        cam.dist, [0.1, -0.05, 0.001, 0.002, 0.0]
    )


def test_bad_fields_in_an_opencv_yaml_are_refused_the_same_way(tmp_path):
    path = tmp_path / "bad.yaml"
    _write_storage(
        path,
        {"image_width": W, "camera_matrix": _PIN_K, "distortion_coefficients": _PIN_DIST},
    )
    with pytest.raises(ConfigError) as info:
        load_calibration(path)
    assert str(info.value) == (
        f"{path}: image_height = None: required (or image_size = [width, height]), pixels"
    )


def test_a_missing_file_is_refused(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError) as info:
        load_calibration(path)
    assert str(info.value) == f"{path}: file = {str(path)!r}: must be an existing calibration file"


@pytest.mark.parametrize(
    ("name", "text"), [("bad.yaml", "camera_matrix: [1, 2"), ("bad.json", "{")]
)
def test_an_unreadable_file_is_refused(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    prefix = (
        f"{path}: file = {str(path)!r}: "
        "must be OpenCV FileStorage YAML/XML/JSON or plain JSON/YAML ("
    )
    with pytest.raises(ConfigError, match="^" + re.escape(prefix) + r".+\)$"):
        load_calibration(path)


def test_a_file_that_is_not_a_mapping_is_refused(tmp_path):
    path = tmp_path / "list.json"
    path.write_text("[1, 2]")
    with pytest.raises(ConfigError) as info:
        load_calibration(path)
    assert str(info.value) == f"{path}: file = [1, 2]: must hold a mapping of calibration fields"
