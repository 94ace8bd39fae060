"""The paper's Fig. 8: the criteria maps and the utility side by side at several moments.

Rows are moments; columns are ``G_v``, ``G_a``, ``G_p``, ``G_l`` and ``Psi``. Each map
is drawn with east to the right and north up (cell (i, j) at x = i, y = j); the G maps
on a fixed [0, 1] grey scale, Psi stretched to its own range so that its brightest
cell is the next vantage point, as in the paper. matplotlib is imported lazily and
drawn with the Agg canvas (no pyplot, no display).

Example, from a kinematic rollout of the paper's search::

    import numpy as np
    from saliency_landing.geo import GridSpec
    from saliency_landing.search import GlobalSearch, plot_search_maps, rollout

    search = GlobalSearch(GridSpec(), rng=np.random.default_rng(0))
    run = rollout(search, start_enu_m=(0, 0), n_sites=40, snapshot_sites=(0, 15, 39))
    snaps = run.snapshots
    plot_search_maps(
        [s.maps for s in snaps], "fig8.png",
        titles=[f"site {s.site + 1}, t = {s.time_s:.0f} s" for s in snaps],
        uav_cells=[s.uav_cell for s in snaps], vantage_cells=[s.vantage_cell for s in snaps],
    )
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .utility import MAP_NAMES

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_COLUMN_TITLES = {
    "G_v": "$G_v$",
    "G_a": "$G_a$",
    "G_p": "$G_p$",
    "G_l": "$G_l$",
    "Psi": r"$\Psi$",
}


def _per_row(name: str, values, rows: int) -> list:
    if values is None:
        return [None] * rows
    values = list(values)
    if len(values) != rows:
        raise ValueError(f"{name} must have one entry per snapshot ({rows}), got {len(values)}")
    return values


def search_maps_figure(
    snapshots: Sequence[Mapping[str, np.ndarray]],
    *,
    titles: Sequence[str] | None = None,
    uav_cells: Sequence[tuple[float, float] | None] | None = None,
    vantage_cells: Sequence[tuple[int, int] | None] | None = None,
    panel_size_in: float = 2.2,
) -> Figure:
    """A matplotlib ``Figure`` of Fig. 8 (see :func:`plot_search_maps` for the arguments).

    Axes are in row-major order (row = snapshot, column = map); each image's data is
    the map transposed (``map.T``) with ``origin="lower"``, so x is i (east), y is j (north).
    """
    from matplotlib.figure import Figure

    snapshots = list(snapshots)
    if not snapshots:
        raise ValueError("snapshots must hold at least one mapping of maps, got none")
    rows = len(snapshots)
    titles = _per_row("titles", titles, rows)
    uav_cells = _per_row("uav_cells", uav_cells, rows)
    vantage_cells = _per_row("vantage_cells", vantage_cells, rows)
    shape = None
    for r, snap in enumerate(snapshots):
        for key in MAP_NAMES:
            if key not in snap:
                raise ValueError(f"snapshots[{r}] has no map {key!r} (keys: {sorted(snap)})")
            arr = np.asarray(snap[key])
            if arr.ndim != 2 or (shape is not None and arr.shape != shape):
                raise ValueError(
                    f"snapshots[{r}][{key!r}] must be a 2-D map of shape {shape or '(n, m)'}, "
                    f"got shape {arr.shape}"
                )
            shape = arr.shape
    assert shape is not None
    n, m = shape
    cols = len(MAP_NAMES)
    aspect = m / n
    fig = Figure(figsize=(cols * panel_size_in, rows * panel_size_in * aspect + 0.4))
    axes = fig.subplots(rows, cols, squeeze=False)
    extent = (-0.5, n - 0.5, -0.5, m - 0.5)
    for r, snap in enumerate(snapshots):
        for c, key in enumerate(MAP_NAMES):
            ax = axes[r][c]
            data = np.asarray(snap[key], dtype=np.float64).T
            if key == "Psi":
                lo, hi = float(data.min()), float(data.max())
                vmin, vmax = lo, (hi if hi > lo else lo + 1.0)
            else:
                vmin, vmax = 0.0, 1.0
            ax.imshow(
                data,
                origin="lower",
                extent=extent,
                cmap="gray",
                vmin=vmin,
                vmax=vmax,
                interpolation="nearest",
            )
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(_COLUMN_TITLES[key])
            if c == 0 and titles[r] is not None:
                ax.set_ylabel(titles[r], fontsize=8)
            if uav_cells[r] is not None:
                ax.plot(*uav_cells[r], marker="^", color="tab:cyan", markersize=5, ls="none")
            if vantage_cells[r] is not None:
                ax.plot(
                    *vantage_cells[r],
                    marker="s",
                    markerfacecolor="none",
                    markeredgecolor="tab:red",
                    markersize=6,
                    ls="none",
                )
    fig.tight_layout()
    return fig


def plot_search_maps(
    snapshots: Sequence[Mapping[str, np.ndarray]],
    path,
    *,
    titles: Sequence[str] | None = None,
    uav_cells: Sequence[tuple[float, float] | None] | None = None,
    vantage_cells: Sequence[tuple[int, int] | None] | None = None,
    dpi: int = 120,
) -> Path:
    """Save the paper's Fig. 8 for ``snapshots`` as a PNG at ``path``; return the path.

    ``snapshots``: one mapping per row with the ``(n, m)`` maps ``G_v``, ``G_a``,
    ``G_p``, ``G_l`` and ``Psi`` (e.g. :attr:`GlobalSearch.maps` or
    :attr:`SearchSnapshot.maps`). ``titles`` label the rows; ``uav_cells`` (cyan
    triangle) and ``vantage_cells`` (red square) mark, per row, the UAV's cell and the
    chosen vantage point (``None`` entries are left unmarked). Parent directories are
    created. Missing maps or lists of the wrong length raise ``ValueError``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    out = Path(path)
    if out.suffix.lower() != ".png":
        raise ValueError(f"path must name a .png file, got {str(path)!r}")
    fig = search_maps_figure(
        snapshots, titles=titles, uav_cells=uav_cells, vantage_cells=vantage_cells
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=dpi, format="png")
    return out
