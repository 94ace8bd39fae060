"""``saliency-landing campaign | compare | tune``: many missions, strategies compared, tuning."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..campaign import DEFAULT_MISSION, check_options, compare, resolve_mission, run_campaign, tune
from ..campaign.compare import folder_of, split_strategy
from ..config import check
from ..search.patterns import STRATEGIES
from .common import exit_code, how, integer, sigterm_as_interrupt


def _load_inputs(args: argparse.Namespace) -> tuple[Any, Any]:
    """The scenario and parameters named by ``--scenario`` and ``--params``."""
    from ..config import load_params
    from ..sim.scenario import load_scenario

    return load_scenario(args.scenario), load_params(args.params)


def _default_out(command: str, args: argparse.Namespace, scenario: Any, extra: str = "") -> Path:
    """``--out``, or ``out/COMMAND/SCENARIO{extra}-seedS``."""
    if args.out:
        return Path(args.out)
    name = re.sub(r"[^\w.-]+", "-", str(getattr(scenario, "name", "scenario")))
    return Path("out") / command / f"{name}{extra}-seed{args.seed}"


def _fmt(value: float | None, unit: str = "", digits: int = 0) -> str:
    """``value`` with ``digits`` decimals and its unit, ``"–"`` for ``None``."""
    return "–" if value is None else f"{value:.{digits}f}{unit}"


def print_summary(label: str, summary: Mapping[str, Any]) -> None:
    """Print a campaign aggregate (``metrics.aggregate``) in two lines."""
    s = summary
    print(
        f"{label}: {s['missions']} missions, success {_fmt(100 * s['success_rate'], ' %', 1)} "
        f"(decoy {s['decoy_landings']}, water {s['water_landings']}, aborted {s['aborted']}, "
        f"timeout {s['timeouts']}, error {s['errors']})"
    )
    detector = None if s["detector_rate"] is None else 100 * s["detector_rate"]
    sink = s.get("touchdown_speed_mps") or {}
    print(
        f"  time to find median {_fmt(s['time_to_find_s']['median'], ' s')}, "
        f"p95 {_fmt(s['time_to_find_s']['p95'], ' s')}; sites visited median "
        f"{_fmt(s['sites_visited']['median'], '', 1)}; landing error median "
        f"{_fmt(s['landing_error_m']['median'], ' m', 2)}; detector rate "
        f"{_fmt(detector, ' %', 1)}; touchdown p99 {_fmt(sink.get('p99'), ' m/s', 2)}"
    )


def _interrupted(exc: KeyboardInterrupt, *folders: Path) -> int:
    """Say how many missions the folders keep and how to resume; return the exit code."""
    paths = [f / "missions.jsonl" for f in folders]
    done = sum(sum(1 for _ in p.open(encoding="utf-8")) for p in paths if p.exists())
    where = paths[0] if len(paths) == 1 else f"{folders[0].parent}/*/missions.jsonl"
    print(
        f"saliency-landing: {how(exc)}; {done} finished missions are in {where}. "
        "Run the same command again to resume.",
        file=sys.stderr,
    )
    return exit_code(exc)


def _where(args: argparse.Namespace) -> dict[str, Any]:
    """The options every command passes on to the library: where and what to fly."""
    return {
        "seed": args.seed,
        "workers": args.workers,
        "scheduler": args.scheduler,
        "mission": args.mission,
    }


def run_campaign_command(args: argparse.Namespace) -> int:
    """``campaign``: run the missions, print the aggregate."""
    check_options(
        missions=args.missions,
        workers=args.workers,
        scheduler=args.scheduler,
        search=args.search,
        seed=args.seed,
    )
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("campaign", args, scenario, f"-{args.search}")
    try:
        with sigterm_as_interrupt():
            result = run_campaign(
                scenario,
                args.missions,
                out=out,
                search=args.search,
                params=params,
                faults=args.faults,
                **_where(args),
            )
    except KeyboardInterrupt as exc:
        return _interrupted(exc, out)
    label = args.search if args.faults == "none" else f"{args.search}, faults {args.faults}"
    print_summary(f"campaign {getattr(scenario, 'name', '')} ({label})", result.aggregate)
    print(f"  wrote {out}/campaign.json, missions.jsonl and {len(result.figures)} figures")
    return 0


def run_compare_command(args: argparse.Namespace) -> int:
    """``compare``: run the missions under each strategy, print the table."""
    strategies = tuple(s.strip() for s in args.strategies.split(",") if s.strip())
    check_options(
        missions=args.missions, workers=args.workers, scheduler=args.scheduler, seed=args.seed
    )
    for s in strategies:
        split_strategy(s)
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("compare", args, scenario)
    try:
        with sigterm_as_interrupt():
            result = compare(
                scenario,
                args.missions,
                out=out,
                strategies=strategies,
                params=params,
                **_where(args),
            )
    except KeyboardInterrupt as exc:
        return _interrupted(exc, *(out / folder_of(s) for s in strategies))
    print(result.markdown, end="")
    print(f"wrote {out}/compare.md, compare.json and {result.figure}")
    return 0


def run_tune_command(args: argparse.Namespace) -> int:
    """``tune``: run the study, print the best parameters' aggregates."""
    check(args.trials >= 1, "trials", args.trials, "must be >= 1")
    check(
        args.missions_per_trial >= 1,
        "missions_per_trial",
        args.missions_per_trial,
        "must be >= 1",
    )
    check_options(
        workers=args.workers, scheduler=args.scheduler, search=args.search, seed=args.seed
    )
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("tune", args, scenario, f"-{args.search}")
    try:
        with sigterm_as_interrupt():
            result = tune(
                scenario,
                args.trials,
                out=out,
                missions_per_trial=args.missions_per_trial,
                holdout_missions=args.holdout_missions,
                search=args.search,
                params=params,
                **_where(args),
            )
    except KeyboardInterrupt as exc:
        print(
            f"saliency-landing: {how(exc)}; the study is saved in {out}/optuna.journal. "
            "Run the same command again to resume.",
            file=sys.stderr,
        )
        return exit_code(exc)
    print_summary(f"best (trial {result.best_trial}) on the tuning seeds", result.tuning)
    print_summary("best on held-out seeds", result.heldout)
    print_summary("base parameters on held-out seeds", result.baseline)
    print(f"  wrote {result.params_path} (use it with --params) and {out}/tune.json")
    return 0


def _common_arguments(parser: argparse.ArgumentParser, *, missions: bool = True) -> None:
    """The options of every campaign command: scenario, missions, seed, where to run, output."""
    parser.add_argument(
        "--scenario",
        required=True,
        metavar="NAME|FILE",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a scenario TOML file; "
        "each mission draws its variation from the scenario's [randomize] table",
    )
    if missions:
        parser.add_argument(
            "--missions", type=integer, required=True, metavar="N", help="number of missions"
        )
    parser.add_argument(
        "--seed",
        type=integer,
        default=0,
        metavar="S",
        help="campaign seed; mission i's seed comes from numpy SeedSequence(S).spawn (default: 0)",
    )
    parser.add_argument(
        "--workers",
        type=integer,
        default=None,
        metavar="W",
        help="processes running missions (default: the cores available; 1 runs in this process)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on Dask: tcp://HOST:PORT of an existing cluster (its workers need "
        "saliency-landing installed), or 'local' for a LocalCluster of --workers processes",
    )
    parser.add_argument("--params", default=None, metavar="FILE", help="parameter TOML file")
    parser.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output folder; running again with the same folder resumes "
        "(default: out/COMMAND/SCENARIO-...-seedS)",
    )
    parser.add_argument(
        "--mission",
        default=DEFAULT_MISSION,
        metavar="MODULE:FUNCTION",
        help="mission function f(scenario, *, seed, params, search) -> summary dict, to run "
        "another simulator (default: %(default)s)",
    )


def _search_argument(parser: argparse.ArgumentParser, default_note: str) -> None:
    """``--search STRATEGY``."""
    parser.add_argument(
        "--search",
        default="utility",
        metavar="STRATEGY",
        help=f"global search strategy: {', '.join(STRATEGIES)} (default: {default_note})",
    )


def register(subparsers: Any) -> None:
    """Add the ``campaign``, ``compare`` and ``tune`` commands."""
    p = subparsers.add_parser(
        "campaign",
        help="run many randomised missions and aggregate the outcomes",
        description="Run N randomised missions of a scenario (process pool, or Dask) and write "
        "DIR/missions.jsonl (one line a mission, as it finishes), DIR/campaign.json (success "
        "rate, landings on decoys or water, time to find, ...) and DIR/figures/. Same seed, "
        "same missions, whichever executor runs them. Ctrl-C (exit 130) or SIGTERM (exit "
        "143) ends the workers and keeps the finished missions; running the same command "
        "again resumes.",
    )
    _common_arguments(p)
    _search_argument(p, "utility, the paper's")
    p.add_argument(
        "--faults",
        default="none",
        metavar="PROFILE|FILE",
        help="faults each mission draws on top of the scenario: 'none' (default), 'standard' "
        "(the built-in profile, see docs/faults.md), or a TOML file holding a "
        "[randomize.faults] table; the profile is part of the folder's identity",
    )
    p.set_defaults(func=run_campaign_command)

    p = subparsers.add_parser(
        "compare",
        help="run the same missions under every search strategy and tabulate",
        description="Fly the same seeds (same variations) under each search strategy and write "
        "DIR/compare.md and DIR/compare.json (success rate, decoy landings, median and p95 "
        "time to find and sites visited per strategy; per strategy pair the paired difference "
        "of time to find with its bootstrap interval and P(faster)), "
        "DIR/figures/compare_time_to_find_cdf.png, DIR/figures/compare_paired_time_to_find.png "
        "and each strategy's campaign in DIR/STRATEGY/.",
    )
    _common_arguments(p)
    p.add_argument(
        "--strategies",
        default=",".join(STRATEGIES),
        metavar="LIST",
        help="comma-separated strategies (default: %(default)s); expanding-square:last-known "
        "and expanding-square:predicted fly the square from the last known or the "
        "drift-corrected datum ([search] datum)",
    )
    p.set_defaults(func=run_compare_command)

    p = subparsers.add_parser(
        "tune",
        help="tune the paper's empirical parameters with Optuna",
        description="Search the paper's empirical parameters (omega weights summing to 1, "
        "sigma_v, tau, beta, alpha, alpha_s, delta, xi, the saliency threshold) with Optuna's "
        "seeded TPE. Objective: success rate first, then median time to find. The best "
        "parameters are evaluated on held-out missions and written to DIR/tuned.toml for "
        "--params. The study is stored in DIR, so running again resumes it.",
    )
    _common_arguments(p, missions=False)
    p.add_argument("--trials", type=integer, required=True, metavar="K", help="trials to run")
    p.add_argument(
        "--missions-per-trial",
        type=integer,
        default=20,
        metavar="M",
        help="missions flown by each trial (default: %(default)s)",
    )
    p.add_argument(
        "--holdout-missions",
        type=integer,
        default=None,
        metavar="H",
        help="held-out missions for the final evaluation (default: --missions-per-trial)",
    )
    _search_argument(p, "utility")
    p.set_defaults(func=run_tune_command)
