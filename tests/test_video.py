"""Frame sources and the H.264 writer: round trips of planted images and their timestamps."""

import re

import cv2
import numpy as np
import pytest

from saliency_landing.camera import PinholeCamera
from saliency_landing.errors import ConfigError
from saliency_landing.interfaces.video import (
    CameraSource,
    ImageFolderSource,
    Mp4Writer,
    VideoFileSource,
    camera_uri,
    open_source,
)

TIMES = [0.0, 0.04, 0.1, 0.25, 0.3, 0.5]  # variable frame intervals, s


def camera_for(w, h):
    return PinholeCamera.from_fov(w, h, 69.0)


def planted(k: int, w: int = 160, h: int = 120) -> np.ndarray:
    """A grey frame with a bright square at x = 20 + 15 k, y = 40 (px), 20 px a side."""
    img = np.full((h, w, 3), 60, np.uint8)
    x = 20 + 15 * k
    img[40:60, x : x + 20] = (40, 200, 240)
    return img


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    path = tmp_path_factory.mktemp("video") / "planted.mp4"
    with Mp4Writer(path, 160, 120, fps=10) as writer:
        for k, t in enumerate(TIMES):
            writer.write(planted(k), t)
    assert writer.frames == len(TIMES)
    return path


def square_x(image: np.ndarray) -> float:
    """Centroid x (px) of the bright pixels."""
    _, xs = np.nonzero(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) > 130)
    return float(xs.mean())


def test_video_round_trip_keeps_times_and_content(video):
    with VideoFileSource(video, camera_for) as source:
        assert (source.width, source.height) == (160, 120)
        frames = list(source)
    assert [f.time_s for f in frames] == pytest.approx(TIMES, abs=1e-3)
    for k, f in enumerate(frames):
        assert f.image.shape == (120, 160, 3) and f.image.dtype == np.uint8
        assert square_x(f.image) == pytest.approx(20 + 15 * k + 9.5, abs=0.5)
        assert f.camera.width == 160 and f.camera.focal_px == pytest.approx(
            camera_for(160, 120).focal_px
        )


def test_camera_source_reads_a_stream(video):
    source = CameraSource(str(video), camera_for)
    try:
        frames = list(source)
    finally:
        source.close()
    assert len(frames) == len(TIMES)
    assert [f.time_s for f in frames] == pytest.approx(TIMES, abs=2e-3)
    assert square_x(frames[3].image) == pytest.approx(20 + 45 + 9.5, abs=0.5)


def test_image_folder_in_name_order_at_fps(tmp_path):
    for k in (2, 0, 1):
        cv2.imwrite(str(tmp_path / f"frame_{k:03d}.png"), planted(k))
    (tmp_path / "notes.txt").write_text("not an image")
    source = open_source(str(tmp_path), camera_for, fps=4.0)
    assert isinstance(source, ImageFolderSource)
    frames = list(source)
    assert [f.time_s for f in frames] == [0.0, 0.25, 0.5]
    assert [square_x(f.image) for f in frames] == [29.5, 44.5, 59.5]  # lossless PNG
    assert source.last_s == 0.5


def test_folder_with_images_of_two_sizes_is_refused(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), planted(0))
    cv2.imwrite(str(tmp_path / "b.png"), planted(0, w=80, h=60))
    with pytest.raises(ConfigError, match=r"b.png': image size 80x60 differs from .* 160x120"):
        list(ImageFolderSource(tmp_path, camera_for))


def test_empty_folder_and_unreadable_inputs_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="the folder holds no images"):
        open_source(str(tmp_path), camera_for)
    bad = tmp_path / "clip.mp4"
    bad.write_text("not a video")
    with pytest.raises(ConfigError, match=r"^INPUT = '.*clip.mp4': cannot be read as a video"):
        open_source(str(bad), camera_for)
    with pytest.raises(ConfigError) as exc:
        open_source(str(tmp_path / "missing.mp4"), camera_for)
    assert str(exc.value).startswith(
        f"INPUT = {str(tmp_path / 'missing.mp4')!r}: no such video file or folder"
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0", 0),
        ("12", 12),
        ("/dev/video2", "/dev/video2"),
        ("rtsp://10.0.0.2:8554/cam", "rtsp://10.0.0.2:8554/cam"),
        ("videotestsrc ! appsink", "videotestsrc ! appsink"),
        ("clip.mp4", None),
        ("", None),
    ],
)
def test_camera_uri(text, expected):
    assert camera_uri(text) == expected


def test_writer_refuses_odd_sizes_and_wrong_images(tmp_path):
    with pytest.raises(
        ConfigError, match=re.escape("width x height = 161x120: H.264 needs even sizes")
    ):
        Mp4Writer(tmp_path / "a.mp4", 161, 120)
    with Mp4Writer(tmp_path / "b.mp4", 160, 120) as writer:
        with pytest.raises(ValueError, match="image must be 120x160x3 uint8"):
            writer.write(np.zeros((120, 161, 3), np.uint8), 0.0)


def test_latest_frame_keeps_the_newest_frame_with_its_capture_time():
    import numpy as np

    from saliency_landing.camera import downward_camera
    from saliency_landing.interfaces.ports import Frame
    from saliency_landing.interfaces.video import LatestFrame

    cam = downward_camera()
    frames = [Frame(k / 30, np.full((4, 4, 3), k, np.uint8), cam) for k in range(5)]
    ticks = iter(range(100, 200))
    feed = LatestFrame(iter(frames), clock=lambda: float(next(ticks)))
    assert feed.latest() is None
    feed.start()
    feed.stop()  # the reader ends with its source; stop waits for it
    t, frame = feed.latest()
    assert frame is frames[-1] and t == 104.0
    assert feed.error is None
    LatestFrame(iter(frames)).stop()  # never started: nothing to wait for
