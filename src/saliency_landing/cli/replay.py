"""``saliency-landing replay``: fly one mission of a campaign again and compare it."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .common import UsageError, make_out, nonnegative_int
from .simulate import write_and_print


def register(subparsers: Any) -> None:
    """Add the ``replay`` command."""
    p = subparsers.add_parser(
        "replay",
        help="fly one mission of a campaign again, with its events and figures",
        description="Fly mission INDEX of the campaign in DIR again (the same scenario, seed, "
        "variation, parameters and search, from DIR/run.json and DIR/missions.jsonl) and write "
        "OUT/summary.json, OUT/events.jsonl and OUT/figures/*.png, to see what it did. Exits "
        "with 1 if the new summary differs from the recorded line.",
    )
    p.add_argument("campaign", metavar="DIR", help="a campaign folder (campaign --out)")
    p.add_argument("index", metavar="INDEX", type=nonnegative_int, help="the mission's index")
    p.add_argument(
        "--scenario",
        default=None,
        help="the scenario file the campaign was run with (default: the built-in scenario "
        "named in DIR/run.json)",
    )
    p.add_argument("--out", default=None, help="output folder (default: DIR/replay/INDEX)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Fly the mission again; 0 if its summary is the recorded line, 1 if it differs."""
    from ..campaign import DEFAULT_MISSION, replay_task
    from ..runner import run_mission
    from ..sim.scenario import load_scenario

    scenario = load_scenario(args.scenario) if args.scenario else None
    replay = replay_task(args.campaign, args.index, scenario=scenario)
    task = replay.task
    if task.mission != DEFAULT_MISSION:
        raise UsageError(
            f"mission = {task.mission!r}: replay flies the built-in simulator "
            f"({DEFAULT_MISSION}) only"
        )
    out_dir = make_out(args.out or str(Path(args.campaign) / "replay" / str(args.index)))
    show_progress = sys.stderr.isatty() and not args.quiet
    result = run_mission(
        task.scenario,
        seed=task.seed,
        params=task.params,
        search=task.search,
        progress=show_progress,
    )
    write_and_print(result, out_dir, args)
    differ = replay.differences(result.summary)
    if differ:
        print(
            f"  differs from the campaign's line in: {', '.join(differ)} "
            "(the code or the parameters' meaning changed since it ran)",
            file=sys.stderr,
        )
        return 1
    if not args.quiet:
        print(f"  identical to line {args.index} of {Path(args.campaign) / 'missions.jsonl'}")
    return 0
