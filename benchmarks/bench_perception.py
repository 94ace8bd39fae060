"""Perception speed at 640x480 on one thread: medians over N runs, and the target ratios.

    python benchmarks/bench_perception.py [--runs 100] [--seed 0]

* ``SaliencyModel.compute`` with the default parameters (3 channels, on/off, centre 4 against
  surrounds 5-7, uniqueness scaling, weighted fusion)
  against ``cv2.saliency.StaticSaliencyFineGrained`` on the same frame: target <= 0.05 (2 ms).
* ``find_objects`` on the saliency of the 30 m frame: one threshold, and refined with a
  recalled box (four thresholds, nests resolved): target <= 0.7 ms.
* ``HelipadDetector.detect`` on frames of the pad at 15 m and 4 m, and on empty sea:
  target <= 3 ms.
* ``MarkerPoseEstimator.estimate`` against ``ArucoDetector.detectMarkers`` alone (the same
  detector, so the same corner refinement) on a deck-camera frame: target <= 1.5.
* ``frame_defect`` (blank, over-exposed or torn: every down-camera frame) on the 30 m frame,
  whole and torn (the rows below 200 shifted 60 px sideways); no target.

The two timed calls of each pair alternate, so both see the same machine load.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from saliency_landing.camera import downward_camera, upward_camera
from saliency_landing.perception import (
    HelipadDetector,
    MarkerPoseEstimator,
    SaliencyModel,
    find_objects,
    helipad_pattern,
)
from saliency_landing.perception.frames import frame_defect


def sea_frame(rng: np.random.Generator, shape=(480, 640)) -> np.ndarray:
    """A textured sea with glints and sensor noise."""
    h, w = shape
    img = np.empty((h, w, 3), np.float32)
    img[:] = (105, 80, 35)
    for sigma, amp in ((1.5, 7.0), (12.0, 10.0)):
        field = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
        img += (amp * field / field.std())[:, :, None]
    for _ in range(80):
        cv2.circle(img, (int(rng.uniform(0, w)), int(rng.uniform(0, h))), 1, (240, 240, 240), -1)
    return np.clip(img, 0, 255).astype(np.uint8)


def asv_frame(rng: np.random.Generator, altitude_m: float, centre=(330.0, 250.0)) -> np.ndarray:
    """The white ASV with the 1 m helipad seen by the downward camera from ``altitude_m``."""
    img = sea_frame(rng)
    size = downward_camera().size_px(1.0, altitude_m)
    cx, cy = centre
    hull = cv2.boxPoints(((cx, cy), (3 * size, 2 * size), 20.0)).astype(np.int32)
    cv2.fillPoly(img, [hull], (245, 250, 250), cv2.LINE_AA)
    n = math.ceil(size)
    pad = helipad_pattern(n).astype(np.float32) * (225 / 255) + 20
    M = cv2.getRotationMatrix2D(((n - 1) / 2, (n - 1) / 2), 20.0, size / n)
    M[:, 2] += np.array([cx, cy]) - (n - 1) / 2
    warped = cv2.warpAffine(pad, M, img.shape[1::-1])
    cover = cv2.warpAffine(np.ones_like(pad), M, img.shape[1::-1])[:, :, None]
    img = img * (1 - cover) + warped[:, :, None] * cover
    img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 0.8)
    img += rng.normal(0, 4, img.shape).astype(np.float32)
    return np.clip(img, 0, 255).astype(np.uint8)


def marker_frame(rng: np.random.Generator, camera, size_m: float) -> np.ndarray:
    """The UAV's ArUco marker 2 m above the deck camera, on a light sky, with noise."""
    h, w = camera.height, camera.width
    grid = np.stack(np.meshgrid(np.arange(w), np.arange(h)), -1).reshape(-1, 2).astype(np.float64)
    rays = np.c_[camera.undistort_points(grid), np.ones(len(grid))]
    tilt, _ = cv2.Rodrigues(np.array([0.15, -0.1, 0.0]))
    R = tilt @ np.diag([1.0, -1.0, -1.0])
    t = np.array([0.3, -0.2, 2.0])
    n = R[:, 2]
    s = (n @ t) / (rays @ n)
    q = (rays * s[:, None] - t) @ R
    side = 60
    code = cv2.aruco.generateImageMarker(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), 7, side
    )
    tex = cv2.copyMakeBorder(code, side, side, side, side, cv2.BORDER_CONSTANT, value=255)
    col = ((q[:, 0] / size_m + 0.5) * side - 0.5 + side).astype(np.float32).reshape(h, w)
    row = ((0.5 - q[:, 1] / size_m) * side - 0.5 + side).astype(np.float32).reshape(h, w)
    val = cv2.remap(tex.astype(np.float32), col, row, cv2.INTER_LINEAR, borderValue=255.0)
    plate = ((np.abs(q[:, 0]) < 0.8 * size_m) & (np.abs(q[:, 1]) < 0.8 * size_m)).reshape(h, w)
    sky = 150 + 40 * np.linspace(0, 1, h, dtype=np.float32)[:, None]
    img = np.where(plate, 20 + val * (215 / 255), sky) + rng.normal(0, 2.0, (h, w))
    return cv2.cvtColor(np.clip(img, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)


def paired_medians(a, b, runs: int) -> tuple[float, float]:
    """Median seconds of ``a()`` and ``b()``, timed alternately ``runs`` times after a warm-up."""
    for _ in range(3):
        a(), b()
    ta, tb = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        a()
        t1 = time.perf_counter()
        b()
        t2 = time.perf_counter()
        ta.append(t1 - t0)
        tb.append(t2 - t1)
    return statistics.median(ta), statistics.median(tb)


def median_time(f, runs: int) -> float:
    for _ in range(3):
        f()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100, help="timed runs per figure (>= 50)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.runs < 50:
        parser.error(f"--runs must be >= 50, got {args.runs}")
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    runs = args.runs
    print(f"OpenCV {cv2.__version__}, 1 thread, 640x480, median of {runs} runs, seed {args.seed}")
    print()

    frame30 = asv_frame(rng, 30.0)
    model = SaliencyModel()
    weights = np.array([0.6, 1.8, 1.2])
    fine = cv2.saliency.StaticSaliencyFineGrained_create()
    t_ours, t_ref = paired_medians(
        lambda: model.compute(frame30, weights), lambda: fine.computeSaliency(frame30), runs
    )

    maps30 = model.compute(frame30, weights)
    down = downward_camera()
    hull_box = (0, 0, round(down.size_px(3.0, 30.0)), round(down.size_px(2.0, 30.0)))  # 3 x 2 m
    objects = {
        label: (median_time(lambda box=box: find_objects(maps30, recalled_box_px=box), runs), box)
        for label, box in (("one threshold", None), ("refined, recalled box", hull_box))
    }

    torn30 = frame30.copy()
    torn30[200:] = np.roll(frame30[200:], 60, axis=1)
    defects = {
        label: (median_time(lambda img=img: frame_defect(img), runs), frame_defect(img))
        for label, img in (("whole frame", frame30), ("torn frame", torn30))
    }

    detector = HelipadDetector(downward_camera())
    helipad = {}
    for label, img, alt in (
        ("pad at 15 m", asv_frame(rng, 15.0), 15.0),
        ("pad at 4 m", asv_frame(rng, 4.0), 4.0),
        ("empty sea, 10 m", sea_frame(rng), 10.0),
    ):
        found = detector.detect(img, alt)
        helipad[label] = (
            median_time(lambda img=img, alt=alt: detector.detect(img, alt), runs),
            found,
        )

    camera = upward_camera()
    estimator = MarkerPoseEstimator(camera, 0.3)
    deck = marker_frame(rng, camera, 0.3)
    grey = cv2.cvtColor(deck, cv2.COLOR_BGR2GRAY)
    pose = estimator.estimate(deck)
    t_est, t_det = paired_medians(
        lambda: estimator.estimate(deck),
        lambda: estimator.detector.detectMarkers(cv2.cvtColor(deck, cv2.COLOR_BGR2GRAY)),
        runs,
    )
    t_est_grey, t_det_grey = paired_medians(
        lambda: estimator.estimate(grey), lambda: estimator.detector.detectMarkers(grey), runs
    )

    rows = [
        ("SaliencyModel.compute", t_ours, f"{t_ours / t_ref:.3f} of FineGrained", "<= 0.05"),
        ("StaticSaliencyFineGrained", t_ref, "reference", ""),
    ]
    for label, (t, box) in objects.items():
        n = len(find_objects(maps30, recalled_box_px=box))
        rows.append((f"find_objects, {label}", t, f"{n} objects", "<= 0.7 ms"))
    for label, (t, defect) in defects.items():
        rows.append((f"frame_defect, {label}", t, str(defect), ""))
    for label, (t, found) in helipad.items():
        note = "found" if found is not None else "none"
        rows.append((f"HelipadDetector.detect, {label}", t, note, "<= 3 ms"))
    rows += [
        (
            "MarkerPoseEstimator.estimate (BGR)",
            t_est,
            f"{t_est / t_det:.2f}x detectMarkers",
            "<= 1.5x",
        ),
        ("ArucoDetector.detectMarkers (BGR->grey)", t_det, "reference", ""),
        (
            "MarkerPoseEstimator.estimate (grey)",
            t_est_grey,
            f"{t_est_grey / t_det_grey:.2f}x",
            "<= 1.5x",
        ),
        ("ArucoDetector.detectMarkers (grey)", t_det_grey, "reference", ""),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"{'call':{width}}  {'median ms':>9}  {'ratio / result':24}  target")
    for name, t, note, target in rows:
        print(f"{name:{width}}  {t * 1e3:9.3f}  {note:24}  {target}")
    if pose is not None:
        print()
        print(f"marker pose: {np.round(pose.position_m, 4).tolist()} m (true [0.3, -0.2, 2.0])")


if __name__ == "__main__":
    main()
