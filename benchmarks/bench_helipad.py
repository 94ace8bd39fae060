"""Helipad template and detector speed on one thread: medians over N runs.

    python benchmarks/bench_helipad.py [--runs 50]

* ``HelipadTemplate.from_image`` of a 1000x1000 BGR pad image: target <= 50 ms.
* ``HelipadDetector.detect`` (built-in template, and a template from an image) on 640x480
  frames of the pad at 4.5-15 m: target <= 3 ms.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from saliency_landing.camera import downward_camera
from saliency_landing.perception import HelipadDetector, HelipadTemplate, helipad_pattern


def frame(rng: np.random.Generator, pad: np.ndarray, altitude_m: float) -> np.ndarray:
    """A 640x480 noisy sea frame with ``pad`` (grey) seen from ``altitude_m`` metres."""
    img = np.empty((480, 640, 3), np.float32)
    img[:] = (105, 80, 35)
    field = cv2.GaussianBlur(rng.standard_normal((480, 640)).astype(np.float32), (0, 0), 3.0)
    img += (10 * field / field.std())[:, :, None]
    n, side = pad.shape[0], downward_camera().size_px(1.0, altitude_m)
    M = cv2.getRotationMatrix2D(((n - 1) / 2, (n - 1) / 2), 25.0, side / n)
    M[:, 2] += np.array([330.0, 250.0]) - (n - 1) / 2
    p = cv2.warpAffine(pad.astype(np.float32) * (225 / 255) + 20, M, (640, 480))
    cover = cv2.warpAffine(np.ones_like(pad, np.float32), M, (640, 480))[:, :, None]
    img = img * (1 - cover) + p[:, :, None] * cover + rng.normal(0, 4, img.shape)
    return np.clip(cv2.GaussianBlur(img, (0, 0), 0.8), 0, 255).astype(np.uint8)


def median_ms(fn, runs: int) -> float:
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=50)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    big = cv2.cvtColor(helipad_pattern(1000), cv2.COLOR_GRAY2BGR)
    big[helipad_pattern(1000) < 128] = (150, 70, 20)  # a blue square
    ms = median_ms(lambda: HelipadTemplate.from_image(big, 1.0), args.runs)
    print(f"from_image 1000x1000 BGR        {ms:8.2f} ms  (target <= 50)")
    cam = downward_camera()
    detectors = {
        "built-in": HelipadDetector(cam),
        "from image": HelipadDetector(cam, template=HelipadTemplate.from_image(big, 1.0)),
    }
    pad = helipad_pattern(512)
    for a in (4.5, 7.0, 10.0, 15.0):
        img = frame(rng, pad, a)
        for name, det in detectors.items():
            found = det.detect(img, a) is not None
            ms = median_ms(lambda det=det, img=img, a=a: det.detect(img, a), args.runs)
            print(f"detect {name:<10} {a:5.1f} m  {ms:8.3f} ms  found={found}  (target <= 3)")
    empty = frame(rng, np.zeros((8, 8), np.uint8), 400.0)
    ms = median_ms(lambda: detectors["built-in"].detect(empty, 10.0), args.runs)
    print(f"detect empty sea 10 m           {ms:8.3f} ms")
    assert math.isfinite(ms)


if __name__ == "__main__":
    main()
