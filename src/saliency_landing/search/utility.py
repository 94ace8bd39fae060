"""The paper's global search (Sec. IV): a utility grid fused from four criteria.

Four maps over the ``n x m`` grid (arrays of shape ``(n, m)`` indexed ``[i, j]``, i east,
j north, values in [0, 1]) are fused into the utility Psi (eq. 1), whose argmax (eq. 2)
is the next vantage point:

* ``G_v`` (eq. 3): a Gaussian of width sigma_v cells around the UAV's position;
* ``G_p`` (eq. 4): memory of the helipad's reported positions, decaying with tau; also
  raised, with a narrower kernel of ``sighting_sigma`` cells, where the UAV's camera saw
  a helipad-like object it could not yet confirm (:meth:`GlobalSearch.sighting`);
* ``G_l`` (eq. 5): 1 for unvisited cells; a visit drops the cell, which then recovers
  towards 1 with tau (forgetting; phi's sign inverted, see docs/paper-mapping.md);
* ``G_a`` (eq. 6): uniform noise drawn afresh at every step from the seeded Generator.

How the instants kappa = 1 (a position report) and phi = 1 (a visit) act is
``SearchParams.pulse``:

* ``"impulse"`` (default): a report at cell d sets ``G_p <- max(G_p, K_d)`` with
  ``K_d = exp(-|(i, j) - d|^2 / 2 sigma_v^2)``, a visit sets the cell's ``G_l <- 0``;
  both take effect at once.
* ``"euler"``: the literal reading; kappa (phi) equals 1 during the next Euler step
  only, so a report adds ``dt/tau (K_d - G_p)`` and a visit removes ``dt/tau G_l``.

Between instants both maps follow the Euler steps of eq. (4)-(5):
``G_p <- G_p - dt/tau G_p`` and ``G_l <- G_l + dt/tau_l (1 - G_l)``, with tau_l =
``SearchParams.visit_tau_s`` (default 1 h; 0: tau; docs/decisions/0004-visit-tau-s.md), except
that with ``report_memory = "hold"`` (default; docs/decisions/0003-report-memory.md) G_p does
not decay below what the position reports put there.

Every strategy (this one and the baselines of :mod:`.patterns`) has the same small
interface, :class:`SearchStrategy`; :func:`.rollout.rollout` flies any of them
kinematically, without a world, for tests, benchmarks and figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..config import SearchParams
from ..geo import GridSpec, LocalFrame
from .prior import DriftPriorTerm

#: Names of the maps, in the order of the paper's Fig. 8 columns.
MAP_NAMES = ("G_v", "G_a", "G_p", "G_l", "Psi")


@dataclass(frozen=True, eq=False)
class VantagePoint:
    """A cell to fly to and search from at the search altitude.

    ``enu_m`` is the cell centre (2,) in local ENU metres; ``lat_deg``/``lon_deg`` its
    WGS84 position (NaN when the strategy has no :class:`LocalFrame`); ``utility`` is
    Psi at the cell (eq. 1), NaN for the baselines, which have no utility.
    """

    cell: tuple[int, int]
    enu_m: np.ndarray
    lat_deg: float
    lon_deg: float
    utility: float


@runtime_checkable
class SearchStrategy(Protocol):
    """What the mission controller needs from a search strategy."""

    name: str

    def report(self, enu_m, *, velocity_enu_mps=None, age_s: float = 0.0) -> bool: ...
    def visit(self, enu_m) -> bool: ...
    def sighting(self, enu_m) -> bool: ...
    def rule_out(self, enu_m) -> bool: ...
    def set_reliable_views(self, reliable: bool) -> None: ...
    def overfly(self, enu_m) -> bool: ...
    def step(self, dt_s: float, *, uav_enu_m) -> None: ...
    def next_vantage_point(self) -> VantagePoint: ...
    def return_point(self) -> np.ndarray | None: ...

    @property
    def maps(self) -> dict[str, np.ndarray]: ...
    @property
    def last_known_cell(self) -> tuple[int, int]: ...


# --------------------------------------------------------------------------- shared helpers


def enu_xy(name: str, value) -> np.ndarray:
    """A finite ENU position as a float (2,) array from ``value``'s (x, y[, z]) metres."""
    try:
        arr = np.asarray(value, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be an ENU position (x, y) in metres, got {value!r}"
        ) from None
    if arr.shape not in ((2,), (3,)):
        raise ValueError(f"{name} must have 2 or 3 components (x, y[, z]), got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr[:2].copy()


def check_dt(dt_s: float, tau_s: float | None = None) -> float:
    """``dt_s`` as a float; ``ValueError`` unless finite, > 0 and (if given) < ``tau_s``."""
    if isinstance(dt_s, bool) or not isinstance(dt_s, int | float | np.integer | np.floating):
        raise ValueError(f"dt_s = {dt_s!r}: must be a number of seconds")
    dt = float(dt_s)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt_s = {dt_s!r}: must be a finite number > 0")
    if tau_s is not None and dt >= tau_s:
        raise ValueError(f"dt_s = {dt_s!r}: must be < tau_s = {tau_s} for stable Euler steps")
    return dt


def check_rng(rng) -> np.random.Generator:
    """``rng`` itself, or ``ValueError`` unless it is a ``numpy.random.Generator``."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
    return rng


def resolve_params(grid: GridSpec, params: SearchParams | None) -> SearchParams:
    """``params``, checked against ``grid``; ``None`` gives the paper's defaults on that grid."""
    if not isinstance(grid, GridSpec):
        raise ValueError(f"grid must be a GridSpec, got {grid!r}")
    if params is None:
        return SearchParams(grid_n=grid.n, grid_m=grid.m, cell_m=grid.cell_m)
    if not isinstance(params, SearchParams):
        raise ValueError(f"params must be a SearchParams, got {params!r}")
    if (params.grid_n, params.grid_m) != grid.shape:
        raise ValueError(
            f"grid shape {grid.shape} does not match params grid_n x grid_m = "
            f"{params.grid_n} x {params.grid_m}"
        )
    if params.cell_m != 0 and not math.isclose(params.cell_m, grid.cell_m):
        raise ValueError(
            f"grid cell_m = {grid.cell_m} does not match params cell_m = {params.cell_m}"
        )
    return params


class CellGeoreference:
    """ENU centres and (with a frame) WGS84 positions of every cell, computed once."""

    def __init__(self, grid: GridSpec, frame: LocalFrame | None):
        if frame is not None and not isinstance(frame, LocalFrame):
            raise ValueError(f"frame must be a LocalFrame or None, got {frame!r}")
        self.grid = grid
        self.frame = frame
        self._x, self._y = grid.cell_centres()
        if frame is None:
            self._lat = self._lon = None
        else:
            lat, lon = frame.enu_to_latlon(self._x, self._y)
            self._lat, self._lon = np.asarray(lat), np.asarray(lon)

    def vantage_point(self, cell: tuple[int, int], utility: float) -> VantagePoint:
        """The :class:`VantagePoint` of grid ``cell`` (lat/lon NaN without a frame)."""
        i, j = int(cell[0]), int(cell[1])
        if self._lat is None:
            lat = lon = math.nan
        else:
            lat, lon = float(self._lat[i, j]), float(self._lon[i, j])
        return VantagePoint(
            cell=(i, j),
            enu_m=np.array([self._x[i, j], self._y[i, j]]),
            lat_deg=lat,
            lon_deg=lon,
            utility=float(utility),
        )


# --------------------------------------------------------------------------- the maps of eq. (1)


def fusion_weights(
    params: SearchParams, reliable_views: bool, *, drift: bool | None = None
) -> tuple[np.ndarray, float]:
    """The weights of eq. (1) and the G_v kernel's ``1 / (2 sigma^2)`` (sigma in cells).

    Returns ``([w_v, w_p, w_l, w_a] / |K|, 1 / (2 sigma^2))`` with ``|K| = 4``: the
    configured weights and ``proximity_sigma`` (0: sigma_v), or, with reliable views,
    ``w_a = min(calm_w_a, w_a)`` (the rest to w_l, so the weights still sum to 1) and
    ``calm_proximity_sigma`` (see docs/decisions/0006-calm-w-a.md). With the drift prior
    acting (``drift``; None: ``prior = "drift"``) w_l is 0: the looks' negative information in
    G_p does G_l's work (docs/decisions/0047-prior.md).
    """
    p = params
    w_a, sigma = p.w_a, p.proximity_sigma
    if reliable_views:
        w_a, sigma = min(p.calm_w_a, p.w_a), p.calm_proximity_sigma or p.proximity_sigma
    w_l = p.w_l + (p.w_a - w_a)
    if drift is None:
        drift = p.prior == "drift"
    weights = np.array([p.w_v, p.w_p, 0.0 if drift else w_l, w_a]) / 4.0
    return weights, 1.0 / (2.0 * (sigma or p.sigma_v) ** 2)


class SearchMaps:
    """The criteria maps G_v, G_p, G_l, G_a over an ``(n, m)`` grid and their fusion Psi (eq. 1).

    The maps are ``(n, m)`` float64 views ``gv``, ``gp``, ``gl``, ``ga`` into one
    ``(4, n * m)`` stack, so Psi is one matrix-vector product with ``weights`` (4,);
    :meth:`utility` recomputes it only after :meth:`touch`.
    """

    def __init__(self, shape: tuple[int, int]):
        n, m = shape
        self.shape = (n, m)
        self._i = np.arange(n, dtype=np.float64)
        self._j = np.arange(m, dtype=np.float64)
        self._stack = np.empty((4, n * m))
        self._bind_views()
        self.weights = np.full(4, 0.25)  #: (4,) of G_v, G_p, G_l, G_a, divided by |K|
        self._psi = np.empty(n * m)
        self._psi_fresh = False

    def _bind_views(self) -> None:
        n, m = self.shape
        self.gv, self.gp, self.gl, self.ga = (self._stack[k].reshape(n, m) for k in range(4))

    def __getstate__(self) -> dict:
        # The four maps are views into _stack; copies and pickles must keep them so.
        return {k: v for k, v in self.__dict__.items() if k not in ("gv", "gp", "gl", "ga")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()

    def touch(self) -> None:
        """Mark Psi stale: a map or a weight changed."""
        self._psi_fresh = False

    def gaussian(self, ci: float, cj: float, inv_2s2: float, out=None) -> np.ndarray:
        """``exp(-((i - ci)^2 + (j - cj)^2) inv_2s2)`` over the grid, ``(n, m)`` (eq. 3-4)."""
        # Separable: two 1-D exponentials and one outer product.
        return np.multiply.outer(
            np.exp(-((self._i - ci) ** 2) * inv_2s2),
            np.exp(-((self._j - cj) ** 2) * inv_2s2),
            out=out,
        )

    def utility(self) -> np.ndarray:
        """Psi (eq. 1), flat ``(n * m,)`` in C order; the array is reused, copy to keep it."""
        if not self._psi_fresh:
            np.matmul(self.weights, self._stack, out=self._psi)
            self._psi_fresh = True
        return self._psi

    def as_dict(self) -> dict[str, np.ndarray]:
        """Copies of ``G_v``, ``G_a``, ``G_p``, ``G_l`` and ``Psi``, each ``(n, m)`` float64."""
        maps = (self.gv, self.ga, self.gp, self.gl, self.utility().reshape(self.shape))
        return {name: a.copy() for name, a in zip(MAP_NAMES, maps, strict=True)}


# --------------------------------------------------------------------------- the paper's search


class GlobalSearch(DriftPriorTerm):
    """The paper's utility-grid search (Sec. IV, eq. 1-6).

    ``grid`` fixes the cells; ``params`` the weights omega, sigma_v (cells), tau_s and the
    pulse model (``None``: the paper's defaults on ``grid``; its ``grid_n``/``grid_m`` must
    match ``grid``). ``rng`` draws G_a; ``frame`` geo-references the vantage points.

    Before the first :meth:`step`, G_v is centred on home (the UAV takes off from the
    helipad) and G_a is drawn once, so :meth:`next_vantage_point` is defined at once.
    Call :meth:`step` every control tick (10 Hz) and :meth:`next_vantage_point` when a
    local search has failed; the utility is computed only when asked for.
    """

    name = "utility"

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
        self._rng = check_rng(rng)
        self._geo = CellGeoreference(grid, frame)
        n, m = grid.shape
        self._inv_2s2 = 1.0 / (2.0 * self.params.sigma_v**2)
        self._maps = SearchMaps((n, m))
        self.reliable_views = False  #: the mission's word (:meth:`set_reliable_views`)
        self._set_weights()
        self._maps.gp.fill(0.0)
        #: the position reports' part of G_p (what :meth:`rule_out` leaves)
        self._gp_reports = np.zeros((n, m))
        self._maps.gl.fill(1.0)
        self._uav_cell = tuple(float(c) for c in grid.home_cell)
        self._proximity(*self._uav_cell)
        self._rng.random(out=self._maps.ga)
        self._pending_kernel: np.ndarray | None = None  # euler mode: kappa = 1 next step
        self._pending_visits: set[tuple[int, int]] = set()  # euler mode: phi = 1 next step
        self._last_known_cell = grid.home_cell
        self._next_cell: tuple[int, int] | None = None  # rule_out, sighting
        #: the sightings in G_p (rule_out): (cell, _decay_log when made; decayed by the difference)
        self._sightings: list[tuple[tuple[int, int], float]] = []
        self._decay_log = 0.0  # sum of log(1 - dt/tau) over the steps
        self.elapsed_s = 0.0  #: sum of the dt_s of all steps, seconds
        self.reports_applied = 0  #: position reports inside the grid
        self.reports_ignored = 0  #: position reports outside the grid
        self.sightings_applied = 0  #: sightings inside the grid (sighting_sigma > 0)
        self.sightings_unsupported = 0  #: sightings with no drift particle near
        self.visits = 0  #: visits inside the grid
        self.overflights = 0  #: cells flown over inside the grid (:meth:`overfly`)
        self._init_prior()  # prior = "drift" | "auto" (DriftPriorTerm)

    # ----------------------------------------------------------------- inputs

    def report(self, enu_m, *, velocity_enu_mps=None, age_s: float = 0.0) -> bool:
        """A helipad position report at ENU ``enu_m`` (m) arrived: kappa = 1 at its cell (eq. 4).

        ``velocity_enu_mps`` and ``age_s`` (the report's velocity and age) are not used by
        eq. (4); with the drift prior (``prior = "drift"``, or ``"auto"`` once it acts) the
        report, true ``age_s`` seconds ago, restarts the drift model whose map is G_p's report
        term (:mod:`.prior`).

        Returns ``False`` (and counts it in ``reports_ignored``) when the position is
        outside the grid, which leaves the maps unchanged; ``True`` otherwise. With
        ``pulse = "euler"`` the report acts during the next :meth:`step`.
        """
        xy = enu_xy("enu_m", enu_m)
        cell = self.grid.enu_to_cell(*xy)
        if cell is None:
            self.reports_ignored += 1
            return False
        drift = self.params.prior != "paper"
        if not (drift and self._report_prior(xy, velocity_enu_mps, self.elapsed_s - _age(age_s))):
            kernel = self.kernel(cell)
            self._kappa(kernel)
            np.maximum(self._gp_reports, kernel, out=self._gp_reports)
        self._last_known_cell = cell
        self.reports_applied += 1
        return True

    def sighting(self, enu_m) -> bool:
        """An unconfirmed helipad-like object seen at ENU ``enu_m`` (m): kappa = 1 there (eq. 4).

        Unlike a position report it does not move the last known cell, and its kernel is
        ``sighting_sigma`` cells wide (a sighting says "here", not "around here"). With
        ``search_sighted_cell`` its cell, unless searched lately (G_l < 0.5), is the next
        vantage point until it is visited or flown over (see
        docs/decisions/0008-sighting-sigma.md and *-search-sighted-cell.md). ``False`` when
        sightings are off, outside the grid, or where no drift particle can be (0052).
        """
        cell = self._sighting_cell(enu_m)
        if cell is None:
            return False
        if not self._sighting_supported(enu_xy("enu_m", enu_m)):
            self.sightings_unsupported += 1
            return False
        self._kappa(self.kernel(cell, self.params.sighting_sigma))
        if self.params.pulse == "impulse":
            self._sightings.append((cell, self._decay_log))
        self.sightings_applied += 1
        if self.params.search_sighted_cell and self._maps.gl[cell] >= 0.5:
            self._next_cell = cell
        return True

    def rule_out(self, enu_m) -> bool:
        """An object inspected at ENU ``enu_m`` (m) is not the helipad: undo its sightings in G_p.

        With ``rule_out = "remove"`` the sightings at its cell are forgotten and G_p is
        what the reports and the other sightings put there, decayed as they are; with
        ``"scale"`` G_p is multiplied by ``1 - K``, K the sighting kernel at the cell
        (which leaves a ring of K (1 - K) round it). Either way G_p stays at least what the
        position reports put there: a decoy says nothing about where the helipad drifted.
        With ``pulse = "euler"`` ruling out scales. ``search_ruled_out_cell``: as for
        :meth:`sighting`, the inspection looked at the object, not round it (see
        docs/decisions/0008-sighting-sigma.md and *-search-ruled-out-cell.md). ``False`` when
        sightings are off or the position is outside the grid.
        """
        cell = self._sighting_cell(enu_m)
        if cell is None:
            return False
        gp = self._maps.gp
        floor = np.minimum(gp, self._gp_reports)
        sigma = self.params.sighting_sigma
        if self.params.rule_out == "remove" and self.params.pulse == "impulse":
            self._sightings = [s for s in self._sightings if s[0] != cell]
            np.minimum(gp, self._rebuilt_gp(), out=gp)
        else:
            gp *= 1.0 - self.kernel(cell, sigma)
        np.maximum(gp, floor, out=gp)
        self._maps.touch()
        if self._next_cell == cell:  # sighted (search_sighted_cell): the sighting is undone
            self._next_cell = None
        if self.params.search_ruled_out_cell and self._maps.gl[cell] >= 0.5:
            self._next_cell = cell
        return True

    def visit(self, enu_m) -> bool:
        """The UAV searched the vantage point at ENU ``enu_m`` (m): phi = 1 there (eq. 5).

        Returns ``False`` when the point is outside the grid (nothing to mark). With
        ``pulse = "euler"`` the visit acts during the next :meth:`step`. With the drift prior
        the look found nothing: the drift model's weights drop (:mod:`.prior`).
        """
        if not self._phi(enu_m):
            return False
        self.visits += 1
        self._look(enu_xy("enu_m", enu_m))
        return True

    def overfly(self, enu_m) -> bool:
        """The UAV flew over the cell at ENU ``enu_m`` (m), looking: phi = 1 there (eq. 5).

        Eq. (5)'s phi = 1 "in the instant the UAV reaches cell (i, j)": a cell flown over
        with the camera on was searched as well as one hovered over, so it drops the same
        way as after :meth:`visit` (counted in ``overflights``, not ``visits``). Returns
        ``False`` when the point is outside the grid.
        """
        if not self._phi(enu_m):
            return False
        self.overflights += 1
        self._look(enu_xy("enu_m", enu_m))
        return True

    def set_reliable_views(self, reliable: bool) -> None:
        """Whether the camera's views can be trusted to show the helipad when it is in them.

        The mission says so when the sun's glint is clear of the nadir (and by default also
        where it sweeps cells in the glint). Reliable views
        switch eq. (1) to the calm weights of :func:`fusion_weights` and G_v to
        ``calm_proximity_sigma`` cells; takes effect at the next argmax.
        """
        reliable = bool(reliable)
        if reliable != self.reliable_views:
            self.reliable_views = reliable
            self._set_weights()
            self._proximity(*self._uav_cell)
            self._maps.touch()

    def step(self, dt_s: float, *, uav_enu_m) -> None:
        """Advance eq. (4)-(5) by one Euler step of ``dt_s`` seconds (``0 < dt_s < tau_s``).

        ``uav_enu_m`` (2,) or (3,) ENU metres is the UAV's position p(t) for G_v (eq. 3),
        taken in continuous grid coordinates (it may lie outside the grid); G_a (eq. 6)
        is drawn afresh.
        """
        p = self.params
        dt = check_dt(dt_s, min(p.tau_s, p.visit_tau_s or p.tau_s))
        xy = enu_xy("uav_enu_m", uav_enu_m)
        r = dt / p.tau_s
        gp, gl = self._maps.gp, self._maps.gl
        hold = p.report_memory == "hold"  # (only with impulses: SearchParams)
        if not hold:
            self._gp_reports *= 1.0 - r
        self._decay_log += math.log1p(-r)
        if self._pending_kernel is not None:
            gp += r * (self._pending_kernel - gp)  # kappa = 1 during this step
            self._pending_kernel = None
        else:
            gp *= 1.0 - r
        if hold:  # the sightings decay, the reports' part stays
            np.maximum(gp, self._gp_reports, out=gp)
        rl = dt / (p.visit_tau_s or p.tau_s)
        gl *= 1.0 - rl
        gl += rl
        for cell in self._pending_visits:  # phi = 1 during this step
            gl[cell] -= rl
        self._pending_visits.clear()
        g = self.grid  # GridSpec.enu_to_cell_float, inline: xy is already checked
        self._uav_cell = (float(xy[0] / g.cell_m + g.n // 2), float(xy[1] / g.cell_m + g.m // 2))
        self._proximity(*self._uav_cell)
        self._rng.random(out=self._maps.ga)
        self.elapsed_s += dt
        self._maps.touch()

    # ----------------------------------------------------------------- outputs

    def next_vantage_point(self) -> VantagePoint:
        """The argmax of Psi (eq. 1-2) as a :class:`VantagePoint` (ties: the first in C order),
        or a ruled-out or sighted object's cell not yet searched (:meth:`rule_out`)."""
        self._fresh_prior()
        psi = self._maps.utility()
        if self._next_cell is not None:
            i, j = self._next_cell
            return self._geo.vantage_point(self._next_cell, psi[i * self.grid.m + j])
        k = int(np.argmax(psi))
        return self._geo.vantage_point(divmod(k, self.grid.m), psi[k])

    @property
    def maps(self) -> dict[str, np.ndarray]:
        """Copies of ``G_v``, ``G_a``, ``G_p``, ``G_l`` and ``Psi``, each ``(n, m)`` float64."""
        self._fresh_prior()
        return self._maps.as_dict()

    @property
    def weights(self) -> np.ndarray:
        """A copy of eq. (1)'s weights, ``[w_v, w_p, w_l, w_a] / 4`` (:func:`fusion_weights`)."""
        return self._maps.weights.copy()

    @property
    def last_known_cell(self) -> tuple[int, int]:
        """The cell of the latest report inside the grid; home's cell before any."""
        return self._last_known_cell

    @property
    def uav_cell(self) -> tuple[float, float]:
        """The UAV's position p(t) of the latest step, in continuous cell coordinates."""
        return self._uav_cell

    def kernel(self, cell: tuple[float, float], sigma: float | None = None) -> np.ndarray:
        """``exp(-|(i, j) - cell|^2 / 2 sigma^2)`` over the grid, ``(n, m)`` float64 (eq. 3-4);
        ``sigma`` in cells, sigma_v when None."""
        inv = self._inv_2s2 if sigma is None else 1.0 / (2.0 * float(sigma) ** 2)
        return self._maps.gaussian(float(cell[0]), float(cell[1]), inv)

    # ----------------------------------------------------------------- internals

    def _sighting_cell(self, enu_m) -> tuple[int, int] | None:
        """The cell of a sighting or a ruling out at ``enu_m``; None when they are off
        (``sighting_sigma = 0``) or it lies outside the grid."""
        xy = enu_xy("enu_m", enu_m)
        if self.params.sighting_sigma <= 0:
            return None
        return self.grid.enu_to_cell(*xy)

    def _kappa(self, kernel: np.ndarray) -> None:
        """kappa = 1 with this kernel: at once (impulse) or during the next step (euler)."""
        if self.params.pulse == "impulse":
            np.maximum(self._maps.gp, kernel, out=self._maps.gp)
        elif self._pending_kernel is None:
            self._pending_kernel = kernel
        else:
            np.maximum(self._pending_kernel, kernel, out=self._pending_kernel)
        self._maps.touch()

    def _phi(self, enu_m) -> bool:
        """phi = 1 at the cell of ``enu_m``, at once or during the next step; False outside."""
        cell = self.grid.enu_to_cell(*enu_xy("enu_m", enu_m))
        if cell is None:
            return False
        if cell == self._next_cell:
            self._next_cell = None
        if self.params.pulse == "impulse":
            self._maps.gl[cell] = 0.0
        else:
            self._pending_visits.add(cell)
        self._maps.touch()
        return True

    def _set_weights(self) -> None:
        drift = self.prior is not None
        self._maps.weights, self._inv_2s2_v = fusion_weights(
            self.params, self.reliable_views, drift=drift
        )

    def _proximity(self, ci: float, cj: float) -> None:
        self._maps.gaussian(ci, cj, self._inv_2s2_v, out=self._maps.gv)


def _age(age_s) -> float:
    """A report's age as a float >= 0 (s); ``ValueError`` naming it otherwise."""
    ok = isinstance(age_s, int | float | np.integer | np.floating) and not isinstance(age_s, bool)
    if not (ok and math.isfinite(float(age_s)) and age_s >= 0):
        raise ValueError(f"age_s = {age_s!r}: must be a finite number >= 0 (s)")
    return float(age_s)
