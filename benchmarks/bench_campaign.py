"""Campaign throughput: missions per hour with 1 worker (in-process) and 2 (process pool).

    python benchmarks/bench_campaign.py [--missions 50] [--repeats 1] [--scenario paper-moving-asv]
        [--scheduler local] [--synthetic]

Runs the same campaign (same seed) with ``--workers 1`` and ``--workers 2`` and prints,
for each, the median per-mission wall and CPU time (over all missions, >= 50 by default;
CPU well below wall means the machine was busy with other work), the
median campaign throughput over the repeats (pool start-up included) and missions per hour
per core, then the 2-worker/1-worker throughput ratio. Budget: a ratio >= 1.7 on 2 cores.
It flies the real mission (``saliency_landing.runner.run_mission_summary``)
when it exists; otherwise, or with ``--synthetic``, a CPU-bound stand-in of about 0.3 s,
and says so loudly: those figures are not the real mission's. A real mission takes about a
minute, so the default run (50 missions on each executor) takes over an hour; pass
``--missions 8`` for a quick look. Repeats interleave the executors.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from saliency_landing import campaign as cp


def synthetic_mission(scenario, *, seed, params, search):
    """A deterministic CPU-bound stand-in for a mission: OpenCV work on 640x480 frames."""
    rng = np.random.default_rng(seed)
    frame = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    acc = 0.0
    for _ in range(200):
        blurred = cv2.GaussianBlur(frame, (9, 9), 2.0)
        grey = cv2.cvtColor(blurred, cv2.COLOR_BGR2GRAY)
        level = grey
        for _ in range(4):
            level = cv2.pyrDown(level)
        acc += float(cv2.absdiff(grey, cv2.resize(level, (640, 480))).mean())
        frame = np.roll(blurred, 3, axis=1)
    found = acc > 0
    return {
        "scenario": getattr(scenario, "name", "synthetic"),
        "seed": seed,
        "outcome": "landed",
        "landed_on": "target",
        "landing_error_m": float(rng.uniform(0, 0.3)),
        "sites_visited": int(rng.integers(1, 15)),
        "inspections": 2,
        "time_to_find_s": float(rng.uniform(100, 600)) if found else None,
        "mission_time_s": 900.0,
        "wall_time_s": 0.0,
        "frames_processed": 200,
        "detector": {"frames": 10, "hits": 9},
    }


class _StandInScenario:
    name = "synthetic"
    duration_s = 1800.0

    def __repr__(self):
        return "_StandInScenario()"


def _stand_in_draw(scenario, rng):
    return scenario, {"target_drift_m": float(rng.uniform(30, 120))}


def _setup(args):
    """(scenario, mission, draw, label) for the benchmark."""
    real_mission = None
    if not args.synthetic:
        try:
            from saliency_landing.runner import run_mission_summary  # noqa: F401

            real_mission = cp.DEFAULT_MISSION
        except ImportError as exc:
            print(
                "*** SYNTHETIC MISSION: the real mission cannot be imported "
                f"({exc}); the figures below are of a CPU-bound stand-in (~0.3 s of OpenCV "
                "work), NOT of saliency-landing's mission. ***\n"
            )
    try:
        from saliency_landing.sim.scenario import load_scenario

        scenario, draw = load_scenario(args.scenario), None
    except ImportError:
        if real_mission is not None:
            raise
        scenario, draw = _StandInScenario(), _stand_in_draw
    if real_mission is not None:
        return scenario, real_mission, draw, f"real mission, scenario {scenario.name}"
    return scenario, synthetic_mission, draw, "SYNTHETIC stand-in mission"


def _run(scenario, mission, draw, args, workers, scheduler, folder):
    start = time.perf_counter()
    result = cp.run_campaign(
        scenario,
        args.missions,
        out=folder,
        seed=args.seed,
        workers=workers,
        scheduler=scheduler,
        mission=mission,
        draw=draw,
        figures=False,
        progress=False,
    )
    elapsed = time.perf_counter() - start
    timings = [json.loads(t) for t in (folder / "timings.jsonl").open()]
    lines = sorted((folder / "missions.jsonl").read_text().splitlines())
    return elapsed, timings, lines, result.aggregate


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--missions", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default="paper-moving-asv")
    parser.add_argument("--scheduler", default=None, help="also time this Dask scheduler")
    parser.add_argument("--synthetic", action="store_true", help="use the stand-in mission")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    scenario, mission, draw, label = _setup(args)
    configs = [("in-process", 1, None), ("process pool", 2, None)]
    if args.scheduler:
        configs.append((f"dask {args.scheduler}", 2, args.scheduler))
    print(f"{label}: {args.missions} missions x {args.repeats} repeats, seed {args.seed}")
    # Repeats interleave the executors, so a busy spell on a shared machine hits both.
    throughputs = {name: [] for name, _, _ in configs}
    per_mission = {name: [] for name, _, _ in configs}
    reference, agg, mismatches = None, None, []
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        for r in range(args.repeats):
            for name, workers, scheduler in configs:
                folder = Path(tmp) / f"{name.replace(' ', '_')}-{r}"
                elapsed, timings, lines, agg = _run(
                    scenario, mission, draw, args, workers, scheduler, folder
                )
                throughputs[name].append(args.missions / elapsed * 3600.0)
                per_mission[name].extend(timings)
                if reference is None:
                    reference = lines
                elif lines != reference:
                    mismatches.append(f"{name} (repeat {r})")
    rows = {}
    for name, workers, _ in configs:
        t = throughputs[name]
        wall = statistics.median(m["wall_time_s"] for m in per_mission[name])
        cpu = statistics.median(m["cpu_time_s"] for m in per_mission[name])
        rows[name] = (workers, wall, statistics.median(t))
        print(
            f"  {name:<16} workers {workers}: mission median {wall:.3f} s wall, {cpu:.3f} s CPU "
            f"(n={len(per_mission[name])}), campaign {rows[name][2]:8.0f} missions/h "
            f"(median of {len(t)}; min {min(t):.0f}, max {max(t):.0f}), "
            f"{rows[name][2] / workers:8.0f} missions/h/core"
        )
    print(f"  success {agg['success_rate']:.3f}, errors {agg['errors']} (last run)")
    ratio = rows["process pool"][2] / rows["in-process"][2]
    print(f"throughput ratio 2 workers / 1 worker: {ratio:.2f} (budget >= 1.7)")
    if mismatches:
        print(
            "!!! missions.jsonl differs from the first run for: " + ", ".join(mismatches) + " "
            "(expected only if the mission's code changed while the benchmark ran)"
        )
        return 1
    print("missions.jsonl identical across executors and repeats: yes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
