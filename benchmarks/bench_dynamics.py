"""Speed of the simulator's dynamics: one thread, medians over many runs.

Budget: a dynamics step <= 50 us median. Measured here:

* ``MultirotorModel.step`` for one 10 Hz control tick (dt = 0.1 s, five 20 ms substeps), in
  gusty wind, cruising to a far setpoint;
* the same for one 20 ms substep;
* ``Simulation.step`` without rendering (dynamics + contact + wind + both vehicles'
  sensors + truth record) on the ``quick`` scenario.

Run:  python benchmarks/bench_dynamics.py [--runs 200] [--batch 50]
"""

from __future__ import annotations

import argparse
import statistics
import time

import cv2
import numpy as np

from saliency_landing.interfaces.ports import AutopilotCommand, CommandKind
from saliency_landing.sim.dynamics import MultirotorModel, WindModel

BUDGET_US = 50.0


def _median_us(fn, runs: int, batch: int) -> float:
    """Median over ``runs`` of the mean time of ``batch`` calls of ``fn``, microseconds."""
    samples = []
    for _ in range(runs):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            fn()
        samples.append((time.perf_counter_ns() - t0) / batch / 1e3)
    return statistics.median(samples)


def bench_model(dt: float, runs: int, batch: int) -> float:
    model = MultirotorModel(endurance_s=1e9)
    model.reset((0.0, 0.0, 30.0), landed=False)
    wind = WindModel((3.0, 1.0), 0.8, 2.0, np.random.default_rng(0))
    far = AutopilotCommand(
        CommandKind.POSITION, position_enu_m=np.array([1e6, 5e5, 30.0]), yaw_rad=1.0
    )
    state = {"t": 0.0}

    def tick():
        w = wind.velocity(state["t"])
        model.step(far, dt, w, (0.3, -0.2, 0.1))
        wind.advance(dt)
        state["t"] += dt

    return _median_us(tick, runs, batch)


def bench_simulation(runs: int, batch: int) -> float:
    from saliency_landing.sim.scenario import load_scenario
    from saliency_landing.sim.simulation import Simulation

    sim = Simulation(load_scenario("quick"))
    sim.reset(0)
    climb = AutopilotCommand(CommandKind.POSITION, position_enu_m=np.array([0.0, 0.0, 30.0]))
    for _ in range(100):  # airborne, so contact is checked against the surface below
        sim.step(climb, 0.1)
    cruise = AutopilotCommand(
        CommandKind.POSITION, position_enu_m=np.array([300.0, 200.0, 30.0]), max_speed_mps=5.0
    )
    return _median_us(lambda: sim.step(cruise, 0.1), runs, batch)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="timed runs (median over them)")
    ap.add_argument("--batch", type=int, default=50, help="calls per timed run")
    args = ap.parse_args()
    if args.runs < 50:
        ap.error("--runs must be >= 50")
    cv2.setNumThreads(1)
    rows = [
        (
            "MultirotorModel.step, dt = 0.1 s (control tick)",
            bench_model(0.1, args.runs, args.batch),
        ),
        (
            "MultirotorModel.step, dt = 0.02 s (one substep)",
            bench_model(0.02, args.runs, args.batch),
        ),
        ("Simulation.step, dt = 0.1 s, no rendering", bench_simulation(args.runs, args.batch)),
    ]
    print(f"median over {args.runs} runs of {args.batch} calls, one thread")
    print(f"{'what':52s} {'median us':>10s} {'/ 50 us budget':>15s}")
    for name, us in rows:
        print(f"{name:52s} {us:10.1f} {us / BUDGET_US:15.2f}")


if __name__ == "__main__":
    main()
