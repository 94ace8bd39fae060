"""Scoring mission summaries: what counts as a success, and a campaign's aggregate.

Both campaigns and reports read summaries through these functions; they take the
JSON lines of ``missions.jsonl`` (plain mappings), so they work on files written earlier.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .interfaces.ports import Outcome, Surface


def is_success(line: Mapping[str, Any]) -> bool:
    """A mission succeeds when it landed on the target (the helipad's ASV)."""
    return (
        line.get("outcome") == Outcome.LANDED.value
        and line.get("landed_on") == Surface.TARGET.value
    )


def _stat(values: Iterable[float | None], q: float) -> float | None:
    """numpy's (linear) ``q``-th percentile of the finite values, ``None`` if there are none."""
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    return float(np.percentile(finite, q)) if finite else None


def aggregate(
    lines: Sequence[Mapping[str, Any]], *, wall_times: Mapping[int, float] | None = None
) -> dict[str, Any]:
    """The campaign.json aggregate of missions.jsonl lines.

    - ``success_rate``: missions that landed on the target / all missions (errors included).
    - ``landing_error_m``: over the missions that landed on the target.
    - ``time_to_find_s``: over the missions that found the helipad (its value is not None).
    - ``sites_visited``: over the missions that ran (not ``error``).
    - ``touchdown_speed_mps``: the sink rate at contact (``touchdown.impact_speed_mps``) over
      every mission that touched down (on anything), with its ``p99``.
    - ``detector_rate``: total ``detector.hits`` / total ``detector.frames``, ``None`` if 0 frames.
    - ``wall_time_s``: the sum of the missions' wall times (core-seconds), from ``wall_times``
      keyed by mission index; 0 without it.

    Percentiles are numpy's linear ``p50``/``p95``/``p99``; a statistic over no value is ``None``.
    """
    ran = [ln for ln in lines if ln.get("outcome") != Outcome.ERROR.value]
    landed = [ln for ln in lines if is_success(ln)]
    frames = sum(int((ln.get("detector") or {}).get("frames") or 0) for ln in ran)
    hits = sum(int((ln.get("detector") or {}).get("hits") or 0) for ln in ran)
    errors = [ln.get("landing_error_m") for ln in landed]
    ttf = [ln.get("time_to_find_s") for ln in ran]
    sites = [ln.get("sites_visited") for ln in ran]
    sinks = [(ln.get("touchdown") or {}).get("impact_speed_mps") for ln in ran]
    wall = wall_times or {}
    n = len(lines)
    return {
        "missions": n,
        "success_rate": len(landed) / n if n else None,
        "decoy_landings": sum(ln.get("landed_on") == Surface.DECOY.value for ln in lines),
        "water_landings": sum(ln.get("landed_on") == Surface.WATER.value for ln in lines),
        "aborted": sum(ln.get("outcome") == Outcome.ABORTED.value for ln in lines),
        "timeouts": sum(ln.get("outcome") == Outcome.TIMEOUT.value for ln in lines),
        "errors": n - len(ran),
        "landing_error_m": {
            "median": _stat(errors, 50),
            "p95": _stat(errors, 95),
            "max": max((float(e) for e in errors if e is not None), default=None),
        },
        "sites_visited": {"median": _stat(sites, 50), "p95": _stat(sites, 95)},
        "time_to_find_s": {"median": _stat(ttf, 50), "p95": _stat(ttf, 95)},
        "touchdown_speed_mps": {
            "median": _stat(sinks, 50),
            "p95": _stat(sinks, 95),
            "p99": _stat(sinks, 99),
            "max": _stat(sinks, 100),
        },
        "detector_rate": hits / frames if frames else None,
        "wall_time_s": float(sum(wall.get(int(ln["index"]), 0.0) for ln in lines if "index" in ln)),
    }


#: the phases before the search: a mission's time to find "since the search" leaves them out
BEFORE_SEARCH = ("takeoff_learn", "transit", "task")


def _time_to_find(line: Mapping[str, Any], since: str = "takeoff") -> float:
    """A mission's time to find (s) from takeoff or, ``since = "search"``, from the end of
    its task (:data:`BEFORE_SEARCH` phases' times left out); ``inf`` (slowest) when it never
    found the helipad or failed."""
    v = line.get("time_to_find_s")
    if line.get("outcome") == Outcome.ERROR.value or v is None or not math.isfinite(float(v)):
        return math.inf
    if since == "search":
        phases = line.get("phase_time_s") or {}
        return float(v) - sum(float(phases.get(k) or 0.0) for k in BEFORE_SEARCH)
    return float(v)


def _pair_key(line: Mapping[str, Any]) -> tuple[Any, Any]:
    return (line.get("index"), line.get("seed"))


def paired_times(
    lines_a: Sequence[Mapping[str, Any]],
    lines_b: Sequence[Mapping[str, Any]],
    *,
    since: str = "takeoff",
) -> tuple[np.ndarray, np.ndarray]:
    """Times to find of the missions flown under both A and B, paired by (index, seed).

    Returns two float64 arrays of equal length, ordered by mission index; a mission that
    never found the helipad (or ended in ``error``) counts as ``inf``: slowest. ``since``:
    ``"takeoff"`` or ``"search"`` (from the end of the task, :func:`_time_to_find`).
    """
    if since not in ("takeoff", "search"):
        raise ValueError(f"since = {since!r}: must be 'takeoff' or 'search'")
    b_by_key = {_pair_key(ln): ln for ln in lines_b}
    pairs = [(ln, b_by_key[_pair_key(ln)]) for ln in lines_a if _pair_key(ln) in b_by_key]
    pairs.sort(key=lambda p: (not isinstance(p[0].get("index"), int), p[0].get("index") or 0))
    a = np.array([_time_to_find(p[0], since) for p in pairs], np.float64)
    b = np.array([_time_to_find(p[1], since) for p in pairs], np.float64)
    return a, b


def _median_ratio(a: np.ndarray, b: np.ndarray) -> float:
    """median(a) / median(b), ``inf``/``nan`` safe (``nan`` when it is undefined)."""
    ma, mb = float(np.median(a)), float(np.median(b))
    if not (math.isfinite(ma) and math.isfinite(mb)) or mb <= 0:
        return math.nan
    return ma / mb


def paired_comparison(
    lines_a: Sequence[Mapping[str, Any]],
    lines_b: Sequence[Mapping[str, Any]],
    *,
    resamples: int = 4000,
    level: float = 0.90,
    seed: int = 0,
    since: str = "takeoff",
) -> dict[str, Any]:
    """A against B on the same missions: the paired difference of time to find.

    Missions are paired by (index, seed) (:func:`paired_times`; never found = slowest); the
    times run from takeoff or, ``since = "search"``, from the end of the task (the part of
    a mission the search strategy decides).

    - ``a_faster`` / ``b_faster`` / ``tied``: counts of pairs.
    - ``median_difference_s``: median of ``t_a - t_b`` over the pairs both found, with its
      bootstrap interval at ``level`` (pairs resampled with replacement).
    - ``median_ratio``: median(t_a) / median(t_b) over all pairs, with its interval.
    - ``p_a_faster``: the fraction of bootstrap resamples in which A's median time to find is
      lower than B's.

    The bootstrap draws from ``numpy.random.default_rng(seed)``, so the result is
    deterministic. A statistic that is undefined (no pair, or a median that is "never") is
    ``None``.
    """
    if not (isinstance(resamples, int) and resamples >= 100):
        raise ValueError(f"resamples = {resamples!r}: must be an integer >= 100")
    if not 0 < level < 1:
        raise ValueError(f"level = {level!r}: must be in (0, 1)")
    a, b = paired_times(lines_a, lines_b, since=since)
    n = len(a)
    both = np.isfinite(a) & np.isfinite(b)
    out: dict[str, Any] = {
        "pairs": n,
        "both_found": int(both.sum()),
        "a_faster": int(np.sum(a < b)),
        "b_faster": int(np.sum(b < a)),
        "tied": int(np.sum(a == b)),
        "level": level,
        "median_difference_s": None,
        "median_difference_interval_s": None,
        "median_ratio": None,
        "median_ratio_interval": None,
        "p_a_faster": None,
    }
    if n == 0:
        return out
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(resamples, n))
    lo_q, hi_q = 50 * (1 - level), 50 * (1 + level)
    diff = np.full(n, np.nan)
    diff[both] = a[both] - b[both]
    if both.any():
        out["median_difference_s"] = float(np.nanmedian(diff))
        boot = diff[idx]
        ok = ~np.all(np.isnan(boot), axis=1)
        meds = np.nanmedian(boot[ok], axis=1)
        out["median_difference_interval_s"] = [
            float(np.percentile(meds, lo_q)),
            float(np.percentile(meds, hi_q)),
        ]
    ma, mb = np.median(a[idx], axis=1), np.median(b[idx], axis=1)
    out["p_a_faster"] = float(np.mean(ma < mb))
    ratio = _median_ratio(a, b)
    if math.isfinite(ratio):
        out["median_ratio"] = ratio
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(np.isfinite(ma) & np.isfinite(mb) & (mb > 0), ma / mb, np.nan)
        r = r[np.isfinite(r)]
        if r.size:
            out["median_ratio_interval"] = [
                float(np.percentile(r, lo_q)),
                float(np.percentile(r, hi_q)),
            ]
    return out
