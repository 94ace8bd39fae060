"""The command line: ``saliency-landing simulate | replay | scenarios | campaign | compare | tune``.

Bad input (a malformed scenario or parameter file, an unknown scenario, a bad option)
prints one line naming the key and value, with no traceback, and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import SaliencyLandingError
from .search.patterns import STRATEGIES


class _UsageError(SaliencyLandingError, ValueError):
    """A bad command-line value."""


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from .sim.scenario import builtin_scenarios

    items = builtin_scenarios()
    width = max(len(n) for n in items)
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .config import load_params
    from .runner import run_mission
    from .sim.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    params = load_params(args.params)
    out_dir = _make_out(args.out)
    show_progress = sys.stderr.isatty() and not args.quiet
    result = run_mission(
        scenario, seed=args.seed, params=params, search=args.search, progress=show_progress
    )
    _write_and_print(result, out_dir, args)
    return 0


def _make_out(path: str) -> Path:
    out_dir = Path(path)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _UsageError(
            f"--out {str(out_dir)!r}: cannot create the folder ({exc.strerror})"
        ) from None
    return out_dir


def _write_and_print(result, out_dir: Path, args: argparse.Namespace) -> None:
    from .report import write_mission_outputs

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
        f"  landing error {err}; helipad found at {found} after {s['sites_visited']} vantage points and "
        f"{s['inspections']} inspections; detector hits {rate}"
    )
    print(
        f"  {s['mission_time_s']:.0f} s of mission in {s['wall_time_s']:.1f} s wall "
        f"({s['mission_time_s'] / max(s['wall_time_s'], 1e-9):.0f}x real time)"
    )
    print(f"  wrote {len(written)} files to {out_dir}/ (summary.json, events.jsonl, figures/)")


def _cmd_replay(args: argparse.Namespace) -> int:
    from .campaign import DEFAULT_MISSION, replay_task
    from .runner import run_mission
    from .sim.scenario import load_scenario

    scenario = load_scenario(args.scenario) if args.scenario else None
    replay = replay_task(args.campaign, args.index, scenario=scenario)
    task = replay.task
    if task.mission != DEFAULT_MISSION:
        raise _UsageError(
            f"mission = {task.mission!r}: replay flies the built-in simulator "
            f"({DEFAULT_MISSION}) only"
        )
    out_dir = _make_out(args.out or str(Path(args.campaign) / "replay" / str(args.index)))
    show_progress = sys.stderr.isatty() and not args.quiet
    result = run_mission(
        task.scenario,
        seed=task.seed,
        params=task.params,
        search=task.search,
        progress=show_progress,
    )
    _write_and_print(result, out_dir, args)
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="saliency-landing",
        description="Return a UAV to the helipad on its ASV and land it there: simulate one mission, "
        "run Monte Carlo campaigns, compare search strategies, tune the paper's parameters.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sim = sub.add_parser(
        "simulate",
        help="fly one mission in the built-in simulator and write a summary, events and figures",
        description="Fly one mission: take off and learn the helipad, fly the task, come back, search, "
        "inspect, decide and land with the station's help. Writes OUT/summary.json, OUT/events.jsonl "
        "and OUT/figures/*.png.",
    )
    sim.add_argument(
        "--scenario",
        default="paper-moving-asv",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a TOML file "
        "(default: %(default)s)",
    )
    sim.add_argument(
        "--seed", type=_nonnegative_int, default=1, help="random seed (default: %(default)s)"
    )
    sim.add_argument(
        "--out", default="out", help="output folder, created if needed (default: %(default)s)"
    )
    sim.add_argument("--params", default=None, help="TOML file overriding the paper's parameters")
    sim.add_argument(
        "--search",
        choices=STRATEGIES,
        default=None,
        help="global search strategy (default: params search.strategy, the paper's utility grid)",
    )
    sim.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    sim.add_argument("--quiet", action="store_true", help="print nothing on success")
    sim.set_defaults(func=_cmd_simulate)

    rp = sub.add_parser(
        "replay",
        help="fly one mission of a campaign again, with its events and figures",
        description="Fly mission INDEX of the campaign in DIR again (the same scenario, seed, "
        "variation, parameters and search, from DIR/run.json and DIR/missions.jsonl) and write "
        "OUT/summary.json, OUT/events.jsonl and OUT/figures/*.png, to see what it did. Exits "
        "with 1 if the new summary differs from the recorded line.",
    )
    rp.add_argument("campaign", metavar="DIR", help="a campaign folder (campaign --out)")
    rp.add_argument("index", metavar="INDEX", type=_nonnegative_int, help="the mission's index")
    rp.add_argument(
        "--scenario",
        default=None,
        help="the scenario file the campaign was run with (default: the built-in scenario "
        "named in DIR/run.json)",
    )
    rp.add_argument("--out", default=None, help="output folder (default: DIR/replay/INDEX)")
    rp.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    rp.add_argument("--quiet", action="store_true", help="print nothing on success")
    rp.set_defaults(func=_cmd_replay)

    sc = sub.add_parser(
        "scenarios",
        help="list the built-in scenarios",
        description="List the built-in scenarios, one line each.",
    )
    sc.set_defaults(func=_cmd_scenarios)

    from .campaign import register_commands

    register_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SaliencyLandingError as exc:
        print(f"saliency-landing: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("saliency-landing: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
