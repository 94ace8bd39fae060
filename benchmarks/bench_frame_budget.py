"""Where a mission's CPU goes against the per-frame budgets, and the speed they allow.

    python benchmarks/bench_frame_budget.py DIR INDEX... [--scenario FILE]

Replays missions of a campaign folder (``saliency-landing campaign ... --out DIR``; a
scenario file's campaign needs ``--scenario FILE``), one thread for OpenCV, and times with
the process's CPU clock: the down camera's render (``DownCameraRenderer.render``), the
saliency (``SaliencyModel.compute``), the objects (``find_objects`` as the mission calls it)
and everything else (the physics at 30 Hz, the sensors, the deck camera and its station,
the detector, the glint zone, the candidates, the search, the controller). Per mission it
prints the speed per CPU second, the down frames per simulated second, the three parts' cost
per frame and the rest's per simulated second; then the speed the mission would reach with
each part at its goal (render 1.2 ms, saliency 2 ms, objects 0.7 ms a frame) and the rest as
measured, and with the rest at nothing.
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2

from saliency_landing import runner
from saliency_landing.campaign.replay import replay_task
from saliency_landing.mission import looking
from saliency_landing.perception import saliency
from saliency_landing.sim.render import down
from saliency_landing.sim.scenario import load_scenario

#: the issue's per-frame goals, ms: render, saliency, objects
GOALS_MS = {"render": 1.2, "saliency": 2.0, "objects": 0.7}


class _Clock:
    """CPU seconds and calls of wrapped functions."""

    def __init__(self):
        self.cpu: dict[str, float] = {}
        self.calls: dict[str, int] = {}

    def wrap(self, owner, name: str, key: str) -> None:
        f = getattr(owner, name)

        def timed(*a, **k):
            t0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                self.cpu[key] = self.cpu.get(key, 0.0) + time.process_time() - t0
                self.calls[key] = self.calls.get(key, 0) + 1

        setattr(owner, name, timed)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("folder", help="a campaign folder")
    ap.add_argument("indices", type=int, nargs="+", help="missions to replay")
    ap.add_argument("--scenario", help="the campaign's scenario file, if it ran from one")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    clock = _Clock()
    clock.wrap(down.DownCameraRenderer, "render", "render")
    clock.wrap(saliency.SaliencyModel, "compute", "saliency")
    clock.wrap(looking, "find_objects", "objects")
    scenario = load_scenario(args.scenario) if args.scenario else None
    rows = []
    print(
        f"{'mission':>7s} {'sim s':>7s} {'x/CPU s':>8s} {'frames/s':>8s} {'render':>7s} "
        f"{'salien.':>7s} {'objects':>7s} {'rest ms/s':>9s} {'at goals':>8s} {'no rest':>8s}"
    )
    for index in args.indices:
        clock.cpu.clear()
        clock.calls.clear()
        task = replay_task(args.folder, index, scenario=scenario).task
        t0 = time.process_time()
        s = runner.run_mission_summary(
            task.scenario, seed=task.seed, params=task.params, search=task.search
        )
        cpu = time.process_time() - t0
        sim_s = s["mission_time_s"]
        ms = {k: 1e3 * clock.cpu.get(k, 0.0) / max(1, clock.calls.get(k, 0)) for k in GOALS_MS}
        frames = clock.calls.get("render", 0)
        rest = cpu - sum(clock.cpu.get(k, 0.0) for k in GOALS_MS)
        at_goals = rest + sum(clock.calls.get(k, 0) * GOALS_MS[k] / 1e3 for k in GOALS_MS)
        no_rest = sum(clock.calls.get(k, 0) * GOALS_MS[k] / 1e3 for k in GOALS_MS)
        row = {
            "speed": sim_s / cpu,
            "fps": frames / sim_s,
            **ms,
            "rest": 1e3 * rest / sim_s,
            "at_goals": sim_s / at_goals,
            "no_rest": sim_s / no_rest if no_rest > 0 else float("inf"),
        }
        rows.append(row)
        print(
            f"{index:7d} {sim_s:7.1f} {row['speed']:7.1f}x {row['fps']:8.2f} "
            f"{ms['render']:5.2f}ms {ms['saliency']:5.2f}ms {ms['objects']:5.2f}ms "
            f"{row['rest']:9.1f} {row['at_goals']:7.1f}x {row['no_rest']:7.1f}x"
        )
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    print(
        f"\nmedian over {len(rows)}: {med['speed']:.1f}x per CPU second, {med['fps']:.2f} down "
        f"frames a simulated second; render {med['render']:.2f} ms, saliency "
        f"{med['saliency']:.2f} ms, objects {med['objects']:.2f} ms a frame; the rest "
        f"{med['rest']:.1f} ms a simulated second (40x allows 25 ms in all)"
    )
    print(
        f"with the three at their goals and the rest as measured: {med['at_goals']:.1f}x; "
        f"with the rest at nothing: {med['no_rest']:.1f}x"
    )


if __name__ == "__main__":
    main()
