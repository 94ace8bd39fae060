"""Baseline search strategies with the interface of :class:`~.utility.GlobalSearch`.

Each baseline flies a fixed geometric pattern of grid cells that starts at the last
known position of the helipad (the cell of the latest :meth:`report` inside the grid;
home's cell, the grid's centre, before any) and restarts there whenever a new report
arrives. Cells of a pattern that fall outside the grid are skipped, so a vantage point
is always a grid cell. :meth:`next_vantage_point` returns the pattern's current cell;
a :meth:`visit` of that cell advances to the next one, and a pattern that is done
starts over (a new lap).

* :class:`LawnmowerSearch`: boustrophedon (parallel-track) coverage of the whole grid
  with east-west lanes one cell apart. It sweeps the last known position's lane
  eastwards from that cell, then the lanes to the north, alternating direction, then
  the rest of the first lane westwards and the lanes to the south.
* :class:`ExpandingSquareSearch`: the IAMSAR expanding-square search, a square spiral
  from the datum with legs of 1, 1, 2, 2, 3, 3, ... cells (track spacing one cell),
  first leg north, every turn 90 degrees to the right, until the whole grid is covered.
* :class:`HoverSearch`: stay at the last known position, which is what PX4 and
  ArduPilot precision landing do today when the target is lost.
"""

from __future__ import annotations

import math
import typing

import numpy as np

from ..config import SearchParams, StrategyName
from ..geo import GridSpec, LocalFrame
from .utility import (
    CellGeoreference,
    GlobalSearch,
    VantagePoint,
    check_dt,
    check_rng,
    enu_xy,
    resolve_params,
)

#: Strategy names accepted by :func:`make_search`: those of ``SearchParams.strategy``.
STRATEGIES: tuple[str, ...] = typing.get_args(StrategyName)

#: Expanding-square leg directions (di, dj): north, east, south, west (right turns).
_CLOCKWISE = ((0, 1), (1, 0), (0, -1), (-1, 0))


def lawnmower_cells(grid: GridSpec, origin: tuple[int, int]) -> np.ndarray:
    """The lawnmower's cells from ``origin``: ``(n * m, 2)`` int array of ``(i, j)``, each once.

    Lanes are rows of constant j. Order: lane j0 from i0 east to the edge; lanes
    j0+1 .. m-1, the first westwards, alternating; lane j0 from i0-1 west to the edge;
    lanes j0-1 .. 0, the first eastwards, alternating.
    """
    n, m = grid.shape
    i0, j0 = _check_origin(grid, origin)
    east = np.arange(n)
    west = east[::-1]
    lanes: list[tuple[np.ndarray, int]] = [(np.arange(i0, n), j0)]
    lanes += [(west if k % 2 == 0 else east, j) for k, j in enumerate(range(j0 + 1, m))]
    lanes.append((np.arange(i0 - 1, -1, -1), j0))
    lanes += [(east if k % 2 == 0 else west, j) for k, j in enumerate(range(j0 - 1, -1, -1))]
    return np.concatenate(
        [np.stack([ii, np.full(ii.size, j)], axis=1) for ii, j in lanes if ii.size]
    ).astype(np.int64)


def expanding_square_cells(grid: GridSpec, origin: tuple[int, int]) -> np.ndarray:
    """The expanding square's cells from ``origin``: ``(n * m, 2)`` int array, each grid cell once.

    The spiral's legs have 1, 1, 2, 2, 3, 3, ... cells, heading north, east, south, west
    in turn (IAMSAR expanding square, right turns); cells outside the grid are dropped
    and the spiral stops once every grid cell has been listed.
    """
    n, m = grid.shape
    ci, cj = _check_origin(grid, origin)
    parts = [np.array([[ci, cj]], dtype=np.int64)]
    covered = 1
    leg = 0
    while covered < n * m:
        length = leg // 2 + 1
        di, dj = _CLOCKWISE[leg % 4]
        steps = np.arange(1, length + 1)
        ii, jj = ci + di * steps, cj + dj * steps
        inside = (ii >= 0) & (ii < n) & (jj >= 0) & (jj < m)
        if inside.any():
            parts.append(np.stack([ii[inside], jj[inside]], axis=1))
            covered += int(inside.sum())
        ci, cj = int(ii[-1]), int(jj[-1])
        leg += 1
    return np.concatenate(parts).astype(np.int64)


def _check_origin(grid: GridSpec, origin) -> tuple[int, int]:
    i, j = int(origin[0]), int(origin[1])
    if not grid.has_cell(i, j):
        raise ValueError(f"origin must be a cell of the {grid.n}x{grid.m} grid, got {origin!r}")
    return i, j


class _PatternSearch:
    """A fixed cell pattern from the last known position (see the module docstring)."""

    name = ""

    def __init__(
        self,
        grid: GridSpec,
        params: SearchParams | None = None,
        *,
        rng: np.random.Generator,
        frame: LocalFrame | None = None,
    ):
        self.grid = grid
        self.params = resolve_params(grid, params)
        self.frame = frame
        self._rng = check_rng(rng)  # unused: the patterns are deterministic
        self._geo = CellGeoreference(grid, frame)
        self._origin = grid.home_cell
        self.elapsed_s = 0.0  #: sum of the dt_s of all steps, seconds
        self.uav_enu_m: np.ndarray | None = None  #: the UAV's (x, y) at the latest step
        self.reports_applied = 0
        self.reports_ignored = 0
        self.visits = 0
        self.laps = 0  #: how many times the pattern was completed and started over
        self._restart()

    def _cells(self, origin: tuple[int, int]) -> np.ndarray:
        raise NotImplementedError

    def _restart(self) -> None:
        self._pattern = self._cells(self._origin)
        self._index = 0

    def report(self, enu_m, *, velocity_enu_mps=None, age_s: float = 0.0) -> bool:
        """A helipad position report at ENU ``enu_m`` (m): restart the pattern at its cell.

        Returns ``False`` (counted in ``reports_ignored``) when outside the grid. The
        report's velocity and age are not used by a fixed pattern.
        """
        cell = self.grid.enu_to_cell(*enu_xy("enu_m", enu_m))
        if cell is None:
            self.reports_ignored += 1
            return False
        self._origin = cell
        self.reports_applied += 1
        self._restart()
        return True

    def visit(self, enu_m) -> bool:
        """The UAV searched at ENU ``enu_m`` (m); a visit of the current cell advances the pattern.

        Returns ``False`` when the point is outside the grid.
        """
        cell = self.grid.enu_to_cell(*enu_xy("enu_m", enu_m))
        if cell is None:
            return False
        self.visits += 1
        if cell == self._current():
            self._index += 1
            if self._index == self._length():
                self._index = 0
                self.laps += 1
        return True

    def _length(self) -> int:
        """How many steps a lap of the pattern has."""
        return len(self._pattern)

    def set_reliable_views(self, reliable: bool) -> None:
        """Whether the views can be trusted: a fixed pattern flies the same either way."""

    def overfly(self, enu_m) -> bool:
        """The UAV passed over a cell in flight: a fixed pattern takes no notice.

        Returns ``False`` when the point is outside the grid.
        """
        return self.grid.enu_to_cell(*enu_xy("enu_m", enu_m)) is not None

    def sighting(self, enu_m) -> bool:
        """An unconfirmed sighting at ENU ``enu_m`` (m): a fixed pattern ignores it (False)."""
        enu_xy("enu_m", enu_m)
        return False

    def rule_out(self, enu_m) -> bool:
        """An object at ENU ``enu_m`` (m) is not the helipad: a fixed pattern ignores it (False)."""
        enu_xy("enu_m", enu_m)
        return False

    def step(self, dt_s: float, *, uav_enu_m) -> None:
        """Record the time step ``dt_s`` (s, > 0) and the UAV's position; the pattern is fixed."""
        dt = check_dt(dt_s)
        self.uav_enu_m = enu_xy("uav_enu_m", uav_enu_m)
        self.elapsed_s += dt

    def next_vantage_point(self) -> VantagePoint:
        """The pattern's current cell (utility NaN: the baselines have none)."""
        return self._geo.vantage_point(self._current(), math.nan)

    def return_point(self) -> np.ndarray | None:
        """Where the return flies to start the search: None, the last known position."""
        return None

    @property
    def maps(self) -> dict[str, np.ndarray]:
        """No criteria maps: an empty dict."""
        return {}

    @property
    def last_known_cell(self) -> tuple[int, int]:
        """The cell the pattern starts from."""
        return self._origin

    @property
    def pattern(self) -> np.ndarray:
        """The current pattern: ``(K, 2)`` int cells ``(i, j)`` in flying order (a copy)."""
        return self._pattern.copy()

    def _current(self) -> tuple[int, int]:
        i, j = self._pattern[self._index]
        return int(i), int(j)


class LawnmowerSearch(_PatternSearch):
    """Boustrophedon coverage of the grid from the last known position (:func:`lawnmower_cells`)."""

    name = "lawnmower"

    def _cells(self, origin):
        return lawnmower_cells(self.grid, origin)


class ExpandingSquareSearch(_PatternSearch):
    """IAMSAR expanding square (:func:`expanding_square_cells`) from the datum.

    ``SearchParams.datum = "last-known"``: the last reported position's cell, as the other
    baselines. ``"predicted"``: the drift-corrected datum, the last report moved on with its
    reported velocity (dead reckoning) to the search's present, and the square's centre moving
    on with it while it is flown; a report without a velocity predicts no motion. The search's
    present is the sum of its steps (:attr:`elapsed_s`); a report's age when it arrives is
    ``age_s``.
    """

    name = "expanding-square"

    def __init__(self, grid, params=None, *, rng, frame=None):
        self._datum_xy: np.ndarray | None = None  #: the last report (x, y), m
        self._datum_v = np.zeros(2)  #: its velocity over ground (x, y), m/s
        self._datum_s = 0.0  #: when it was true, on the search's clock
        super().__init__(grid, params, rng=rng, frame=frame)
        self._offsets = np.zeros((1, 2), np.int64)
        if self.predicting:
            # Spiral offsets from the datum's cell, long enough to cover the grid from any cell.
            big = GridSpec(2 * grid.n + 1, 2 * grid.m + 1, grid.cell_m)
            self._offsets = expanding_square_cells(big, big.home_cell) - np.array(big.home_cell)

    def _cells(self, origin):
        return expanding_square_cells(self.grid, origin)

    @property
    def predicting(self) -> bool:
        """Whether the square follows the predicted datum (``datum = "predicted"``)."""
        return self.params.datum == "predicted"

    def report(self, enu_m, *, velocity_enu_mps=None, age_s: float = 0.0) -> bool:
        """A position report at ENU ``enu_m`` (m), ``age_s`` old, with its velocity over ground
        ``velocity_enu_mps`` ((2,) m/s, or None): the square starts again from it."""
        xy = enu_xy("enu_m", enu_m)
        v = (
            np.zeros(2)
            if velocity_enu_mps is None
            else enu_xy("velocity_enu_mps", velocity_enu_mps)
        )
        age = check_age(age_s)
        if not self.predicting:
            return super().report(xy, velocity_enu_mps=velocity_enu_mps, age_s=age)
        self._datum_xy, self._datum_v, self._datum_s = xy, v, self.elapsed_s - age
        self.reports_applied += 1
        self._index = 0
        return True

    def datum_enu(self) -> np.ndarray:
        """The square's centre now: ENU (x, y) m (the last known cell's centre without a report)."""
        if self._datum_xy is None:
            return np.asarray(self.grid.cell_to_enu(*self._origin), dtype=np.float64)
        if not self.predicting:
            return self._datum_xy.copy()
        return self._datum_xy + self._datum_v * (self.elapsed_s - self._datum_s)

    def return_point(self) -> np.ndarray | None:
        """With ``datum = "predicted"`` and a report, the drift-corrected datum (IAMSAR flies
        there, not to the last position); else None, the last known position."""
        if not self.predicting or self._datum_xy is None:
            return None
        return self.datum_enu()

    def _current(self) -> tuple[int, int]:
        if not self.predicting or self._datum_xy is None:
            return super()._current()
        fi, fj = self.grid.enu_to_cell_float(*self.datum_enu())
        ci, cj = math.floor(float(fi) + 0.5), math.floor(float(fj) + 0.5)
        n, m = self.grid.shape
        for _ in range(len(self._offsets)):
            di, dj = self._offsets[self._index % len(self._offsets)]
            i, j = ci + int(di), cj + int(dj)
            if 0 <= i < n and 0 <= j < m:
                return i, j
            self._index = (self._index + 1) % len(self._offsets)  # off the grid: skip it
        return min(max(ci, 0), n - 1), min(max(cj, 0), m - 1)

    def _length(self) -> int:
        if not self.predicting or self._datum_xy is None:
            return super()._length()
        return len(self._offsets)

    @property
    def last_known_cell(self) -> tuple[int, int]:
        """The datum's cell now (the predicted one with ``datum = "predicted"``)."""
        if not self.predicting or self._datum_xy is None:
            return self._origin
        cell = self.grid.enu_to_cell(*self.datum_enu())
        return self._origin if cell is None else cell


def check_age(age_s) -> float:
    """A report's age as a float >= 0 (s); ``ValueError`` naming it otherwise."""
    if isinstance(age_s, bool) or not isinstance(age_s, int | float | np.integer | np.floating):
        raise ValueError(f"age_s = {age_s!r}: must be a number of seconds")
    if not (math.isfinite(float(age_s)) and age_s >= 0):
        raise ValueError(f"age_s = {age_s!r}: must be a finite number >= 0")
    return float(age_s)


class HoverSearch(_PatternSearch):
    """Always the last known position: what autopilots' precision landing does on target loss."""

    name = "hover"

    def _cells(self, origin):
        return np.array([origin], dtype=np.int64)


#: Each search class by its ``name``, the strategy name that :func:`make_search` takes.
_CLASSES = {
    cls.name: cls for cls in (GlobalSearch, LawnmowerSearch, ExpandingSquareSearch, HoverSearch)
}


def make_search(
    strategy: str,
    grid: GridSpec,
    params: SearchParams | None = None,
    *,
    rng: np.random.Generator,
    frame: LocalFrame | None = None,
) -> GlobalSearch | LawnmowerSearch | ExpandingSquareSearch | HoverSearch:
    """The search strategy named ``strategy``: one of :data:`STRATEGIES`.

    ``"utility"`` is the paper's :class:`~.utility.GlobalSearch`; the others are the
    baselines of this module. All take the same arguments.
    """
    if not isinstance(strategy, str) or strategy not in _CLASSES:
        raise ValueError(
            f"strategy = {strategy!r}: must be one of {', '.join(repr(s) for s in STRATEGIES)}"
        )
    return _CLASSES[strategy](grid, params, rng=rng, frame=frame)
