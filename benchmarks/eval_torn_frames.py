"""Torn frames found and whole frames kept by ``perception.frames.torn_row``, and its cost.

Renders down-camera frames of the benchmark's four worlds (``bench_render.bench_worlds``:
sea with and without the glint in view, grass, calm sea) over the helipad at 30, 15, 8, 4, 2
and 1 m, six each, and upward frames 4-0.5 m under the UAV; tears each with the simulator's
``torn`` fault at a drawn row and shift, and prints how many whole frames were taken for torn
(false alarms), how many torn ones were found, and the check's time per frame (median, p95).

    python benchmarks/eval_torn_frames.py --seed 1
"""

from __future__ import annotations

import argparse
import time

import cv2
import numpy as np

from bench_render import bench_worlds
from saliency_landing.perception.frames import torn_row
from saliency_landing.sim.faults import FrameFault, corrupt_frame
from saliency_landing.sim.render import DownCameraRenderer, UpCameraRenderer


def _image(rendered) -> np.ndarray:
    return rendered[0] if isinstance(rendered, tuple) else rendered


def frames(rng: np.random.Generator):
    """``(label, image)`` of every rendered whole frame."""
    worlds = bench_worlds()
    for wi, world in enumerate(worlds):
        down = DownCameraRenderer(world)
        for a in (30.0, 15.0, 8.0, 4.0, 2.0, 1.0):
            for k in range(6):
                c, _ = world.helipad_pose(10.0 + k)
                pos = [c[0] + rng.normal(0, 0.125 * a + 0.2), c[1] + rng.normal(0, 0.5), c[2] + a]
                yaw = rng.uniform(0, 2 * np.pi)
                yield (
                    f"world {wi} down {a:g} m",
                    _image(down.render(10.0 + k, pos, yaw, [0, 0, 0], rng)),
                )
    up = UpCameraRenderer(worlds[0], marker_size_m=0.3)
    c, _ = worlds[0].helipad_pose(10.0)
    for h in (4.0, 3.0, 2.0, 1.0, 0.5):
        for k in range(4):
            pos = [c[0] + rng.normal(0, 0.3), c[1] + rng.normal(0, 0.3), c[2] + h]
            yield f"up {h:g} m", _image(up.render(10.0 + k, pos, [0.03, -0.05, 0.4], rng))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    times: dict[str, list[float]] = {"whole": [], "torn": []}
    alarms, found, n, missed = 0, 0, 0, []

    def check(img, kind: str) -> int | None:
        t0 = time.perf_counter()
        row = torn_row(img)
        times[kind].append(time.perf_counter() - t0)
        return row

    for label, img in frames(rng):
        n += 1
        if check(img, "whole") is not None:
            alarms += 1
            print(f"false alarm: {label}")
        h, w = img.shape[:2]
        row, shift = int(rng.integers(1, h - 1)), int(rng.integers(1, w // 2))
        torn = corrupt_frame(img, FrameFault("torn", tear_row=row, tear_shift_px=shift))
        if check(torn, "torn") is not None:
            found += 1
        else:
            missed.append(f"{label} (row {row}, shift {shift})")
    print(f"whole frames taken for torn: {alarms} of {n}")
    print(f"torn frames found: {found} of {n}")
    for kind, values in times.items():
        ms = 1000 * np.asarray(values)
        print(
            f"time per {kind} frame: median {np.median(ms):.3f} ms, p95 {np.percentile(ms, 95):.3f}"
        )
    print("missed: " + "; ".join(missed))


if __name__ == "__main__":
    main()
