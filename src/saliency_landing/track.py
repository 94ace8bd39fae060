"""Perception on recorded or live imagery: the mission's pipelines run frame by frame.

``--camera down`` (:class:`DownPipeline`): the saliency (eq. 1-8) with the appearance
recalled for the altitude (or uniform weights), the objects of interest and their values
(eq. 9-11) filtered as the mission filters them, the helipad detector (eq. 12-13), and the
ground position of each object and of the helipad when a flight log gives the UAV's
position and yaw (the nadir camera is gimbal-stabilised: roll and pitch are logged, not
used). ``learn`` learns the appearance memory as the takeoff does (eq. 7-8): below
``a_m`` the detector's pad box, above it CamShift's. ``--camera up`` (:class:`UpPipeline`):
the deck camera's marker pose (Sec. VI).

:func:`run_track` writes ``frames.jsonl`` (one line a frame, as it comes), an annotated
H.264 ``track.mp4`` and ``summary.json``; on Ctrl-C or a bad frame the files written so far
stay valid and the summary says how the run ended.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .camera import CAM_FROM_DECK, FisheyeCamera, PinholeCamera
from .config import Params
from .errors import ConfigError, SaliencyLandingError
from .geo import LocalFrame
from .interfaces.flightlog import AlignedLog, LogSample
from .interfaces.ports import Frame
from .interfaces.video import FrameSource, Mp4Writer
from .mission.looking import plausible_objects
from .mission.motion import pad_box
from .perception.appearance import AppearanceMemory
from .perception.helipad import HelipadDetection, HelipadDetector
from .perception.marker import MarkerPose, MarkerPoseEstimator
from .perception.objects import SalientObject, find_objects
from .perception.saliency import SaliencyMaps, SaliencyModel
from .perception.tracking import SaliencyTracker

FRAMES_FILE = "frames.jsonl"
VIDEO_FILE = "track.mp4"
SUMMARY_FILE = "summary.json"
APPEARANCE_FILE = "appearance.npz"
#: Below this altitude (m) the detector and the ground geometry are not run.
MIN_ALTITUDE_M = 0.3
_FOV_DOWN_DEG = 69.0  #: diagonal field of view of the default downward camera
_FOV_UP_DEG = 120.0  #: horizontal field of view of the default upward camera

Camera = PinholeCamera | FisheyeCamera


def default_camera(kind: str, width: int, height: int) -> Camera:
    """The paper's camera for ``kind`` ("down" or "up") at ``width`` x ``height`` px."""
    if kind == "down":
        return PinholeCamera.from_fov(width, height, _FOV_DOWN_DEG)
    return FisheyeCamera.from_fov(width, height, _FOV_UP_DEG)


def calibrated_camera(kind: str, camera: Camera, name: str, width: int, height: int) -> Camera:
    """``camera`` (from the calibration file ``name``) if it fits ``kind`` and the frames'
    size (px), else ``ConfigError`` naming the file."""
    if (camera.width, camera.height) != (width, height):
        raise ConfigError(
            f"--calibration = {name!r}: image size {camera.width}x{camera.height} differs from "
            f"the frames' {width}x{height}"
        )
    if kind == "down" and not isinstance(camera, PinholeCamera):
        raise ConfigError(
            f"--calibration = {name!r}: the downward camera must be a pinhole model, got fisheye"
        )
    return camera


# --------------------------------------------------------------------------- appearance files


def save_appearance(memory: AppearanceMemory, path: str | Path) -> Path:
    """Write ``memory`` as ``.npz``: ``weights`` (N, K), ``box_px`` (N, 4) int, ``altitude_m``
    (N,) m, ``current_weights`` (K,), ``map_names`` (K,) and the header (format, version,
    params as JSON). :func:`load_appearance` reads it back."""
    d = memory.to_dict()
    k = len(d["map_names"])
    entries = d["entries"]
    p = Path(path)
    np.savez(
        p,
        format=np.array(d["format"]),
        version=np.array(d["version"]),
        params=np.array(json.dumps(d["params"])),
        map_names=np.array(d["map_names"]),
        current_weights=np.array(d["current_weights"], np.float64),
        weights=np.array([e["weights"] for e in entries], np.float64).reshape(-1, k),
        box_px=np.array([e["box_px"] for e in entries], np.int64).reshape(-1, 4),
        altitude_m=np.array([e["altitude_m"] for e in entries], np.float64),
    )
    return p


def load_appearance(path: str | Path, map_names: tuple[str, ...]) -> AppearanceMemory:
    """An appearance memory from a :func:`save_appearance` ``.npz`` (or the JSON of
    ``AppearanceMemory.save``), validated; ``ConfigError`` naming the file and the field."""
    p = Path(path)
    name = str(p)
    try:
        if p.suffix.lower() == ".json":
            memory = AppearanceMemory.load(p)
        else:
            with np.load(p, allow_pickle=False) as z:
                entries = [
                    {"weights": w.tolist(), "box_px": b.tolist(), "altitude_m": float(a)}
                    for w, b, a in zip(z["weights"], z["box_px"], z["altitude_m"], strict=True)
                ]
                memory = AppearanceMemory.from_dict(
                    {
                        "format": str(z["format"]),
                        "version": int(z["version"]),
                        "params": json.loads(str(z["params"])),
                        "map_names": [str(v) for v in z["map_names"]],
                        "current_weights": z["current_weights"].tolist(),
                        "entries": entries,
                    }
                )
    except FileNotFoundError:
        raise ConfigError(f"--appearance = {name!r}: no such file") from None
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"--appearance = {name!r}: {exc}") from None
    if memory.map_names != tuple(map_names):
        raise ConfigError(
            f"--appearance = {name!r}: map_names = {list(memory.map_names)}: the saliency "
            f"parameters weight the maps {list(map_names)}"
        )
    return memory


# --------------------------------------------------------------------------- per-frame results


@dataclass
class FrameResult:
    """What one frame gave: its ``frames.jsonl`` line and what the annotation draws."""

    record: dict[str, Any]
    maps: SaliencyMaps | None = None
    objects: list[SalientObject] = field(default_factory=list)
    detection: HelipadDetection | None = None
    marker: MarkerPose | None = None
    learn_box: tuple[int, int, int, int] | None = None


def _r(values, n: int = 2) -> list[float]:
    return [round(float(v), n) for v in values]


class _Ground:
    """Pixels to ground points (ENU m, WGS84 deg) from the logged position and yaw."""

    def __init__(self, camera: PinholeCamera, frame: LocalFrame | None):
        self.camera = camera
        self.frame = frame

    def __call__(self, pixel, altitude_m: float, sample: LogSample | None) -> dict[str, Any]:
        """``ground_enu_m`` (2,) and ``lat_deg``/``lon_deg`` of ``pixel`` (x, y), or Nones."""
        out: dict[str, Any] = {"ground_enu_m": None, "lat_deg": None, "lon_deg": None}
        if sample is None or sample.position_enu_m is None or sample.yaw_rad is None:
            return out
        cam = self.camera
        px = np.asarray(pixel, np.float64).reshape(1, 2)
        if np.any(cam.dist):  # the ground geometry is that of the undistorted image
            n = cam.undistort_points(px)
            px = n * [cam.K[0, 0], cam.K[1, 1]] + [cam.K[0, 2], cam.K[1, 2]]
        g = cam.pixel_to_ground(
            px, altitude_m=altitude_m, position_enu=sample.position_enu_m, yaw_rad=sample.yaw_rad
        )[0]
        out["ground_enu_m"] = _r(g, 3)
        if self.frame is not None:
            lat, lon = self.frame.enu_to_latlon(float(g[0]), float(g[1]))
            out["lat_deg"], out["lon_deg"] = round(float(lat), 7), round(float(lon), 7)
        return out


class DownPipeline:
    """The downward camera's perception, as the mission runs it (module docstring)."""

    def __init__(
        self,
        camera: PinholeCamera,
        params: Params,
        *,
        template=None,
        memory: AppearanceMemory | None = None,
        learn: bool = False,
        frame: LocalFrame | None = None,
    ):
        self.camera = camera
        self.params = params
        self.saliency = SaliencyModel(params.saliency)
        if template is None:
            self.detector = HelipadDetector(camera, params.helipad)
        else:
            self.detector = HelipadDetector(camera, params.helipad, template)
        self.memory = memory or AppearanceMemory(params.appearance, self.saliency.map_names)
        self.learn = learn
        self.tracker = SaliencyTracker(params.tracking)
        self._tracking = False  #: the learning box comes from CamShift after a detection
        self._ground = _Ground(camera, frame)

    def plausible(self, objects: list[SalientObject], entry) -> list[SalientObject]:
        """Objects clear of the border whose box is like the recalled one (eq. 10 >= floor)."""
        mp, cam = self.params.mission, self.camera
        out = plausible_objects(objects, mp, cam.width, cam.height, recalled=entry is not None)
        return out[: mp.max_objects_per_site]

    def process(self, frame: Frame, altitude_m: float, sample: LogSample | None) -> FrameResult:
        """Perception of one frame seen from ``altitude_m`` m above the surface."""
        high = altitude_m >= MIN_ALTITUDE_M
        entry = self.memory.recall(altitude_m) if high and len(self.memory) else None
        if self.learn:
            weights = self.memory.current_weights
        else:
            weights = None if entry is None else entry.weights
        maps = self.saliency.compute(frame.image, weights=weights)
        recalled = None if entry is None else entry.box_px
        objects = self.plausible(
            find_objects(maps, recalled_box_px=recalled, params=self.params.objects), entry
        )
        detection = self.detector.detect(frame.image, altitude_m) if high else None
        result = FrameResult(record={}, maps=maps, objects=objects, detection=detection)
        if self.learn:
            self._learn(result, maps, altitude_m)
        result.record = self._record(result, altitude_m, sample, high)
        return result

    def _learn(self, result: FrameResult, maps: SaliencyMaps, altitude_m: float) -> None:
        """The takeoff's learning step (eq. 7-8): the pad's box, then ``memory.observe``."""
        mp = self.params.mission
        if altitude_m < mp.learn_min_altitude_m:
            return
        box = None
        if altitude_m <= mp.a_m and result.detection is not None:
            box = pad_box(result.detection)
            self.tracker.init(box)
            self._tracking = True
        if box is None and self._tracking:
            pad_px = self.camera.size_px(self.params.helipad.size_m, altitude_m)
            track = self.tracker.update(maps, max_size_px=(2.5 * pad_px + 8.0,) * 2)
            if not track.lost:
                box = track.box_px
        if box is not None and self.memory.observe(maps, box, altitude_m):
            result.learn_box = tuple(int(v) for v in box)

    def _record(self, result: FrameResult, altitude_m, sample, high: bool) -> dict[str, Any]:
        ground = self._ground if high else (lambda *a: {})
        objects = []
        for o in result.objects:
            objects.append(
                {
                    "box_px": list(o.box_px),
                    "centroid_px": _r(o.centroid_px),
                    "value": round(o.value, 4),
                    "mean_saliency": round(o.mean_saliency, 4),
                    "box_similarity": round(o.box_similarity, 4),
                    "surround_ratio": round(o.surround_ratio, 4),
                    "worth": o.value >= self.params.mission.min_object_value,
                    **ground(o.centroid_px, altitude_m, sample),
                }
            )
        det = result.detection
        helipad = None
        if det is not None:
            helipad = {
                "center_px": _r(det.center_px),
                "radius_px": round(det.radius_px, 2),
                "d": round(det.dissimilarity, 4),
                **ground(det.center_px, altitude_m, sample),
            }
        record = {"objects": objects, "helipad": helipad}
        if self.learn:
            record["learned_box_px"] = None if result.learn_box is None else list(result.learn_box)
        return record


class UpPipeline:
    """The deck camera's marker pose (Sec. VI), as the station estimates it."""

    def __init__(self, camera: Camera, params: Params):
        mk = params.marker
        self.estimator = MarkerPoseEstimator(camera, mk.size_m, mk.dictionary, mk)

    def process(self, frame: Frame) -> FrameResult:
        """The marker's pose in one upward frame: camera frame and deck frame (x bow, y port,
        z up) metres, Rodrigues vector, id and RMS reprojection error (px)."""
        pose = self.estimator.estimate(frame.image)
        marker = None
        if pose is not None:
            marker = {
                "id": pose.marker_id,
                "position_camera_m": _r(pose.position_m, 4),
                "position_deck_m": _r(CAM_FROM_DECK.T @ pose.position_m, 4),
                "rvec": _r(pose.rvec, 4),
                "reprojection_error_px": round(float(pose.reprojection_error_px), 3),
                "corners_px": [_r(c) for c in pose.corners_px],
            }
        return FrameResult(record={"marker": marker}, marker=pose)


# --------------------------------------------------------------------------- annotation

_GREEN = (0, 200, 0)
_GREY = (160, 160, 160)
_RED = (0, 0, 255)
_YELLOW = (0, 220, 255)
_WHITE = (255, 255, 255)


def annotate(image: np.ndarray, result: FrameResult, header: str) -> np.ndarray:
    """A copy of ``image`` (HxWx3 uint8 BGR) with the objects' boxes (best thickest), the
    helipad's ring and d, the marker's outline, the learning box, a saliency inset (top
    right, a quarter of the width) and ``header`` (top left)."""
    out = image.copy()
    for k, o in enumerate(result.objects):
        x, y, w, h = o.box_px
        colour = _GREEN if k == 0 else _GREY
        cv2.rectangle(out, (x, y), (x + w, y + h), colour, 2 if k == 0 else 1)
        cv2.putText(out, f"{o.value:.2f}", (x, max(10, y - 3)), 0, 0.4, colour, 1, cv2.LINE_AA)
    if result.learn_box is not None:
        x, y, w, h = result.learn_box
        cv2.rectangle(out, (x, y), (x + w, y + h), _YELLOW, 1)
    det = result.detection
    if det is not None:
        c = (round(det.center_px[0]), round(det.center_px[1]))
        cv2.circle(out, c, max(1, round(det.radius_px)), _RED, 2, cv2.LINE_AA)
        cv2.drawMarker(out, c, _RED, cv2.MARKER_CROSS, 10, 1)
        label = (c[0] + round(det.radius_px) + 4, c[1])
        cv2.putText(out, f"d={det.dissimilarity:.2f}", label, 0, 0.45, _RED, 1, cv2.LINE_AA)
    if result.marker is not None:
        pts = np.round(result.marker.corners_px).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, _RED, 2, cv2.LINE_AA)
        z = float(result.marker.position_m[2])
        tl = tuple(int(v) for v in pts[0, 0])
        text = f"id {result.marker.marker_id} z={z:.2f} m"
        cv2.putText(out, text, tl, 0, 0.5, _RED, 1, cv2.LINE_AA)
    if result.maps is not None:
        _inset(out, result.maps.saliency)
    cv2.putText(out, header, (6, 16), 0, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, header, (6, 16), 0, 0.45, _WHITE, 1, cv2.LINE_AA)
    return out


def _inset(out: np.ndarray, saliency: np.ndarray) -> None:
    """Draw the saliency map (float32 in [0, 1]) as a colour inset in the top-right corner."""
    H, W = out.shape[:2]
    w = max(8, W // 4)
    h = max(8, round(w * saliency.shape[0] / saliency.shape[1]))
    if w + 2 > W or h + 2 > H:
        return
    s8 = cv2.resize(np.clip(saliency * 255.0, 0, 255).astype(np.uint8), (w, h))
    out[1 : h + 1, W - w - 1 : W - 1] = cv2.applyColorMap(s8, cv2.COLORMAP_INFERNO)
    cv2.rectangle(out, (W - w - 2, 0), (W - 1, h + 1), _WHITE, 1)


# --------------------------------------------------------------------------- the run


@dataclass(frozen=True, eq=False)
class TrackOptions:
    """How to run :func:`run_track`.

    ``camera`` "down" needs ``altitude_m`` (m above the surface) or ``log``; ``template`` a
    :class:`~saliency_landing.perception.helipad.HelipadTemplate` (None: the parameters');
    ``appearance`` a learned memory, or ``learn`` to learn one; ``recorder`` an open MCAP
    recorder (``interfaces.recording.McapRecorder``) or None.
    """

    camera: str = "down"
    altitude_m: float | None = None
    log: AlignedLog | None = None
    params: Params = field(default_factory=Params)
    template: Any = None
    appearance: AppearanceMemory | None = None
    learn: bool = False
    progress: bool = False
    recorder: Any = None
    input_name: str = ""

    def __post_init__(self):
        if self.camera not in ("down", "up"):
            raise ConfigError(f"--camera = {self.camera!r}: must be 'down' or 'up'")
        if self.altitude_m is not None and self.log is not None:
            raise ConfigError("--altitude and --log: give one of them, not both")
        if self.altitude_m is not None and not (
            math.isfinite(self.altitude_m) and self.altitude_m > 0
        ):
            raise ConfigError(f"--altitude = {self.altitude_m!r}: must be a finite number > 0 m")
        if self.camera == "down" and self.altitude_m is None and self.log is None:
            raise ConfigError(
                "--altitude / --log: the downward pipeline needs the altitude: give "
                "--altitude M or --log FILE"
            )
        if self.learn and self.appearance is not None:
            raise ConfigError("--learn and --appearance: give one of them, not both")
        if self.learn and self.camera != "down":
            raise ConfigError("--learn: learns the downward camera's appearance (--camera down)")


class _Run:
    """One :func:`run_track`: the pipeline, the output files and the counters."""

    def __init__(self, source: FrameSource, out_dir: Path, options: TrackOptions):
        self.source, self.out_dir, self.options = source, out_dir, options
        self.frames = 0
        self.first_s: float | None = None
        self.last_s: float | None = None
        self.counts = {"helipad": 0, "objects": 0, "marker": 0, "learned": 0}
        self.pipeline: DownPipeline | UpPipeline | None = None
        self.writer: Mp4Writer | None = None

    def build(self, camera: Camera) -> None:
        """The pipeline for ``camera`` and the video writer (even width and height)."""
        o = self.options
        if o.camera == "down":
            frame = o.log.log.frame if o.log is not None else None
            self.pipeline = DownPipeline(
                camera,
                o.params,
                template=o.template,
                memory=o.appearance,
                learn=o.learn,
                frame=frame,
            )
        else:
            self.pipeline = UpPipeline(camera, o.params)
        w, h = self.source.width // 2 * 2, self.source.height // 2 * 2
        self.writer = Mp4Writer(self.out_dir / VIDEO_FILE, w, h, fps=self.source.fps)

    def step(self, frame: Frame) -> dict[str, Any]:
        """Process one frame; write its video frame; return its ``frames.jsonl`` line."""
        o = self.options
        if self.pipeline is None:
            self.build(frame.camera)
        sample = o.log.at(frame.time_s) if o.log is not None else None
        altitude = o.altitude_m if sample is None else sample.altitude_m
        if isinstance(self.pipeline, DownPipeline):
            result = self.pipeline.process(frame, float(altitude), sample)
        else:
            result = self.pipeline.process(frame)
        rec = result.record
        self.counts["helipad"] += rec.get("helipad") is not None
        self.counts["objects"] += bool(rec.get("objects"))
        self.counts["marker"] += rec.get("marker") is not None
        self.counts["learned"] += rec.get("learned_box_px") is not None
        line = {
            "index": self.frames,
            "time_s": round(frame.time_s, 6),
            "altitude_m": None if altitude is None else round(float(altitude), 3),
            "vehicle": None if sample is None else sample.to_json(),
            **rec,
        }
        header = f"t {frame.time_s:.2f} s"
        if altitude is not None:
            header += f"  a {altitude:.1f} m"
        image = annotate(frame.image, result, header)
        w, h = self.writer.size
        self.writer.write(image[:h, :w], frame.time_s)
        if o.recorder is not None:
            t0 = frame.time_s if self.first_s is None else self.first_s
            _record_mcap(o.recorder, frame, result, max(0.0, frame.time_s - t0), sample)
        if self.first_s is None:
            self.first_s = frame.time_s
        self.last_s = frame.time_s
        self.frames += 1
        return line

    def summary(self, status: str, error: str | None, wall_s: float) -> dict[str, Any]:
        """The ``summary.json`` of the run so far."""
        o = self.options
        if o.log is not None:
            altitude = {"source": "log", "log": o.log.log.path, "offset_s": o.log.offset_s}
        elif o.altitude_m is not None:
            altitude = {"source": "fixed", "altitude_m": o.altitude_m}
        else:
            altitude = {"source": None}
        n = self.frames
        return {
            "input": o.input_name or self.source.name,
            "camera": o.camera,
            "status": status,
            "error": error,
            "frames": n,
            "first_time_s": self.first_s,
            "last_time_s": self.last_s,
            "altitude": altitude,
            "helipad_frames": self.counts["helipad"],
            "helipad_rate": self.counts["helipad"] / n if n else 0.0,
            "object_frames": self.counts["objects"],
            "marker_frames": self.counts["marker"],
            "learned_entries": self.counts["learned"] if o.learn else None,
            "appearance": o.appearance is not None,
            "outputs": [FRAMES_FILE, VIDEO_FILE, SUMMARY_FILE]
            + ([APPEARANCE_FILE] if o.learn else []),
            "record": None if o.recorder is None else str(o.recorder.path),
            "wall_time_s": round(wall_s, 3),
            "frames_per_s": round(n / wall_s, 2) if wall_s > 0 else None,
        }


def _record_mcap(recorder, frame: Frame, result: FrameResult, t: float, sample) -> None:
    """One frame's image, saliency, detections and (with a log) the UAV's pose, to MCAP at
    ``t`` s (>= 0), on the topics the simulator's recordings use."""
    from .interfaces.recording import Box, Circle, quaternion_from_rpy

    cam = "/down_camera" if result.marker is None and result.maps is not None else "/up_camera"
    frame_id = cam[1:]
    recorder.image(f"{cam}/image", t, frame.image, frame_id=frame_id)
    if result.maps is not None:
        recorder.saliency(f"{cam}/saliency", t, result.maps.saliency, frame_id=frame_id)
    boxes = [Box(o.box_px) for o in result.objects]
    circles = []
    if result.detection is not None:
        circles.append(Circle(result.detection.center_px, result.detection.radius_px))
    if result.marker is not None:
        xs, ys = result.marker.corners_px[:, 0], result.marker.corners_px[:, 1]
        box = (xs.min(), ys.min(), xs.max() - xs.min(), ys.max() - ys.min())
        boxes.append(Box(tuple(float(v) for v in box)))
    recorder.annotations(f"{cam}/annotations", t, circles=circles, boxes=boxes)
    if sample is not None and sample.position_enu_m is not None:
        p = (*sample.position_enu_m, sample.altitude_m)
        rpy = (sample.roll_rad or 0.0, sample.pitch_rad or 0.0, sample.yaw_rad or 0.0)
        recorder.pose("/uav/pose", t, p, quaternion_from_rpy(*rpy))
        recorder.location("/uav/location", t, p, frame_id="uav", heading_rad=sample.yaw_rad)


def run_track(source: FrameSource, out_dir: str | Path, options: TrackOptions) -> dict[str, Any]:
    """Run the pipeline on every frame of ``source``; write the outputs to ``out_dir``.

    Returns the summary (also ``summary.json``). A ``SaliencyLandingError`` (a bad frame, a
    frame outside the log) or Ctrl-C ends the run with the files so far complete, the
    summary's ``status`` "failed" or "interrupted", and is raised again.
    """
    from tqdm import tqdm

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if options.log is not None:
        options.log.check_span(source.start_s, source.last_s)
    run = _Run(source, out, options)
    status, error = "completed", None
    start = time.perf_counter()  # the summary's wall time only; no logic reads it
    bar = tqdm(
        total=source.frame_count, unit="frame", disable=not options.progress, file=sys.stderr
    )
    try:
        with (out / FRAMES_FILE).open("w", encoding="utf-8") as fh:
            for frame in source:
                fh.write(json.dumps(run.step(frame)) + "\n")
                fh.flush()
                bar.update()
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    except SaliencyLandingError as exc:
        status, error = "failed", str(exc)
        raise
    finally:
        bar.close()
        if run.writer is not None:
            run.writer.close()
        if options.learn and isinstance(run.pipeline, DownPipeline):
            save_appearance(run.pipeline.memory, out / APPEARANCE_FILE)
        summary = run.summary(status, error, time.perf_counter() - start)
        (out / SUMMARY_FILE).write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary
