"""MCAP recordings with Foxglove's schemas, for Foxglove and any MCAP reader.

:class:`McapRecorder` writes through ``foxglove-sdk`` (its own :class:`foxglove.Context` per
file, so two recorders never share channels): every message is protobuf-encoded with the
schema embedded in the file (``foxglove.CompressedImage``, ``foxglove.FrameTransforms``,
``foxglove.LocationFix``, ``foxglove.PoseInFrame``, ``foxglove.ImageAnnotations``,
``foxglove.Grid``, ``foxglove.Log``), which Foxglove decodes without any set-up and
``mcap.reader.make_reader`` reads.

Conventions: times are seconds of mission (simulated or vehicle) time, written as the
messages' ``log_time`` / ``publish_time`` and ``timestamp`` in nanoseconds (no wall clock);
positions are local ENU metres in the frame ``"world"`` whose geodetic origin (latitude,
longitude in degrees) is given to the recorder and published on ``/origin``; images are
``HxWx3 uint8 BGR``; pixel coordinates are ``(x right, y down)``; a box is ``(x, y, w, h)``.
Rotations are unit quaternions ``(x, y, z, w)`` taking child-frame vectors to the parent.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..errors import ConfigError
from ..geo import LocalFrame

Rgba = tuple[float, float, float, float]  #: colour, each channel in [0, 1]

WORLD_FRAME = "world"  #: the local ENU frame (x east, y north, z up)
ORIGIN_TOPIC = "/origin"
TF_TOPIC = "/tf"
LOG_TOPIC = "/log"
_LEVELS = ("debug", "info", "warning", "error", "fatal")


def time_ns(time_s: float) -> int:
    """Seconds of mission time as integer nanoseconds; ``ValueError`` unless finite and >= 0."""
    if not (isinstance(time_s, int | float | np.floating) and math.isfinite(time_s)) or time_s < 0:
        raise ValueError(f"time_s must be a finite number >= 0, got {time_s!r}")
    return round(float(time_s) * 1e9)


def quaternion_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, ...]:
    """``(x, y, z, w)`` of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (radians)."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def quaternion_from_matrix(R) -> tuple[float, ...]:
    """``(x, y, z, w)`` (w >= 0) of a (3, 3) rotation matrix."""
    m = np.asarray(R, dtype=np.float64)
    if m.shape != (3, 3):
        raise ValueError(f"R must be a (3, 3) rotation matrix, got shape {m.shape}")
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    # The largest of the four squared components, from the diagonal, keeps the division stable.
    tr = a + e + i
    sq = (1 + 2 * a - tr, 1 + 2 * e - tr, 1 + 2 * i - tr, 1 + tr)
    k = max(range(4), key=sq.__getitem__)
    s = 2.0 * math.sqrt(max(sq[k], 1e-300))
    if k == 3:
        q = ((h - f) / s, (c - g) / s, (d - b) / s, s / 4)
    elif k == 0:
        q = (s / 4, (b + d) / s, (c + g) / s, (h - f) / s)
    elif k == 1:
        q = ((b + d) / s, s / 4, (f + h) / s, (c - g) / s)
    else:
        q = ((c + g) / s, (f + h) / s, s / 4, (d - b) / s)
    return q if q[3] >= 0 else tuple(-v for v in q)


@dataclass(frozen=True)
class Transform:
    """Frame ``child``'s pose in ``parent``: translation (3,) m, rotation (x, y, z, w)."""

    parent: str
    child: str
    translation_m: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Circle:
    """An image annotation: a circle of ``radius_px`` around ``center_px`` (x, y) pixels."""

    center_px: tuple[float, float]
    radius_px: float
    color: Rgba = (0.1, 1.0, 0.2, 1.0)
    thickness_px: float = 2.0


@dataclass(frozen=True)
class Box:
    """An image annotation: the outline of the box ``(x, y, w, h)`` pixels."""

    box_px: tuple[float, float, float, float]
    color: Rgba = (1.0, 0.85, 0.0, 1.0)
    thickness_px: float = 2.0


@dataclass(frozen=True)
class Text:
    """An image annotation: ``text`` with its top-left at ``position_px`` (x, y) pixels."""

    position_px: tuple[float, float]
    text: str
    color: Rgba = (1.0, 1.0, 1.0, 1.0)
    font_size_px: float = 14.0


class McapRecorder:
    """An MCAP file of Foxglove messages at ``path``, used as a context manager.

    ``origin_latlon`` = (latitude, longitude) degrees of the ENU origin, published once on
    :data:`ORIGIN_TOPIC` with the first message's time. ``jpeg_quality`` (1-100) for camera
    images; ``compression`` of the MCAP chunks: ``None`` (JPEG payloads do not compress),
    ``"zstd"`` or ``"lz4"``. An unwritable ``path`` (or one not ending in ``.mcap``) raises
    :class:`~saliency_landing.errors.ConfigError` naming it; an existing file is replaced.
    Leaving the ``with`` block, normally or by an exception, finishes the file.

    With ``background`` one writer thread encodes the JPEGs (OpenCV releases the GIL) and
    writes every message in the order of the calls, so the file is the same as without it;
    each method checks its arguments and copies its image before it returns. It is off by
    default: in a mission, the thread's hand-offs cost more than the encoding it moves off
    the main thread (``benchmarks/bench_record.py``).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        origin_latlon: tuple[float, float],
        jpeg_quality: int = 80,
        compression: str | None = None,
        background: bool = False,
    ):
        self.path = Path(path)
        if self.path.suffix.lower() != ".mcap":
            raise ConfigError(f"record = {str(self.path)!r}: must be a file name ending in .mcap")
        if not (isinstance(jpeg_quality, int) and 1 <= jpeg_quality <= 100):
            raise ValueError(f"jpeg_quality must be an integer in [1, 100], got {jpeg_quality!r}")
        if compression not in (None, "zstd", "lz4"):
            raise ValueError(f"compression must be None, 'zstd' or 'lz4', got {compression!r}")
        self.origin_latlon = (float(origin_latlon[0]), float(origin_latlon[1]))
        self._frame = LocalFrame(*self.origin_latlon)
        self._jpeg = [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)]
        import foxglove  # imported here: a run without a recording never loads it
        import foxglove.channels
        import foxglove.mcap
        import foxglove.messages

        self._fg, self._msg = foxglove, foxglove.messages
        self._channels: dict[str, tuple[str, Any]] = {}
        self.message_counts: dict[str, int] = {}
        self._origin_sent = False
        self._context = self._fg.Context()
        self._writer = self._open(compression)
        self._error: BaseException | None = None
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        if background:
            self._queue = queue.Queue(maxsize=32)
            self._thread = threading.Thread(target=self._drain, name="mcap-writer", daemon=True)
            self._thread.start()

    def _open(self, compression: str | None):
        mcap = self._fg.mcap
        kinds = {None: None, "zstd": mcap.MCAPCompression.Zstd, "lz4": mcap.MCAPCompression.Lz4}
        options = mcap.MCAPWriteOptions(compression=kinds[compression], compression_threads=0)
        try:
            return self._fg.open_mcap(
                self.path, allow_overwrite=True, context=self._context, writer_options=options
            )
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise ConfigError(
                f"record = {str(self.path)!r}: cannot be written ({reason})"
            ) from None

    # -- lifetime ------------------------------------------------------------------------
    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def close(self) -> None:
        """Write what is queued, finish the file (summary, indexes); later calls do nothing.

        Raises the writer thread's error, if it had one, once the file is finished."""
        if self._writer is None:
            return
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
        self._writer.close()
        self._writer = None
        if self._error is not None:
            raise RuntimeError(f"writing {str(self.path)!r} failed: {self._error}") from self._error

    # -- channels ------------------------------------------------------------------------
    def _drain(self) -> None:
        """The writer thread: build and write each queued message, in order, until None."""
        while (item := self._queue.get()) is not None:
            if self._error is None:
                try:
                    _write(*item)
                except BaseException as exc:  # handed to the caller's next call or close()
                    self._error = exc

    def _log(self, topic: str, kind: str, time_s: float, build, *args) -> None:
        """Queue ``build(*args)``, a ``kind`` message (e.g. "Log"), on ``topic`` at ``time_s``."""
        if self._writer is None:
            raise RuntimeError(f"McapRecorder({str(self.path)!r}) is closed")
        if self._error is not None:
            raise RuntimeError(f"writing {str(self.path)!r} failed: {self._error}") from self._error
        ns = time_ns(time_s)
        if not self._origin_sent:
            self._origin_sent = True
            lat, lon = self.origin_latlon
            fix = self._msg.LocationFix(
                timestamp=self._stamp(ns), frame_id=WORLD_FRAME, latitude=lat, longitude=lon
            )
            self._log(ORIGIN_TOPIC, "LocationFix", time_s, _same, fix)
        entry = self._channels.get(topic)
        if entry is None:
            channel = getattr(self._fg.channels, f"{kind}Channel")(topic, context=self._context)
            entry = self._channels[topic] = (kind, channel)
        elif entry[0] != kind:
            raise ValueError(f"topic {topic!r} carries {entry[0]}, not {kind} messages")
        item = (entry[1], ns, build, args)
        if self._queue is None:
            _write(*item)
        else:
            self._queue.put(item)
        self.message_counts[topic] = self.message_counts.get(topic, 0) + 1

    def _stamp(self, ns: int):
        return self._msg.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)

    # -- messages ------------------------------------------------------------------------
    def image(self, topic: str, time_s: float, image: np.ndarray, *, frame_id: str) -> None:
        """A camera image (``HxWx3`` BGR or ``HxW`` grey uint8) as a JPEG CompressedImage."""
        img = _uint8_image(image)
        if self._queue is not None:
            img = img.copy()  # the caller may reuse its buffer before the thread encodes it
        stamp = self._stamp(time_ns(time_s))
        self._log(topic, "CompressedImage", time_s, self._jpeg_message, img, stamp, frame_id)

    def _jpeg_message(self, image: np.ndarray, stamp, frame_id: str):
        ok, data = cv2.imencode(".jpg", image, self._jpeg)
        if not ok:  # pragma: no cover - libjpeg refuses only malformed arrays
            raise ValueError(f"image could not be JPEG-encoded, shape {image.shape}")
        return self._msg.CompressedImage(
            timestamp=stamp, frame_id=frame_id, data=data.tobytes(), format="jpeg"
        )

    def saliency(self, topic: str, time_s: float, saliency: np.ndarray, *, frame_id: str) -> None:
        """A saliency map (``HxW`` float in [0, 1]) as an 8-bit ``mono8`` RawImage (lossless
        to 1/255: no encoding cost)."""
        s = np.asarray(saliency)
        if s.ndim != 2 or not np.issubdtype(s.dtype, np.floating):
            raise ValueError(f"saliency must be an HxW float array, got {s.dtype} {s.shape}")
        grey = np.rint(np.clip(s, 0.0, 1.0) * 255.0).astype(np.uint8)
        h, w = grey.shape
        msg = self._msg.RawImage(
            timestamp=self._stamp(time_ns(time_s)),
            frame_id=frame_id,
            width=w,
            height=h,
            encoding="mono8",
            step=w,
            data=grey.tobytes(),
        )
        self._log(topic, "RawImage", time_s, _same, msg)

    def annotations(
        self,
        topic: str,
        time_s: float,
        *,
        circles: Iterable[Circle] = (),
        boxes: Iterable[Box] = (),
        texts: Iterable[Text] = (),
    ) -> None:
        """Circles, box outlines and texts over the image of the same ``time_s`` (pixels)."""
        msg = _annotations(self._msg, self._stamp(time_ns(time_s)), circles, boxes, texts)
        self._log(topic, "ImageAnnotations", time_s, _same, msg)

    def transforms(self, time_s: float, transforms: Sequence[Transform]) -> None:
        """Frame transforms on :data:`TF_TOPIC` (one FrameTransforms message)."""
        m, stamp = self._msg, self._stamp(time_ns(time_s))
        msg = m.FrameTransforms(
            transforms=[
                m.FrameTransform(
                    timestamp=stamp,
                    parent_frame_id=t.parent,
                    child_frame_id=t.child,
                    translation=_vector3(m, t.translation_m),
                    rotation=_quaternion(m, t.rotation_xyzw),
                )
                for t in transforms
            ]
        )
        self._log(TF_TOPIC, "FrameTransforms", time_s, _same, msg)

    def pose(
        self,
        topic: str,
        time_s: float,
        position_m,
        rotation_xyzw=(0.0, 0.0, 0.0, 1.0),
        *,
        frame_id: str = WORLD_FRAME,
    ) -> None:
        """A pose (position (3,) m, rotation (x, y, z, w)) in ``frame_id`` as PoseInFrame."""
        m = self._msg
        pose = m.Pose(position=_vector3(m, position_m), orientation=_quaternion(m, rotation_xyzw))
        msg = m.PoseInFrame(timestamp=self._stamp(time_ns(time_s)), frame_id=frame_id, pose=pose)
        self._log(topic, "PoseInFrame", time_s, _same, msg)

    def location(
        self, topic: str, time_s: float, position_enu_m, *, frame_id: str, heading_rad=None
    ) -> None:
        """A LocationFix (WGS84 degrees; altitude = ENU z, m) of an ENU position (2,) or (3,)."""
        p = np.asarray(position_enu_m, dtype=np.float64).ravel()
        lat, lon = self._frame.enu_to_latlon(float(p[0]), float(p[1]))
        # Foxglove's heading: degrees clockwise from north; ENU yaw: counter-clockwise from east.
        heading = None if heading_rad is None else (90.0 - math.degrees(heading_rad)) % 360.0
        msg = self._msg.LocationFix(
            timestamp=self._stamp(time_ns(time_s)),
            frame_id=frame_id,
            latitude=float(lat),
            longitude=float(lon),
            altitude=float(p[2]) if p.size > 2 else 0.0,
            heading=heading,
        )
        self._log(topic, "LocationFix", time_s, _same, msg)

    def grid(
        self,
        topic: str,
        time_s: float,
        maps: Mapping[str, np.ndarray],
        *,
        cell_m: float,
        corner_enu_m: tuple[float, float],
        frame_id: str = WORLD_FRAME,
    ) -> None:
        """Per-cell maps, each ``(n, m)`` indexed ``[i east, j north]``, as one Grid message.

        Each map is a float32 field of that name; ``corner_enu_m`` is the (x, y) m of the
        outer corner of cell (0, 0) (west, south), ``cell_m`` the cells' side in metres.
        """
        m = self._msg
        names = list(maps)
        if not names:
            raise ValueError("maps must hold at least one (n, m) map")
        arrays = [np.asarray(maps[k], dtype=np.float64) for k in names]
        shape = arrays[0].shape
        if len(shape) != 2 or any(a.shape != shape for a in arrays):
            shapes = {k: a.shape for k, a in zip(names, arrays, strict=True)}
            raise ValueError(f"maps must be 2-D arrays of one shape, got {shapes}")
        # Rows run north (j), columns east (i): Foxglove's row-major (y-major) order.
        cells = np.stack([a.T for a in arrays], axis=-1).astype("<f4")
        width = 4 * len(names)
        fields = [
            m.PackedElementField(name=k, offset=4 * i, type=m.PackedElementFieldNumericType.Float32)
            for i, k in enumerate(names)
        ]
        msg = m.Grid(
            timestamp=self._stamp(time_ns(time_s)),
            frame_id=frame_id,
            pose=m.Pose(
                position=_vector3(m, (corner_enu_m[0], corner_enu_m[1], 0.0)),
                orientation=_quaternion(m, (0.0, 0.0, 0.0, 1.0)),
            ),
            column_count=int(shape[0]),
            cell_size=m.Vector2(x=float(cell_m), y=float(cell_m)),
            row_stride=width * int(shape[0]),
            cell_stride=width,
            fields=fields,
            data=cells.tobytes(),
        )
        self._log(topic, "Grid", time_s, _same, msg)

    def log(
        self, time_s: float, message: str, *, level: str = "info", name: str = "", topic=LOG_TOPIC
    ) -> None:
        """A Log message (``level`` one of debug, info, warning, error, fatal) at ``time_s``."""
        if level not in _LEVELS:
            raise ValueError(f"level must be one of {', '.join(_LEVELS)}, got {level!r}")
        lv = getattr(self._msg.LogLevel, level.capitalize())
        msg = self._msg.Log(
            timestamp=self._stamp(time_ns(time_s)), level=lv, message=message, name=name
        )
        self._log(topic, "Log", time_s, _same, msg)


def _annotations(m, stamp, circles, boxes, texts) -> Any:
    """The ImageAnnotations message of :class:`Circle`, :class:`Box` and :class:`Text` items."""
    fox_circles = [
        m.CircleAnnotation(
            timestamp=stamp,
            position=m.Point2(x=float(c.center_px[0]), y=float(c.center_px[1])),
            diameter=2.0 * float(c.radius_px),
            thickness=float(c.thickness_px),
            outline_color=m.Color(**_rgba(c.color)),
            fill_color=m.Color(r=0.0, g=0.0, b=0.0, a=0.0),
        )
        for c in circles
    ]
    points = []
    for b in boxes:
        x, y, w, h = (float(v) for v in b.box_px)
        corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
        points.append(
            m.PointsAnnotation(
                timestamp=stamp,
                type=m.PointsAnnotationType.LineLoop,
                points=[m.Point2(x=px, y=py) for px, py in corners],
                outline_color=m.Color(**_rgba(b.color)),
                thickness=float(b.thickness_px),
            )
        )
    fox_texts = [
        m.TextAnnotation(
            timestamp=stamp,
            position=m.Point2(x=float(t.position_px[0]), y=float(t.position_px[1])),
            text=str(t.text),
            font_size=float(t.font_size_px),
            text_color=m.Color(**_rgba(t.color)),
            background_color=m.Color(r=0.0, g=0.0, b=0.0, a=0.5),
        )
        for t in texts
    ]
    return m.ImageAnnotations(circles=fox_circles, points=points, texts=fox_texts)


def _same(message: Any) -> Any:
    return message


def _write(channel, ns: int, build, args) -> None:
    channel.log(build(*args), log_time=ns)


def _uint8_image(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.dtype != np.uint8 or not (img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 3)):
        raise ValueError(f"image must be HxWx3 or HxW uint8, got {img.dtype} {img.shape}")
    return img


def _rgba(color: Rgba) -> dict[str, float]:
    r, g, b, a = (float(v) for v in color)
    return {"r": r, "g": g, "b": b, "a": a}


def _vector3(m, v) -> Any:
    return m.Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quaternion(m, q) -> Any:
    return m.Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))
