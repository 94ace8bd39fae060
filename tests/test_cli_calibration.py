"""``simulate --calibration`` / ``--deck-calibration``: the cameras a mission flies with."""

from importlib import resources
from pathlib import Path

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

from saliency_landing.calibration import save_calibration
from saliency_landing.camera import FisheyeCamera, PinholeCamera, downward_camera, upward_camera
from saliency_landing.cli import main
from saliency_landing.cli.simulate import mission_cameras
from saliency_landing.errors import ConfigError


def _short_quick(tmp_path: Path, duration_s: float) -> Path:
    """The built-in ``quick`` scenario cut to ``duration_s`` (the UAV climbs off the pad)."""
    text = (resources.files("saliency_landing") / "data" / "scenarios" / "quick.toml").read_text()
    assert "duration_s = 600" in text
    path = tmp_path / "short.toml"
    path.write_text(text.replace("duration_s = 600", f"duration_s = {duration_s}"))
    return path


def _scaled(camera: PinholeCamera, factor: float) -> PinholeCamera:
    K = camera.K.copy()
    K[0, 0] *= factor
    K[1, 1] *= factor
    return PinholeCamera(K=K, width=camera.width, height=camera.height, dist=camera.dist)


def _payload_field(buf: bytes, number: int) -> bytes:
    """The bytes of length-delimited field ``number`` at the top level of a protobuf message."""
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        wt = key & 7
        if wt == 2:
            n, i = _varint(buf, i)
            if key >> 3 == number:
                return buf[i : i + n]
            i += n
        elif wt == 0:
            _, i = _varint(buf, i)
        else:
            i += 8 if wt == 1 else 4
    raise KeyError(number)


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    value, shift = 0, 0
    while buf[i] & 0x80:
        value |= (buf[i] & 0x7F) << shift
        shift, i = shift + 7, i + 1
    return value | (buf[i] << shift), i + 1


def _down_frame(path: Path, time_s: float) -> np.ndarray:
    """The recorded down-camera image at ``time_s`` (foxglove.CompressedImage: data = 2)."""
    with open(path, "rb") as f:
        for _, _, msg in make_reader(f).iter_messages(topics=["/down_camera/image"]):
            if msg.log_time == round(time_s * 1e9):
                jpeg = np.frombuffer(_payload_field(msg.data, 2), np.uint8)
                return cv2.imdecode(jpeg, cv2.IMREAD_GRAYSCALE)
    raise AssertionError(f"no down frame at {time_s} s in {path}")


def _pad_side_px(grey: np.ndarray) -> float:
    """Side (px) of the helipad's black square: the largest dark, square, filled component."""
    n, _, stats, _ = cv2.connectedComponentsWithStats((grey < 40).astype(np.uint8))
    best = max(range(1, n), key=lambda k: stats[k, cv2.CC_STAT_AREA])
    w, h = stats[best, cv2.CC_STAT_WIDTH], stats[best, cv2.CC_STAT_HEIGHT]
    assert abs(w - h) <= 0.05 * max(w, h), (w, h)  # the pad is seen square
    return 0.5 * (w + h)


def test_a_calibrated_focal_length_scales_the_rendered_helipad(tmp_path, capsys):
    scenario = str(_short_quick(tmp_path, 4))
    calib = save_calibration(tmp_path / "down.yaml", _scaled(downward_camera(), 0.5))
    sides = {}
    for name, extra in (("default", []), ("calibrated", ["--calibration", str(calib)])):
        record = tmp_path / f"{name}.mcap"
        argv = ["simulate", "--scenario", scenario, "--seed", "0", "--no-figures", "--quiet"]
        argv += ["--out", str(tmp_path / name), "--record", str(record), *extra]
        assert main(argv) == 0
        sides[name] = _pad_side_px(_down_frame(record, 3.0))
    # the same climb in both runs: at 3 s the pad is f * side / height, half as big at f / 2
    assert sides["default"] > 100
    assert sides["calibrated"] / sides["default"] == pytest.approx(0.5, abs=0.03)
    assert capsys.readouterr().err == ""


def test_calibration_files_become_the_mission_cameras(tmp_path):
    down, up = _scaled(downward_camera(), 1.5), upward_camera()
    K = up.K.copy()
    K[0, 0] *= 0.9
    wide = FisheyeCamera(K=K, D=up.D, width=up.width, height=up.height)
    d_file = save_calibration(tmp_path / "down.json", down)
    u_file = save_calibration(tmp_path / "up.yaml", wide)
    assert mission_cameras(None, None) is None
    got_down, got_up = mission_cameras(str(d_file), str(u_file))
    assert isinstance(got_down, PinholeCamera) and np.array_equal(got_down.K, down.K)
    assert isinstance(got_up, FisheyeCamera) and np.array_equal(got_up.K, wide.K)
    only_up = mission_cameras(None, str(u_file))
    assert np.array_equal(only_up[0].K, downward_camera().K)  # the other stays built in
    with pytest.raises(ConfigError, match=r"calibration = .*down_fisheye.yaml.*pinhole model"):
        mission_cameras(str(save_calibration(tmp_path / "down_fisheye.yaml", wide)), None)
    with pytest.raises(ConfigError, match=r"deck-calibration = .*deck_pinhole.yaml.*fisheye"):
        mission_cameras(None, str(save_calibration(tmp_path / "deck_pinhole.yaml", down)))


@pytest.mark.parametrize(
    ("option", "text", "message"),
    [
        (
            "--calibration",
            "%YAML:1.0\n---\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
            "   rows: 3\n   cols: 3\n   dt: d\n"
            "   data: [500., 0., 320., 0., 500., 240., 0., 0., 1.]\n"
            "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
            "   data: [0., 0., 0., 0., 0.]\n",
            "image_width = None: required",
        ),
        (
            "--deck-calibration",
            '{"image_width": 640, "image_height": 480, "camera_matrix": [[1, 2, 3], [4, 5, 6]],'
            ' "distortion_coefficients": [0, 0, 0, 0], "distortion_model": "equidistant"}',
            "camera_matrix = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]: must be 3x3",
        ),
    ],
)
def test_a_bad_calibration_file_is_one_line_naming_the_field_and_exit_2(
    tmp_path, capsys, option, text, message
):
    path = tmp_path / ("bad.yaml" if text.startswith("%YAML") else "bad.json")
    path.write_text(text)
    out = tmp_path / "o"
    argv = ["simulate", "--scenario", "quick", "--out", str(out), option, str(path)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and str(path) in err[0]
    assert not (out / "summary.json").exists()  # refused before the mission


def test_a_fisheye_file_for_the_downward_camera_is_exit_2(tmp_path, capsys):
    path = save_calibration(tmp_path / "fish.yaml", upward_camera())
    argv = ["simulate", "--scenario", "quick", "--out", str(tmp_path / "o")]
    assert main([*argv, "--calibration", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"calibration = '{path}': is a fisheye model" in err[0]
