"""Figures and files of single missions, campaigns and comparisons (PNG, matplotlib's Agg).

Single missions: :func:`write_mission_outputs` writes ``summary.json``, ``events.jsonl``
and ``figures/`` (trajectory map, the global search's maps as the paper's Fig. 8, and
perception snapshots as its Figs. 2, 3, 9-11) for a :class:`~.runner.MissionResult`.

The figure functions take missions.jsonl lines (dicts, as ``campaign`` writes them), write one PNG
and return its path. The statistics they plot are plain functions (:func:`empirical_cdf`,
:func:`wilson_interval`, :func:`success_by_bin`, :func:`success_by_value`) so they can be
checked on their own. No pyplot: figures are built on their own canvas, so nothing global
(backend, open-figure list) is touched.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OutputError
from .metrics import is_success, paired_times

Line = Mapping[str, Any]


# --------------------------------------------------------------------------- statistics


def empirical_cdf(
    values: Sequence[float | None], *, total: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Empirical CDF of the finite ``values`` (``None``, NaN and inf are left out).

    Returns ``(x, y)``: ``x`` the sorted finite values (float64), ``y[k] = (k + 1) / total``
    with ``total`` = the number of finite values by default. Pass the number of missions as
    ``total`` for a CDF that levels off at the fraction of missions with a value (e.g. the
    fraction that found the helipad).
    """
    x = np.sort(np.array([float(v) for v in values if v is not None and math.isfinite(v)]))
    n = len(x) if total is None else total
    if n < len(x) or n < 0:
        raise ValueError(f"total = {total!r}: must be >= the {len(x)} finite values")
    y = np.arange(1, len(x) + 1, dtype=np.float64) / max(n, 1)
    return x, y


def wilson_interval(successes: int, n: int, *, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a success rate ``successes / n`` (95 % with ``z = 1.96``).

    Returns ``(low, high)`` in [0, 1]; ``(0, 1)`` when ``n == 0``.
    """
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"successes, n = {(successes, n)!r}: need 0 <= successes <= n")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # The interval holds p itself; at p = 0 or 1 rounding can put a bound a hair past it.
    return min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half))


@dataclass(frozen=True)
class RateBin:
    """Success rate of the missions whose value lies in ``[low, high)`` (or equals ``low``)."""

    low: float
    high: float
    missions: int
    successes: int

    @property
    def rate(self) -> float | None:
        return self.successes / self.missions if self.missions else None


def success_by_bin(
    values: Sequence[float], successes: Sequence[bool], edges: Sequence[float]
) -> list[RateBin]:
    """Success rate per bin ``[edges[k], edges[k+1])``; the last bin includes its upper edge.

    ``values`` and ``successes`` pair up (one a mission); values outside the edges are left out.
    """
    if len(values) != len(successes):
        raise ValueError(
            f"values, successes: lengths {len(values)} and {len(successes)} must match"
        )
    e = np.asarray(edges, dtype=np.float64)
    if e.ndim != 1 or len(e) < 2 or np.any(np.diff(e) <= 0):
        raise ValueError(f"edges = {list(edges)!r}: must be >= 2 increasing values")
    v = np.asarray(values, dtype=np.float64)
    ok = np.asarray(successes, dtype=bool)
    k = np.searchsorted(e, v, side="right") - 1
    k[v == e[-1]] = len(e) - 2
    inside = (k >= 0) & (k < len(e) - 1)
    bins = []
    for b in range(len(e) - 1):
        sel = inside & (k == b)
        bins.append(RateBin(float(e[b]), float(e[b + 1]), int(sel.sum()), int(ok[sel].sum())))
    return bins


def success_by_value(values: Sequence[float], successes: Sequence[bool]) -> list[RateBin]:
    """Success rate per distinct value (for categories such as the sea state)."""
    if len(values) != len(successes):
        raise ValueError(
            f"values, successes: lengths {len(values)} and {len(successes)} must match"
        )
    out = []
    for value in sorted(set(values)):
        sel = [s for v, s in zip(values, successes, strict=True) if v == value]
        out.append(RateBin(float(value), float(value), len(sel), sum(map(bool, sel))))
    return out


# --------------------------------------------------------------------------- variation keys


def drift_m(line: Line) -> float | None:
    """The drawn drift of the target (m), from the line's variation."""
    v = (line.get("variation") or {}).get("target_drift_m")
    return None if v is None else float(v)


def wind_speed_mps(line: Line) -> float | None:
    """The drawn mean wind speed (m/s): the norm of ``wind_mean_mps`` (a vector or a speed)."""
    v = (line.get("variation") or {}).get("wind_mean_mps")
    if v is None:
        return None
    return float(np.hypot(*v)) if isinstance(v, list | tuple) else abs(float(v))


def sea_state(line: Line) -> int | None:
    """The drawn sea state (0..5)."""
    v = (line.get("variation") or {}).get("sea_state")
    return None if v is None else int(v)


# --------------------------------------------------------------------------- figures


def _figure(width_in: float = 6.4, height_in: float = 4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _step_cdf(ax, values, *, total: int | None, label: str | None = None) -> None:
    x, y = empirical_cdf(values, total=total)
    if len(x):
        ax.step(np.r_[x[0], x], np.r_[0.0, y], where="post", label=label)
    elif label is not None:
        ax.plot([], [], label=f"{label} (none)")


def landing_error_cdf_figure(lines: Sequence[Line], path: str | Path) -> Path:
    """CDF of the landing error (m) of the missions that landed on the target."""
    errors = [ln.get("landing_error_m") for ln in lines if is_success(ln)]
    fig, ax = _figure()
    _step_cdf(ax, errors, total=None)
    ax.set_xlabel("landing error (m): touchdown to helipad centre")
    ax.set_ylabel("fraction of target landings")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"Landing error ({len(errors)} landings on the target of {len(lines)} missions)")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def time_to_find_cdf_figure(lines: Sequence[Line], path: str | Path) -> Path:
    """Fraction of all missions (errors included) that had found the helipad by time t; the
    curve levels off at the fraction that ever found it."""
    found = [ln.get("time_to_find_s") for ln in lines]
    fig, ax = _figure()
    _step_cdf(ax, found, total=len(lines))
    ax.set_xlabel("time to find the helipad (s)")
    ax.set_ylabel("fraction of missions")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"Time to find ({sum(v is not None for v in found)} of {len(lines)} missions)")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def success_rate_figure(
    lines: Sequence[Line],
    path: str | Path,
    *,
    key: Callable[[Line], float | None],
    xlabel: str,
    bins: int | None = 6,
) -> Path | None:
    """Success rate (with 95 % Wilson intervals and counts) against a drawn variation.

    ``key`` extracts the value from a line; ``bins=None`` gives one bar per distinct value.
    Missions without the value are left out; returns ``None`` (and writes nothing) if none
    has it.
    """
    pairs = [(key(ln), is_success(ln)) for ln in lines]
    pairs = [(v, s) for v, s in pairs if v is not None]
    if not pairs:
        return None
    values = [v for v, _ in pairs]
    oks = [s for _, s in pairs]
    if bins is None:
        groups = success_by_value(values, oks)
        centres = np.array([g.low for g in groups])
        widths = np.full(len(groups), 0.8)
    else:
        lo, hi = min(values), max(values)
        edges = np.linspace(lo, hi, bins + 1) if hi > lo else np.array([lo - 0.5, lo + 0.5])
        groups = [g for g in success_by_bin(values, oks, edges) if g.missions]
        centres = np.array([(g.low + g.high) / 2 for g in groups])
        widths = np.array([0.9 * (g.high - g.low) for g in groups])
    rates = np.array([g.rate for g in groups], dtype=np.float64)
    ci = np.array([wilson_interval(g.successes, g.missions) for g in groups])
    fig, ax = _figure()
    ax.bar(centres, rates, width=widths, color="tab:blue", alpha=0.7)
    ax.errorbar(centres, rates, yerr=[rates - ci[:, 0], ci[:, 1] - rates], fmt="none", ecolor="k")
    for c, g in zip(centres, groups, strict=True):
        ax.annotate(f"n={g.missions}", (c, 0.02), ha="center", fontsize=8)
    if bins is None:
        ax.set_xticks(centres)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("success rate (landed on the target)")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"Success rate by {xlabel.split(' (')[0]} ({len(pairs)} missions)")
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, path)


def campaign_figures(lines: Sequence[Line], out_dir: str | Path) -> list[Path]:
    """All campaign figures into ``out_dir``: ``landing_error_cdf.png``,
    ``time_to_find_cdf.png`` and ``success_by_{drift,wind,sea_state}.png`` (each of the last
    three only when the missions drew that variation). Returns the paths written."""
    out = Path(out_dir)
    written = [
        landing_error_cdf_figure(lines, out / "landing_error_cdf.png"),
        time_to_find_cdf_figure(lines, out / "time_to_find_cdf.png"),
    ]
    for name, key, xlabel, bins in (
        ("drift", drift_m, "target drift (m)", 6),
        ("wind", wind_speed_mps, "mean wind speed (m/s)", 6),
        ("sea_state", sea_state, "sea state", None),
    ):
        path = success_rate_figure(
            lines, out / f"success_by_{name}.png", key=key, xlabel=xlabel, bins=bins
        )
        if path is not None:
            written.append(path)
    return written


def compare_cdf_figure(lines_by_strategy: Mapping[str, Sequence[Line]], path: str | Path) -> Path:
    """Time-to-find CDF of each strategy over all its missions (a curve levels off at the
    fraction of missions that found the helipad), with the success rate in the legend."""
    fig, ax = _figure()
    for strategy, lines in lines_by_strategy.items():
        ok = sum(map(is_success, lines))
        label = f"{strategy} (success {ok}/{len(lines)})"
        _step_cdf(ax, [ln.get("time_to_find_s") for ln in lines], total=len(lines), label=label)
    ax.set_xlabel("time to find the helipad (s)")
    ax.set_ylabel("fraction of missions")
    ax.set_ylim(0, 1.02)
    ax.set_title("Time to find, same missions under each search strategy")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return _save(fig, path)


def _paired_panels(axes, a: np.ndarray, b: np.ndarray, row: Mapping[str, Any]) -> None:
    """Scatter of t_A against t_B (never found drawn on the frame's edge) and the histogram
    of t_A - t_B over the pairs both found."""
    scatter, hist = axes
    finite = np.r_[a[np.isfinite(a)], b[np.isfinite(b)]]
    top = float(finite.max()) * 1.08 if finite.size else 1.0
    edge = top * 1.04
    xa, xb = np.where(np.isfinite(a), a, edge), np.where(np.isfinite(b), b, edge)
    scatter.scatter(xb, xa, s=12, alpha=0.7)
    scatter.plot([0, edge], [0, edge], color="0.4", lw=1, ls="--", label="equal")
    scatter.set_xlim(0, edge * 1.02)
    scatter.set_ylim(0, edge * 1.02)
    scatter.set_xlabel(f"{row['b']}: time to find (s); never = right edge")
    scatter.set_ylabel(f"{row['a']}: time to find (s); never = top edge")
    scatter.set_title(
        f"{row['a']} faster on {row['a_faster']} (below the line), {row['b']} on {row['b_faster']}"
    )
    scatter.grid(alpha=0.3)
    both = np.isfinite(a) & np.isfinite(b)
    d = a[both] - b[both]
    if d.size:
        hist.hist(d, bins=min(30, max(5, d.size // 3)), color="C0", alpha=0.8)
        hist.axvline(0.0, color="0.3", lw=1)
        hist.axvline(float(np.median(d)), color="C3", lw=1.5, label="median")
        iv = row.get("median_difference_interval_s")
        if iv is not None:
            hist.axvspan(iv[0], iv[1], color="C3", alpha=0.15, label="interval of the median")
        hist.legend(loc="upper right", fontsize="small")
    p = row.get("p_a_faster")
    hist.set_title(
        f"t_A - t_B, {d.size} pairs both found; P(A faster) = " + ("–" if p is None else f"{p:.2f}")
    )
    hist.set_xlabel(f"{row['a']} minus {row['b']} (s)")
    hist.set_ylabel("missions")
    hist.grid(alpha=0.3)


def paired_difference_figure(
    lines_by_strategy: Mapping[str, Sequence[Line]],
    rows: Sequence[Mapping[str, Any]],
    path: str | Path,
) -> Path:
    """One row a strategy pair: t_A against t_B on the same missions, and the histogram of
    the paired differences with their median and its bootstrap interval."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = max(1, len(rows))
    fig = Figure(figsize=(11.0, 4.2 * n), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(n, 2, squeeze=False)
    for k, row in enumerate(rows):
        a, b = paired_times(lines_by_strategy[row["a"]], lines_by_strategy[row["b"]])
        _paired_panels(axes[k], a, b, row)
    return _save(fig, path)


# --------------------------------------------------------------------------- single missions


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def write_mission_outputs(result, out_dir, *, figures: bool = True) -> list[Path]:
    """Write ``events.jsonl``, ``figures/*.png`` and, last, ``summary.json`` of one mission;
    return the paths written.

    A previous mission's summary and figures in ``out_dir`` are removed first, so the folder
    holds this mission's files only, and a ``summary.json`` means they are all there. A write
    the disk refuses raises :class:`~.errors.OutputError` naming ``out`` and the file.
    """
    out = Path(out_dir)
    fig_dir = out / "figures"
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").unlink(missing_ok=True)
        for name in MISSION_FIGURES:
            (fig_dir / name).unlink(missing_ok=True)
        p = out / "events.jsonl"
        written = [p]
        with p.open("w") as fh:
            for ev in result.events:
                fh.write(json.dumps(_jsonable(ev)) + "\n")
        if figures:
            fig_dir.mkdir(exist_ok=True)
            written += _mission_figures(result, fig_dir)
        p = out / "summary.json"
        text = json.dumps(_jsonable(result.summary), indent=2) + "\n"
        partial = out / "summary.json.partial"
        partial.write_text(text)
        partial.replace(p)
        written.insert(0, p)
    except OSError as exc:
        (out / "summary.json.partial").unlink(missing_ok=True)
        raise OutputError(
            f"out = {str(out)!r}: cannot write {exc.filename or 'a file'} "
            f"({exc.strerror or exc}); the mission's outputs there are incomplete"
        ) from None
    return written


#: The figures :func:`write_mission_outputs` may write, in ``figures/``.
MISSION_FIGURES = ("trajectory.png", "search_maps.png", "perception.png")


def _mission_figures(result, fig_dir: Path) -> list[Path]:
    """The figures of one mission in ``fig_dir`` (names from :data:`MISSION_FIGURES`)."""
    written = [plot_trajectory(result, fig_dir / "trajectory.png")]
    # a baseline search (search.patterns) has no criteria maps to draw
    snaps = [snap for snap in result.search_snapshots if snap[1]]
    if snaps:
        from .search.plot import plot_search_maps

        picks = sorted({0, len(snaps) // 2, len(snaps) - 1})
        written.append(
            plot_search_maps(
                [snaps[i][1] for i in picks],
                fig_dir / "search_maps.png",
                titles=[snaps[i][0] for i in picks],
            )
        )
    if result.perception_snapshots:
        written.append(
            plot_perception_snapshots(result.perception_snapshots, fig_dir / "perception.png")
        )
    return written


def plot_trajectory(result, path) -> Path:
    """Map of the mission: UAV path, ASV and decoy paths, numbered vantage points, inspections
    and touchdown."""
    tr = result.trajectory
    fig, ax = _figure(8.0, 7.0)
    uav, target = tr["uav"], tr["target"]
    if len(uav):
        ax.plot(uav[:, 0], uav[:, 1], "-", color="tab:blue", lw=1.0, label="UAV")
        ax.plot(
            target[:, 0], target[:, 1], "-", color="tab:green", lw=2.5, label="ASV with helipad"
        )
        ax.plot(target[0, 0], target[0, 1], "o", color="tab:green", ms=6)
        ax.plot(target[-1, 0], target[-1, 1], "s", color="tab:green", ms=7)
        decoys = tr["decoys"]
        for k in range(decoys.shape[1]):
            ax.plot(decoys[:, k, 0], decoys[:, k, 1], "-", color="tab:orange", lw=2)
            ax.plot(
                decoys[-1, k, 0],
                decoys[-1, k, 1],
                "D",
                color="tab:orange",
                ms=6,
                label="distractor" if k == 0 else None,
            )
    for vp in result.vantage_points:
        x, y = vp["enu_m"]
        ax.plot(x, y, "o", mfc="none", mec="k", ms=11)
        ax.annotate(str(vp["site"]), (x, y), ha="center", va="center", fontsize=7)
    for ins in result.inspections:
        x, y = ins["enu_m"]
        ax.plot(
            x,
            y,
            "*" if ins["accepted"] else "x",
            color="tab:red",
            ms=12 if ins["accepted"] else 9,
            label=("inspection: accepted" if ins["accepted"] else "inspection: rejected"),
        )
    td = result.summary.get("touchdown")
    if td:
        ax.plot(
            td["position_enu_m"][0],
            td["position_enu_m"][1],
            "v",
            color="k",
            ms=9,
            label="touchdown",
        )
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=False))
    ax.legend(uniq.values(), uniq.keys(), loc="best", fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    s = result.summary
    ax.set_title(
        f"{s['scenario']} seed {s['seed']}: {s['outcome']}"
        + (f" on {s['landed_on']}" if s["landed_on"] else "")
        + f", {s['sites_visited']} vantage points"
    )
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_perception_snapshots(snapshots, path) -> Path:
    """Input frames with detections beside the weighted saliency maps with the tracker box
    (the paper's Figs. 2, 3, 9-11)."""
    import matplotlib.patches as mpatches
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = len(snapshots)
    fig = Figure(figsize=(8.0, 3.0 * n), dpi=90, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(n, 2, squeeze=False)
    for row, snap in zip(axes, snapshots, strict=True):
        frame = snap["frame"][:, :, ::-1]
        row[0].imshow(frame)
        row[1].imshow(snap["saliency"], cmap="gray", vmin=0, vmax=1)
        det = snap.get("detection")
        if det is not None:
            row[0].add_patch(
                mpatches.Circle(det.center_px, det.radius_px, fill=False, ec="red", lw=1.5)
            )
        scale = snap.get("scale", 1)
        for obj in snap.get("objects", []):
            x, y, w, h = obj.box_px
            row[0].add_patch(mpatches.Rectangle((x, y), w, h, fill=False, ec="yellow", lw=1))
            row[1].add_patch(
                mpatches.Rectangle(
                    (x / scale, y / scale), w / scale, h / scale, fill=False, ec="yellow", lw=1
                )
            )
        track = snap.get("track")
        if track is not None and not track.lost:
            x, y, w, h = track.box_px
            row[1].add_patch(
                mpatches.Rectangle(
                    (x / scale, y / scale), w / scale, h / scale, fill=False, ec="cyan", lw=1.5
                )
            )
        row[0].set_title(
            f"{snap['label']} (t = {snap['time_s']:.0f} s, z = {snap['altitude_m']:.1f} m)",
            fontsize=8,
        )
        row[1].set_title("weighted saliency", fontsize=8)
        for ax in row:
            ax.set_axis_off()
    return _save(fig, path)
