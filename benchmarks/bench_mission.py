"""Whole-mission speed: simulated seconds per wall second, and where the wall time goes.

    python benchmarks/bench_mission.py [--scenario paper-moving-asv] [--seeds 1 2 3]

One thread for OpenCV (``cv2.setNumThreads(1)``), one mission at a time, perception and
rendering included. Prints each mission's ``mission_time_s / wall_time_s`` and the same over
the CPU time of this process (``time.process_time``: on a shared machine it moves less with
the load than wall time does), the medians over the seeds, and the per-state split of wall
time summed over the missions. Budget: paper-moving-asv >= 20x real time on one core.
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2

from saliency_landing.runner import run_mission_summary
from saliency_landing.sim.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="paper-moving-asv")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    args = ap.parse_args()
    cv2.setNumThreads(1)
    scenario = load_scenario(args.scenario)
    ratios, cpu_ratios, wall_split, mission_split = [], [], {}, {}
    for seed in args.seeds:
        cpu0 = time.process_time()
        s = run_mission_summary(scenario, seed=seed)
        cpu_s = time.process_time() - cpu0
        ratio = s["mission_time_s"] / s["wall_time_s"]
        ratios.append(ratio)
        cpu_ratios.append(s["mission_time_s"] / cpu_s)
        print(
            f"seed {seed}: {s['outcome']:8s} {s['mission_time_s']:7.1f} s simulated in "
            f"{s['wall_time_s']:6.1f} s wall = {ratio:5.1f}x real time "
            f"({cpu_s:6.1f} s CPU = {cpu_ratios[-1]:5.1f}x)"
        )
        for k, v in s["phase_wall_s"].items():
            wall_split[k] = wall_split.get(k, 0.0) + v
        for k, v in s["phase_time_s"].items():
            mission_split[k] = mission_split.get(k, 0.0) + v
    print(
        f"\nmedian {statistics.median(ratios):.1f}x real time over {len(ratios)} missions "
        f"({statistics.median(cpu_ratios):.1f}x per CPU second; budget >= 20x)\n"
    )
    total = sum(wall_split.values())
    print(f"{'state':18s} {'wall s':>8s} {'share':>6s} {'sim s':>8s} {'speed-up':>9s}")
    for k in sorted(wall_split, key=lambda k: -wall_split[k]):
        sim_s = mission_split.get(k, 0.0)
        speed = sim_s / wall_split[k] if wall_split[k] > 0 else float("inf")
        print(
            f"{k:18s} {wall_split[k]:8.2f} {100 * wall_split[k] / total:5.1f}% "
            f"{sim_s:8.1f} {speed:8.1f}x"
        )


if __name__ == "__main__":
    main()
