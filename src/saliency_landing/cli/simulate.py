"""``saliency-landing simulate``: fly one mission in the built-in simulator."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..search.patterns import STRATEGIES
from .common import make_out, nonnegative_int


def register(subparsers: Any) -> None:
    """Add the ``simulate`` command."""
    p = subparsers.add_parser(
        "simulate",
        help="fly one mission in the built-in simulator and write a summary, events and figures",
        description="Fly one mission: take off and learn the helipad, fly the task, come back, "
        "search, inspect, decide and land with the station's help. Writes OUT/summary.json, "
        "OUT/events.jsonl and OUT/figures/*.png.",
    )
    p.add_argument(
        "--scenario",
        default="paper-moving-asv",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a TOML file "
        "(default: %(default)s)",
    )
    p.add_argument(
        "--seed", type=nonnegative_int, default=1, help="random seed (default: %(default)s)"
    )
    p.add_argument(
        "--out", default="out", help="output folder, created if needed (default: %(default)s)"
    )
    p.add_argument("--params", default=None, help="TOML file overriding the default parameters")
    p.add_argument(
        "--search",
        choices=STRATEGIES,
        default=None,
        help="global search strategy (default: params search.strategy, the paper's utility grid)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Fly the mission, write its files, print what happened."""
    from ..config import load_params
    from ..runner import run_mission
    from ..sim.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    params = load_params(args.params)
    out_dir = make_out(args.out)
    show_progress = sys.stderr.isatty() and not args.quiet
    result = run_mission(
        scenario, seed=args.seed, params=params, search=args.search, progress=show_progress
    )
    write_and_print(result, out_dir, args)
    return 0


def write_and_print(result: Any, out_dir: Path, args: argparse.Namespace) -> None:
    """Write a mission's summary, events and (unless ``--no-figures``) figures to ``out_dir``
    and, unless ``--quiet``, print its outcome in three lines."""
    from ..report import write_mission_outputs

    written = write_mission_outputs(result, out_dir, figures=not args.no_figures)
    s = result.summary
    if args.quiet:
        return
    err = "n/a" if s["landing_error_m"] is None else f"{s['landing_error_m']:.3f} m"
    found = "never" if s["time_to_find_s"] is None else f"{s['time_to_find_s']:.0f} s"
    det = s["detector"]
    rate = f"{det['hits']}/{det['frames']}" if det["frames"] else "not run on the helipad"
    print(
        f"{s['scenario']} (seed {s['seed']}, search {s['search']}): {s['outcome']}"
        + (f" on {s['landed_on']}" if s["landed_on"] else "")
        + (f" ({s['abort_reason']})" if s.get("abort_reason") else "")
    )
    print(
        f"  landing error {err}; helipad found at {found} after {s['sites_visited']} vantage "
        f"points and {s['inspections']} inspections; detector hits {rate}"
    )
    print(
        f"  {s['mission_time_s']:.0f} s of mission in {s['wall_time_s']:.1f} s wall "
        f"({s['mission_time_s'] / max(s['wall_time_s'], 1e-9):.0f}x real time)"
    )
    print(f"  wrote {len(written)} files to {out_dir}/ (summary.json, events.jsonl, figures/)")
