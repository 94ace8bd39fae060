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
    - ``detector_rate``: total ``detector.hits`` / total ``detector.frames``, ``None`` if 0 frames.
    - ``wall_time_s``: the sum of the missions' wall times (core-seconds), from ``wall_times``
      keyed by mission index; 0 without it.

    Percentiles are numpy's linear ``p50``/``p95``; a statistic over no value is ``None``.
    """
    ran = [ln for ln in lines if ln.get("outcome") != Outcome.ERROR.value]
    landed = [ln for ln in lines if is_success(ln)]
    frames = sum(int((ln.get("detector") or {}).get("frames") or 0) for ln in ran)
    hits = sum(int((ln.get("detector") or {}).get("hits") or 0) for ln in ran)
    errors = [ln.get("landing_error_m") for ln in landed]
    ttf = [ln.get("time_to_find_s") for ln in ran]
    sites = [ln.get("sites_visited") for ln in ran]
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
        "detector_rate": hits / frames if frames else None,
        "wall_time_s": float(sum(wall.get(int(ln["index"]), 0.0) for ln in lines if "index" in ln)),
    }
