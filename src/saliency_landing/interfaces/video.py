"""Frame sources and an H.264 writer: recorded or live imagery as :class:`~.ports.Frame` s.

* :class:`VideoFileSource`: a video file through PyAV (anything FFmpeg reads); times are
  the stream's own presentation timestamps, seconds.
* :class:`ImageFolderSource`: a folder of images (PNG, JPEG, BMP, TIFF, WebP) in sorted
  name order; a folder carries no timestamps, so frame ``k`` is at ``k / fps`` s.
* :class:`CameraSource`: a camera through ``cv2.VideoCapture``: a device index (``"0"``), a
  device path (``/dev/video0``), a stream URL (``rtsp://``, ``http://``, ...) or a GStreamer
  pipeline (any text with ``!``). Times are the capture's ``CAP_PROP_POS_MSEC`` while it
  advances, else seconds of the monotonic clock since the first frame (a live device).
* :class:`Mp4Writer`: H.264 (libx264) ``.mp4`` at the frames' own times (millisecond ticks).

Images are ``HxWx3 uint8 BGR``. :func:`open_source` picks the source for an ``INPUT``
text. Unreadable input raises :class:`~saliency_landing.errors.ConfigError` naming it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from fractions import Fraction
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from ..camera import FisheyeCamera, PinholeCamera
from ..errors import ConfigError
from .ports import Frame

Camera = PinholeCamera | FisheyeCamera
#: A function from the image size ``(width, height)`` px to the camera model of the frames.
CameraFor = Callable[[int, int], Camera]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
_STREAM_SCHEMES = ("rtsp://", "rtsps://", "rtmp://", "http://", "https://", "udp://", "tcp://")
_TICKS_PER_S = 1000


def _reason(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[-1] if text else type(exc).__name__


class FrameSource:
    """A sequence of frames: iterate for :class:`Frame` s; ``width``, ``height`` in px.

    ``frame_count`` and ``duration_s`` are None when unknown (a live camera); ``fps`` is the
    nominal rate (frames/s), ``start_s`` the first frame's time (s). Use as a context
    manager or call :meth:`close`.
    """

    name: str
    width: int
    height: int
    fps: float
    start_s: float = 0.0
    frame_count: int | None = None
    duration_s: float | None = None

    def __init__(self, camera_for: CameraFor):
        self._camera_for = camera_for
        self.camera: Camera | None = None

    def _camera(self) -> Camera:
        if self.camera is None:
            self.camera = self._camera_for(self.width, self.height)
        return self.camera

    @property
    def last_s(self) -> float | None:
        """The last frame's time (s) when the length is known, else None."""
        if self.frame_count is None:
            return None
        return self.start_s + max(0, self.frame_count - 1) / self.fps

    def __iter__(self) -> Iterator[Frame]:
        raise NotImplementedError

    def close(self) -> None:
        """Release the file or device."""

    def __enter__(self) -> FrameSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class VideoFileSource(FrameSource):
    """The first video stream of a file, decoded by PyAV; frames at their own timestamps."""

    def __init__(self, path: str | Path, camera_for: CameraFor):
        super().__init__(camera_for)
        import av

        self.name = str(path)
        try:
            self._container = av.open(self.name)
        except (av.FFmpegError, OSError, ValueError) as exc:
            raise ConfigError(
                f"INPUT = {self.name!r}: cannot be read as a video ({_reason(exc)})"
            ) from None
        if not self._container.streams.video:
            self._container.close()
            raise ConfigError(f"INPUT = {self.name!r}: holds no video stream")
        stream = self._container.streams.video[0]
        self._stream = stream
        self.width, self.height = int(stream.codec_context.width), int(stream.codec_context.height)
        if self.width < 1 or self.height < 1:
            self._container.close()
            raise ConfigError(f"INPUT = {self.name!r}: the video stream has no frame size")
        rate = stream.average_rate or stream.guessed_rate
        self.fps = float(rate) if rate else 30.0
        tb = stream.time_base
        if stream.start_time is not None and tb is not None:
            self.start_s = float(stream.start_time * tb)
        if stream.frames:
            self.frame_count = int(stream.frames)
        if stream.duration is not None and tb is not None:
            self.duration_s = float(stream.duration * tb)
            if self.frame_count is None:
                self.frame_count = max(1, round(self.duration_s * self.fps))

    def __iter__(self) -> Iterator[Frame]:
        import av

        camera = self._camera()
        last = -math.inf
        k = 0
        try:
            for frame in self._container.decode(self._stream):
                t = frame.time
                t = self.start_s + k / self.fps if t is None else float(t)
                if t <= last:  # a stream without (or with repeated) timestamps
                    t = last + 1.0 / self.fps
                last = t
                k += 1
                yield Frame(time_s=t, image=frame.to_ndarray(format="bgr24"), camera=camera)
        except av.FFmpegError as exc:
            raise ConfigError(
                f"INPUT = {self.name!r}: cannot be decoded after {k} frames ({_reason(exc)})"
            ) from None

    def close(self) -> None:
        self._container.close()


def _read_image(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ConfigError(f"INPUT = {str(path)!r}: cannot be read as an image")
    return image


class ImageFolderSource(FrameSource):
    """The images of a folder in sorted name order, frame ``k`` at ``k / fps`` seconds."""

    def __init__(self, path: str | Path, camera_for: CameraFor, *, fps: float = 30.0):
        super().__init__(camera_for)
        folder = Path(path)
        self.name = str(folder)
        if not (math.isfinite(fps) and fps > 0):
            raise ConfigError(f"fps = {fps!r}: must be a finite number > 0")
        self.fps = float(fps)
        self.files = sorted(
            p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES
        )
        if not self.files:
            raise ConfigError(
                f"INPUT = {self.name!r}: the folder holds no images ({', '.join(IMAGE_SUFFIXES)})"
            )
        first = _read_image(self.files[0])
        self.height, self.width = first.shape[:2]
        self.frame_count = len(self.files)
        self.duration_s = self.frame_count / self.fps

    def __iter__(self) -> Iterator[Frame]:
        camera = self._camera()
        for k, path in enumerate(self.files):
            image = _read_image(path)
            if image.shape[:2] != (self.height, self.width):
                raise ConfigError(
                    f"INPUT = {str(path)!r}: image size {image.shape[1]}x{image.shape[0]} "
                    f"differs from the first image's {self.width}x{self.height}"
                )
            yield Frame(time_s=k / self.fps, image=image, camera=camera)


def camera_uri(text: str) -> int | str | None:
    """The ``cv2.VideoCapture`` argument for a camera ``text`` (device index, device path,
    stream URL or GStreamer pipeline), or None when ``text`` names none of these."""
    if text.isdigit():
        return int(text)
    if text.startswith("/dev/video") or "!" in text or text.lower().startswith(_STREAM_SCHEMES):
        return text
    return None


class CameraSource(FrameSource):
    """A camera or stream through ``cv2.VideoCapture`` (see :func:`camera_uri`)."""

    def __init__(self, uri: int | str, camera_for: CameraFor):
        super().__init__(camera_for)
        self.name = str(uri)
        backend = cv2.CAP_GSTREAMER if isinstance(uri, str) and "!" in uri else cv2.CAP_ANY
        self._capture = cv2.VideoCapture(uri, backend)
        image, self._first_s = self._read() if self._capture.isOpened() else (None, 0.0)
        if image is None or image.ndim != 3:
            self._capture.release()
            raise ConfigError(f"INPUT = {self.name!r}: cannot open the camera or stream")
        self._first = image
        self.height, self.width = image.shape[:2]
        fps = float(self._capture.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if math.isfinite(fps) and 0 < fps < 1000 else 30.0
        count = int(self._capture.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.frame_count = count if count > 0 else None
        self.start_s = self._first_s

    def _read(self) -> tuple[np.ndarray | None, float]:
        """The next image and its ``CAP_PROP_POS_MSEC`` in seconds (None at the end)."""
        ok, image = self._capture.read()
        if not ok:
            return None, 0.0
        return image, float(self._capture.get(cv2.CAP_PROP_POS_MSEC) or 0.0) / 1000.0

    def __iter__(self) -> Iterator[Frame]:
        camera = self._camera()
        t0 = time.monotonic()
        image, pos_s = self._first, self._first_s
        last, clock = -math.inf, False
        while image is not None:
            if not clock and pos_s > last:
                t = pos_s
            else:  # the capture gives no advancing times: a live device
                clock = True
                t = max(self._first_s + time.monotonic() - t0, last + 1e-6)
            last = t
            yield Frame(time_s=t, image=image, camera=camera)
            image, pos_s = self._read()

    def close(self) -> None:
        self._capture.release()


def open_source(text: str, camera_for: CameraFor, *, fps: float | None = None) -> FrameSource:
    """The frame source ``INPUT = text`` names: a folder, a video file or a camera URI.

    ``camera_for(width, height)`` gives the frames' camera model; ``fps`` (frames/s) times a
    folder's images (default 30). Raises ``ConfigError`` naming ``text`` when unreadable.
    """
    path = Path(text)
    if path.is_dir():
        return ImageFolderSource(path, camera_for, fps=30.0 if fps is None else fps)
    if path.is_file():
        return VideoFileSource(path, camera_for)
    uri = camera_uri(text)
    if uri is None:
        raise ConfigError(
            f"INPUT = {text!r}: no such video file or folder, and not a camera URI "
            "(a device index, /dev/video*, rtsp:// or another stream URL, a GStreamer pipeline)"
        )
    return CameraSource(uri, camera_for)


class Mp4Writer:
    """An H.264 ``.mp4`` written frame by frame at the frames' times (millisecond ticks).

    ``fps`` is the nominal rate written in the stream; ``preset`` and ``crf`` are libx264's.
    The file is complete after :meth:`close` (also on the way out of a ``with`` block).
    """

    def __init__(
        self,
        path: str | Path,
        width: int,
        height: int,
        *,
        fps: float = 30.0,
        preset: str = "veryfast",
        crf: int = 23,
    ):
        import av

        self.path = Path(path)
        if width < 2 or height < 2 or width % 2 or height % 2:
            raise ConfigError(f"width x height = {width}x{height}: H.264 needs even sizes >= 2")
        try:
            self._container = av.open(str(self.path), "w")
        except (av.FFmpegError, OSError) as exc:
            raise ConfigError(
                f"video = {str(self.path)!r}: cannot be written ({_reason(exc)})"
            ) from None
        rate = Fraction(fps).limit_denominator(1001) if fps > 0 else Fraction(30)
        stream = self._container.add_stream("libx264", rate=rate)
        stream.width, stream.height = int(width), int(height)
        stream.pix_fmt = "yuv420p"
        stream.options = {"preset": preset, "crf": str(int(crf))}
        stream.codec_context.time_base = Fraction(1, _TICKS_PER_S)
        self._stream = stream
        self.size = (int(width), int(height))  #: (width, height) px
        self._t0: float | None = None
        self._last_pts = -1
        self.frames = 0

    def write(self, image: np.ndarray, time_s: float) -> None:
        """Append an ``HxWx3 uint8 BGR`` image shown at ``time_s`` s (relative to the first)."""
        import av

        if image.shape[1::-1] != self.size or image.dtype != np.uint8 or image.ndim != 3:
            raise ValueError(
                f"image must be {self.size[1]}x{self.size[0]}x3 uint8, got "
                f"{image.shape} {image.dtype}"
            )
        if self._t0 is None:
            self._t0 = float(time_s)
        pts = max(round((float(time_s) - self._t0) * _TICKS_PER_S), self._last_pts + 1)
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="bgr24")
        frame.pts = pts
        frame.time_base = Fraction(1, _TICKS_PER_S)
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self._last_pts = pts
        self.frames += 1

    def close(self) -> None:
        """Flush the encoder and finish the file (idempotent)."""
        if self._container is None:
            return
        try:
            for packet in self._stream.encode():
                self._container.mux(packet)
        finally:
            self._container.close()
            self._container = None

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class FrameFeed(Protocol):
    """The newest camera frame with the local time (s) it was captured, or None."""

    def latest(self) -> tuple[float, Frame] | None: ...


class LatestFrame:
    """A frame source read in a thread, keeping the newest frame and its local capture time."""

    def __init__(self, frames, *, clock: Callable[[], float] = time.monotonic):
        self._frames, self._clock = frames, clock
        self._latest: tuple[float, Frame] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            for frame in self._frames:
                with self._lock:
                    self._latest = (self._clock(), frame)
                if self._stop.is_set():
                    return
        except Exception as exc:  # the reader's failure is reported by latest()'s caller
            self.error = exc

    def start(self) -> LatestFrame:
        self._thread.start()
        return self

    def stop(self) -> None:
        """Ask the reader to stop and wait up to 1 s for it (a no-op if it never started)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)

    def latest(self) -> tuple[float, Frame] | None:
        with self._lock:
            return self._latest
