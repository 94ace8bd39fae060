"""``track`` end to end at 640x480 on one core: decode, perception, annotate, encode.

    python benchmarks/bench_track.py [--frames 150] [--repeats 3] [--camera down]

Renders a hover clip over the helipad (sea state 2, 10 m) with the simulator, writes it as
H.264, then runs :func:`saliency_landing.track.run_track` on it ``--repeats`` times pinned
to one CPU core (OpenCV single-threaded) and prints the median frames/s (goal: >= 30, the
camera's rate), then where the time goes: decode, perception (saliency, objects, helipad
detector), annotation and encoding, each timed alone over the same frames (median ms a frame).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from saliency_landing.interfaces.video import Mp4Writer, VideoFileSource
from saliency_landing.sim.render import DownCameraRenderer
from saliency_landing.sim.scenario import scenario_from_dict
from saliency_landing.sim.world import World
from saliency_landing.track import DownPipeline, TrackOptions, annotate, default_camera, run_track

GOAL_FPS = 30.0


def render_clip(path: Path, frames: int) -> None:
    """A hover at 10 m over the helipad, drifting 2 m, 30 frames/s."""
    world = World(
        scenario_from_dict({"name": "bench", "surface": {"sea_state": 2}}),
        np.random.default_rng(0),
    )
    down = DownCameraRenderer(world)
    rng = np.random.default_rng(1)
    with Mp4Writer(path, 640, 480, fps=30.0) as writer:
        for k in range(frames):
            t = k / 30.0
            c = world.helipad_pose(t)[0]
            pos = [c[0] + 2 * math.sin(0.1 * k), c[1] + 1.5 * math.cos(0.07 * k), c[2] + 10.0]
            image, _ = down.render(t, pos, 0.3, [0.0, 0.0, 0.0], rng)
            writer.write(image, t)


def camera_for(w: int, h: int):
    return default_camera("down", w, h)


def stages(clip: Path, out: Path) -> dict[str, float]:
    """Median ms a frame of each stage alone: decode, perception, annotate, encode."""
    times: dict[str, list[float]] = {"decode": [], "perception": [], "annotate": [], "encode": []}
    with VideoFileSource(clip, camera_for) as source:
        frames = []
        t0 = time.perf_counter()
        for frame in source:
            t1 = time.perf_counter()
            times["decode"].append(t1 - t0)
            frames.append(frame)
            t0 = time.perf_counter()
    pipeline = DownPipeline(frames[0].camera, TrackOptions(altitude_m=10.0).params)
    results = []
    for frame in frames:
        t0 = time.perf_counter()
        results.append(pipeline.process(frame, 10.0, None))
        times["perception"].append(time.perf_counter() - t0)
    images = []
    for frame, result in zip(frames, results, strict=True):
        t0 = time.perf_counter()
        images.append(annotate(frame.image, result, f"t {frame.time_s:.2f} s  a 10.0 m"))
        times["annotate"].append(time.perf_counter() - t0)
    with Mp4Writer(out / "stage.mp4", 640, 480, fps=30.0) as writer:
        for frame, image in zip(frames, images, strict=True):
            t0 = time.perf_counter()
            writer.write(image, frame.time_s)
            times["encode"].append(time.perf_counter() - t0)
    return {k: 1e3 * statistics.median(v) for k, v in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_dir = Path(tmp)
        clip = tmp_dir / "clip.mp4"
        render_clip(clip, args.frames)
        rates = []
        for k in range(args.repeats):
            with VideoFileSource(clip, camera_for) as source:
                t0 = time.perf_counter()
                s = run_track(source, tmp_dir / f"run{k}", TrackOptions(altitude_m=10.0))
                rates.append(s["frames"] / (time.perf_counter() - t0))
        ms = stages(clip, tmp_dir)
    median = statistics.median(rates)
    verdict = "meets" if median >= GOAL_FPS else "MISSES"
    print(
        f"track end to end, 640x480, one core: median {median:.1f} frames/s over "
        f"{args.repeats} runs of {args.frames} frames ({verdict} the {GOAL_FPS:g} frames/s goal; "
        f"helipad found in {s['helipad_frames']}/{s['frames']} frames)"
    )
    total = sum(ms.values())
    for name, value in ms.items():
        print(f"  {name:<11} {value:6.2f} ms a frame ({100 * value / total:4.1f} %)")
    print(f"  {'sum':<11} {total:6.2f} ms a frame = {1e3 / total:.1f} frames/s")


if __name__ == "__main__":
    main()
