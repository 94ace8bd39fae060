"""``simulate --mavlink`` on one core: frame-to-setpoint latency and speed (x real time).

    python benchmarks/bench_mavlink.py [--scenario paper-moving-asv] [--seed 1]
                                       [--autopilot px4] [--in-process]

Flies one mission with every state, command and station message on signed MAVLink 2 over
UDP on 127.0.0.1 (lock-step), pinned to one CPU core with OpenCV single-threaded, and prints:

* the frame-to-setpoint latency through the adapter at 640x480 (median and p95, ms; goal
  <= 20 ms median): from the companion taking the camera's frame (its FrameFeed) to the
  served autopilot holding the setpoint the controller made of it (TIMESYNC stamping, state
  pairing, the controller's step, SET_POSITION_TARGET_LOCAL_NED encoded, sent, decoded);
* the speed: mission seconds per wall second (goal >= 10x); with ``--in-process``, the same
  mission in process too, and the ratio.
"""

from __future__ import annotations

import argparse
import os
import secrets

import cv2

from saliency_landing.mavsim import run_mission_mavlink
from saliency_landing.runner import run_mission
from saliency_landing.sim.scenario import load_scenario

GOAL_LATENCY_MS = 20.0
GOAL_SPEED_X = 10.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper-moving-asv")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    parser.add_argument("--port-base", type=int, default=24550)
    parser.add_argument("--in-process", action="store_true", help="also fly it in process")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    cv2.setNumThreads(1)
    scenario = load_scenario(args.scenario)
    s = run_mission_mavlink(
        scenario,
        seed=args.seed,
        autopilot=args.autopilot,
        port_base=args.port_base,
        key=secrets.token_bytes(32),
        snapshots=False,
    ).summary
    lat = s["mavlink"]["frame_to_setpoint_ms"]
    speed = s["mission_time_s"] / s["wall_time_s"]
    print(
        f"{scenario.name} seed {args.seed} over MAVLink ({args.autopilot}): {s['outcome']}, "
        f"landing error {s['landing_error_m']} m"
    )
    print(
        f"  frame-to-setpoint latency: median {lat.get('median')} ms, p95 {lat.get('p95')} ms "
        f"over {lat['frames']} frames (goal <= {GOAL_LATENCY_MS:g} ms median)"
    )
    print(
        f"  speed: {s['mission_time_s']:.0f} s of mission in {s['wall_time_s']:.1f} s wall = "
        f"{speed:.1f}x real time (goal >= {GOAL_SPEED_X:g}x)"
    )
    if args.in_process:
        ref = run_mission(scenario, seed=args.seed, snapshots=False).summary
        ref_speed = ref["mission_time_s"] / ref["wall_time_s"]
        print(
            f"  in process: {ref['outcome']}, landing error {ref['landing_error_m']} m, "
            f"{ref_speed:.1f}x real time; MAVLink costs {ref_speed / speed:.2f}x the time"
        )


if __name__ == "__main__":
    main()
