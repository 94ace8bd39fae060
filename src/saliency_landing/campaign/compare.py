"""The same missions flown under several global search strategies, tabulated."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..config import Params, check
from ..metrics import aggregate, paired_comparison
from ..search.patterns import STRATEGIES
from .executors import MissionExecutor, check_options, executor_for
from .run import CampaignResult, finish_job, prepare_job, run_jobs
from .task import DEFAULT_MISSION, DrawFn, MissionFn


@dataclass(frozen=True)
class CompareResult:
    """The same seeds flown under several search strategies."""

    out: Path
    rows: tuple[dict[str, Any], ...]  #: one a strategy, as in compare.json
    campaigns: dict[str, CampaignResult]  #: each strategy's campaign (in out/STRATEGY/)
    markdown: str  #: the tables, as in compare.md
    figure: Path  #: the time-to-find CDF of every strategy
    paired: tuple[dict[str, Any], ...] = ()  #: one a strategy pair, as in compare.json
    paired_figure: Path | None = None  #: the paired differences of time to find
    #: the same pairs, timed from the end of the task (compare.json's "paired_since_search")
    paired_search: tuple[dict[str, Any], ...] = ()


def compare_row(strategy: str, lines: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One row of the compare table from a strategy's missions.jsonl lines."""
    summary = aggregate(lines)
    found = sum(ln.get("time_to_find_s") is not None for ln in lines)
    return {
        "strategy": strategy,
        "missions": summary["missions"],
        "success_rate": summary["success_rate"],
        "decoy_landings": summary["decoy_landings"],
        "found_rate": found / len(lines) if lines else None,
        "time_to_find_s": summary["time_to_find_s"],
        "sites_visited": summary["sites_visited"],
    }


def percent(value: float | None) -> str:
    """A fraction in [0, 1] as a table cell: ``"12.5 %"``, ``"–"`` for ``None``."""
    return "–" if value is None else f"{100 * value:.1f} %"


def number(value: float | None, digits: int = 0) -> str:
    """A number as a table cell with ``digits`` decimals, ``"–"`` for ``None``."""
    return "–" if value is None else f"{value:.{digits}f}"


def compare_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The compare table in Markdown, one row a strategy (see :func:`compare_row`)."""
    out = [
        "| strategy | missions | success | decoy landings | found | time to find median (s) "
        "| time to find p95 (s) | sites visited median | sites visited p95 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r['strategy']} | {r['missions']} | {percent(r['success_rate'])} | "
            f"{r['decoy_landings']} | {percent(r['found_rate'])} | "
            f"{number(r['time_to_find_s']['median'])} | {number(r['time_to_find_s']['p95'])} | "
            f"{number(r['sites_visited']['median'], 1)} | "
            f"{number(r['sites_visited']['p95'], 1)} |"
        )
    return "\n".join(out) + "\n"


def paired_rows(
    lines_by_strategy: Mapping[str, Sequence[Mapping[str, Any]]], *, since: str = "takeoff"
) -> list[dict]:
    """:func:`~saliency_landing.metrics.paired_comparison` of every strategy pair (a, b), in
    the order given (a before b), with the pair's names as ``a`` and ``b``; ``since`` as
    there."""
    names = list(lines_by_strategy)
    return [
        {
            "a": a,
            "b": b,
            **paired_comparison(lines_by_strategy[a], lines_by_strategy[b], since=since),
        }
        for i, a in enumerate(names)
        for b in names[i + 1 :]
    ]


def _interval(values: Sequence[float] | None, digits: int) -> str:
    if values is None:
        return "–"
    return f"{values[0]:.{digits}f} to {values[1]:.{digits}f}"


def paired_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The paired table in Markdown, one row a strategy pair (see :func:`paired_rows`)."""
    level = f"{100 * rows[0]['level']:.0f} %" if rows else "90 %"
    out = [
        f"| A | B | pairs | A faster / B faster / tied | median of t_A - t_B (s) | {level} "
        f"interval | median t_A / median t_B | {level} interval | P(A faster) |",
        "|---|---|---:|---|---:|---|---:|---|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r['a']} | {r['b']} | {r['pairs']} | {r['a_faster']} / {r['b_faster']} / "
            f"{r['tied']} | {number(r['median_difference_s'], 1)} | "
            f"{_interval(r['median_difference_interval_s'], 1)} | {number(r['median_ratio'], 3)} | "
            f"{_interval(r['median_ratio_interval'], 3)} | {number(r['p_a_faster'], 3)} |"
        )
    return "\n".join(out) + "\n"


PAIRED_NOTE = (
    "Paired by mission (the same seed and variation under both strategies); a mission that "
    "never found the helipad counts as slowest. The difference's median is over the pairs "
    "both found; intervals and P(A faster) (the share of resamples in which A's median time "
    "to find is lower) come from a bootstrap over the pairs."
)


#: the datums a ``expanding-square:DATUM`` strategy may name (``[search] datum``)
DATUMS = ("last-known", "predicted")


def split_strategy(label: str) -> tuple[str, str | None]:
    """``(strategy, datum)`` of a compare label: ``"utility"`` or ``"expanding-square:DATUM"``
    (the square from the last known or the drift-corrected datum); :class:`ConfigError` else."""
    name, colon, datum = label.partition(":")
    check_options(search=name)
    if not colon:
        return name, None
    check(
        name == "expanding-square" and datum in DATUMS,
        "strategies",
        label,
        f"a datum is for expanding-square only, one of {', '.join(DATUMS)}",
    )
    return name, datum


def folder_of(label: str) -> str:
    """The campaign folder's name of a compare label (``:`` becomes ``-``)."""
    return label.replace(":", "-")


def _params_for(label: str, params: Params) -> Params:
    """``params`` with the label's datum, if it names one."""
    _, datum = split_strategy(label)
    if datum is None:
        return params
    return dataclasses.replace(params, search=dataclasses.replace(params.search, datum=datum))


def _check_strategies(strategies: Sequence[str]) -> None:
    """At least one strategy, each known, none twice; else :class:`ConfigError`."""
    check(len(strategies) > 0, "strategies", tuple(strategies), "must not be empty")
    for s in strategies:
        split_strategy(s)
    check(
        len({folder_of(s) for s in strategies}) == len(strategies),
        "strategies",
        tuple(strategies),
        "has duplicates",
    )


SEARCH_NOTE = (
    "The same pairs timed from the end of the task: the takeoff, the transit and the task "
    "take the same time under every strategy, the return and the search do not."
)


def _write_table(
    out: Path,
    scenario: Any,
    seed: int,
    missions: int,
    rows: Sequence,
    paired: Sequence,
    paired_search: Sequence = (),
) -> str:
    """Write ``out/compare.md`` and ``out/compare.json``; return the Markdown tables."""
    table = compare_markdown(rows)
    if paired:
        table += "\n" + paired_markdown(paired) + "\n" + PAIRED_NOTE + "\n"
    if paired_search:
        table += "\n" + paired_markdown(paired_search) + "\n" + SEARCH_NOTE + "\n"
    (out / "compare.md").write_text(table, encoding="utf-8")
    stored = {
        "scenario": getattr(scenario, "name", None),
        "seed": seed,
        "missions": missions,
        "strategies": list(rows),
        "paired": list(paired),
        "paired_since_search": list(paired_search),
    }
    (out / "compare.json").write_text(
        json.dumps(stored, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    return table


def compare(
    scenario: Any,
    missions: int,
    *,
    out: str | Path,
    seed: int = 0,
    strategies: Sequence[str] = STRATEGIES,
    params: Params | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: MissionExecutor | None = None,
    mission: MissionFn | str = DEFAULT_MISSION,
    draw: DrawFn | None = None,
    figures: bool = True,
    progress: bool | None = None,
) -> CompareResult:
    """Fly the same missions (same seeds, same variations) under every strategy.

    A strategy is a search's name or ``expanding-square:DATUM`` (:func:`split_strategy`),
    which flies the square with ``[search] datum = DATUM``. Each strategy's campaign lives in
    ``out/STRATEGY/`` (``:`` as ``-``; resumable like any campaign);
    ``out/compare.json``, ``out/compare.md`` and ``out/figures/compare_time_to_find_cdf.png``
    hold the table and the figure; ``figures`` also writes each strategy's campaign figures.
    Other arguments as in :func:`run_campaign`.
    """
    check_options(missions=missions, workers=workers, scheduler=scheduler, seed=seed)
    _check_strategies(strategies)
    out = Path(out)
    params = params if params is not None else Params()
    jobs = [
        prepare_job(
            s,
            scenario,
            out / folder_of(s),
            missions=missions,
            seed=seed,
            search=split_strategy(s)[0],
            params=_params_for(s, params),
            mission=mission,
            draw=draw,
            first_index=0,
        )
        for s in strategies
    ]
    if any(job.tasks for job in jobs):
        with executor_for(executor, workers, scheduler) as ex:
            run_jobs(jobs, ex, desc=f"compare {getattr(scenario, 'name', '')}", progress=progress)
    campaigns = {job.label: finish_job(job, figures) for job in jobs}
    rows = tuple(compare_row(s, campaigns[s].lines) for s in strategies)
    lines = {s: campaigns[s].lines for s in strategies}
    paired = tuple(paired_rows(lines))
    paired_search = tuple(paired_rows(lines, since="search"))
    table = _write_table(out, scenario, seed, missions, rows, paired, paired_search)
    from ..report import compare_cdf_figure, paired_difference_figure

    figure = compare_cdf_figure(lines, out / "figures" / "compare_time_to_find_cdf.png")
    paired_fig = None
    if paired:
        paired_fig = paired_difference_figure(
            lines, paired, out / "figures" / "compare_paired_time_to_find.png"
        )
    return CompareResult(out, rows, campaigns, table, figure, paired, paired_fig, paired_search)
