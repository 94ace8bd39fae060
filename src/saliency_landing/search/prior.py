"""The drift prior of the global search: a :class:`~.drift.DriftModel` in G_p's place (eq. 4).

With ``SearchParams.prior = "drift"`` (or ``"auto"`` once the UAV knows more than a position),
the position reports (position, velocity over ground, age), the ASV's shared route and the
forecast current and wind feed a particle model of where the ASV has gone since. G_p's report
term is, per cell, the probability that the UAV flying there meets the ASV on arrival, per
second of that look (:meth:`DriftPrior.arrival_map`), scaled to [0, 1] by its largest cell. A
look that finds nothing lowers the particles' weights by the probability of detection in each
cell (:func:`footprint_detection`): the camera's footprint at the search altitude, the
detector's hit rate, and a lower rate while the glint covers the view. The lowered weights
move with the particles. All positions are local ENU metres; times are seconds on the
search's clock (the sum of its steps).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..config import SearchParams
from ..geo import GridSpec
from .drift import DriftModel, Fix, Forecast, Route, cell_index

#: Iterations of the meeting point in :meth:`DriftPrior.arrival_map`: a hull at 1 m/s met by a
#: UAV at 5 m/s 200 m away (40 s, 40 m on) is placed within 40 m x (1 / 5)^2 = 1.6 m.
INTERCEPT_ITERATIONS = 2

#: the arrival times' UAV speed when none is set (the mission sets its cruise speed)
CRUISE_MPS = 5.0


@runtime_checkable
class DriftAware(Protocol):
    """A strategy that takes what the UAV knows beyond the position reports."""

    def share(self, *, route: Route | None = None, forecast: Forecast | None = None) -> bool: ...
    def set_footprint(self, east_m: float, north_m: float) -> None: ...


def footprint_extent_m(width_m: float, height_m: float, yaw_rad: float) -> tuple[float, float]:
    """East and north extent (m) of a nadir footprint ``width_m x height_m`` whose image top
    points along ``yaw_rad`` (ENU, counter-clockwise from east): its bounding box."""
    s, c = abs(math.sin(yaw_rad)), abs(math.cos(yaw_rad))
    return float(width_m * s + height_m * c), float(width_m * c + height_m * s)


def _overlap(centres: np.ndarray, cell_m: float, lo: float, hi: float) -> np.ndarray:
    """Fraction (k,) of each cell ``[c - cell_m/2, c + cell_m/2]`` inside ``[lo, hi]``."""
    inside = np.minimum(centres + cell_m / 2, hi) - np.maximum(centres - cell_m / 2, lo)
    return np.clip(inside / cell_m, 0.0, 1.0)


def footprint_detection(
    grid: GridSpec, centre_enu_m, *, extent_m: tuple[float, float], hit_rate: float
) -> np.ndarray:
    """Probability of detection (n, m) float64 of a look from above ``centre_enu_m`` (x, y) m.

    ``hit_rate`` times the fraction of each cell inside the footprint's axis-aligned rectangle
    ``extent_m`` (east, north) metres; 0 outside it. Separable: two overlaps and one product.
    """
    ex, ey = (float(v) for v in extent_m)
    if not (ex > 0 and ey > 0 and math.isfinite(ex) and math.isfinite(ey)):
        raise ValueError(f"extent_m = {extent_m!r}: must be two finite lengths > 0 (m)")
    if not 0.0 <= hit_rate <= 1.0:
        raise ValueError(f"hit_rate = {hit_rate!r}: must be a probability in [0, 1]")
    x, y = float(centre_enu_m[0]), float(centre_enu_m[1])
    c = grid.cell_m
    xs = (np.arange(grid.n) - grid.n // 2) * c
    ys = (np.arange(grid.m) - grid.m // 2) * c
    fx = _overlap(xs, c, x - ex / 2, x + ex / 2)
    fy = _overlap(ys, c, y - ey / 2, y + ey / 2)
    return hit_rate * np.multiply.outer(fx, fy)


def check_plan(route, forecast) -> None:
    """``ValueError`` naming the value unless ``route`` is a Route or None and ``forecast`` a
    Forecast or None."""
    if route is not None and not isinstance(route, Route):
        raise ValueError(f"route = {route!r}: must be a Route or None")
    if forecast is not None and not isinstance(forecast, Forecast):
        raise ValueError(f"forecast = {forecast!r}: must be a Forecast or None")


class DriftPrior:
    """The drift model behind G_p's report term, rebuilt at each report or shared plan.

    Before any report the ASV is at home at time 0 (the UAV takes off from its helipad).
    Modes, the first that the knowledge allows: the shared route; the forecast (current and
    wind, adrift with leeway); dead reckoning from the reported velocity; isotropic up to
    ``prior_max_speed_mps``, each particle stopping within ``prior_max_drift_m``. The
    particles' seeds come from ``rng``.
    """

    def __init__(self, grid: GridSpec, params: SearchParams, *, rng: np.random.Generator):
        self.grid = grid
        self.params = params
        self._rng = rng
        self.route: Route | None = None
        self.forecast: Forecast | None = None
        self.extent_m = (grid.cell_m, grid.cell_m)  #: the footprint (east, north), m
        self.fix = Fix(0.0, (0.0, 0.0))
        self._looks: list[tuple] = []  # since the fix: (t_s, centre, extent_m, hit rate)
        self.model = self._build()
        self.looks = 0  #: looks that found nothing (:meth:`look`)
        self.meeting_sums: np.ndarray | None = None  #: (3, n, m), from :meth:`arrival_map`
        cx, cy = grid.cell_centres()
        self._centres = (cx.ravel(), cy.ravel())

    def report(self, xy: np.ndarray, velocity_mps, t_s: float) -> None:
        """A position report true at ``t_s`` (s): the ASV at ``xy`` (2,) m, moving at
        ``velocity_mps`` ((2,) m/s or None). The model starts again from it, without the
        looks made before."""
        self.fix = Fix(float(t_s), (float(xy[0]), float(xy[1])), velocity_mps=velocity_mps)
        self._looks = []
        self.model = self._build()

    def share(self, route: Route | None, forecast: Forecast | None) -> bool:
        """The ASV's plan and the forecast, when known: unless they are those already known
        (``False``), the model starts again from the fix, with the looks made since it."""
        check_plan(route, forecast)
        if (route, forecast) == (self.route, self.forecast):
            return False
        self.route, self.forecast = route, forecast
        self.model = self._build()
        for t, centre, extent, rate in self._looks:  # the looks since the fix still hold
            pod = footprint_detection(self.grid, centre, extent_m=extent, hit_rate=rate)
            self.model.observe_clear(t, self.grid, pod)
        return True

    def _build(self) -> DriftModel:
        fix = self.fix
        if self.forecast is not None and fix.velocity_mps is not None:
            # the forecast's drift model, not one velocity sample, predicts a drifting hull
            fix = Fix(fix.t_s, fix.position_m, position_sigma_m=fix.position_sigma_m)
        p = self.params
        return DriftModel(
            fix,
            route=self.route,
            forecast=self.forecast,
            max_speed_mps=p.prior_max_speed_mps,
            max_drift_m=p.prior_max_drift_m,
            particles=p.prior_particles,
            seed=int(self._rng.integers(2**32)),
        )

    def arrival_map(self, t_s: float, uav_enu_m, *, speed_mps: float, dwell_s: float) -> np.ndarray:
        """G_p's report term for a UAV at ``uav_enu_m`` (x, y) m at ``t_s``: (n, m) float64.

        Each particle counts in the cell where the UAV, flying straight at ``speed_mps`` from
        ``t_s`` on, would meet it: the fixed point x = position(t_s + |x - uav| / speed),
        found in :data:`INTERCEPT_ITERATIONS` steps from the particle at ``t_s`` (each shrinks
        the error by the ratio of the hull's speed to the UAV's). Per cell, that probability
        of finding the ASV on arrival divided by the seconds the look costs (the flight to the
        cell's centre plus ``dwell_s``): search theory's probability of success per unit
        effort. Scaled to 1 at its largest cell (all 0 when no particle is met in the grid).
        :attr:`meeting_sums` holds, per cell, the met particles' weight and weighted sums of
        their meeting points' x and y ((3, n, m); :meth:`meeting_point`).
        """
        g, model = self.grid, self.model
        t0 = max(float(t_s), self.fix.t_s)
        ux, uy = float(uav_enu_m[0]), float(uav_enu_m[1])
        x = model.positions(t0)
        for _ in range(INTERCEPT_ITERATIONS):
            d = x - (ux, uy)
            x = model.positions_at(t0 + np.sqrt(np.einsum("ij,ij->i", d, d)) / speed_mps)
        k = cell_index(x, g)
        met = k >= 0
        w = model.weights[met]
        prob = np.bincount(k[met], w, minlength=g.n * g.m)
        sx = np.bincount(k[met], w * x[met, 0], minlength=g.n * g.m)
        sy = np.bincount(k[met], w * x[met, 1], minlength=g.n * g.m)
        self.meeting_sums = np.stack([prob, sx, sy]).reshape(3, *g.shape)
        travel = np.hypot(self._centres[0] - ux, self._centres[1] - uy) / speed_mps
        rate = (prob / (travel + dwell_s)).reshape(g.shape)
        top = float(rate.max())
        return rate / top if top > 0 else rate

    def meeting_point(self, cell: tuple[int, int]) -> np.ndarray | None:
        """The weighted mean meeting point (x, y) m of the particles met in ``cell`` and the
        eight round it (the last :meth:`arrival_map`'s), or None where none is met."""
        if self.meeting_sums is None:
            return None
        i, j = cell
        near = self.meeting_sums[:, max(i - 1, 0) : i + 2, max(j - 1, 0) : j + 2].sum(axis=(1, 2))
        if not near[0] > 0.0:
            return None
        return near[1:] / near[0]

    def support(self, t_s: float, xy, radius_m: float) -> float:
        """Share of the particles, unweighted, within ``radius_m`` of ``xy`` (2,) m at ``t_s``:
        where the drift model lets the ASV be, whatever the looks found since."""
        x = self.model.positions(max(float(t_s), self.fix.t_s))
        d = x - (float(xy[0]), float(xy[1]))
        near = np.einsum("ij,ij->i", d, d) <= radius_m * radius_m
        return float(np.count_nonzero(near)) / max(1, len(x))

    def look(self, t_s: float, centre_enu_m, *, glint: bool) -> float:
        """A look from above ``centre_enu_m`` at ``t_s`` found nothing: Bayes' rule on the
        particles (:meth:`DriftModel.observe_clear`). Returns the probability mass removed."""
        p = self.params
        rate = p.detection_hit_rate * (p.glint_detection_factor if glint else 1.0)
        pod = footprint_detection(self.grid, centre_enu_m, extent_m=self.extent_m, hit_rate=rate)
        self.looks += 1
        t = max(float(t_s), self.fix.t_s)
        self._looks.append(
            (t, (float(centre_enu_m[0]), float(centre_enu_m[1])), self.extent_m, rate)
        )
        return self.model.observe_clear(t, self.grid, pod)


class DriftPriorTerm:
    """:class:`~.utility.GlobalSearch`'s drift prior (``prior = "drift"`` or ``"auto"``).

    Its inputs (the shared plan, the footprint, the reports and the looks) and G_p's report
    term from :meth:`DriftPrior.arrival_map`, refreshed lazily when G_p is read. With
    ``"auto"`` the paper's G_p and G_l act until the UAV knows more than a position: a shared
    route or forecast, or a report whose speed is at least ``prior_auto_min_speed_mps``; from
    then on the drift model does, started from the last report and the looks made since.
    The host provides ``grid``, ``params``, ``elapsed_s``, ``reliable_views``, ``_rng``,
    ``_maps``, ``_gp_reports``, ``_uav_cell``, ``_sightings``, ``_decay_log``, ``kernel()``
    and ``_set_weights()``.
    """

    grid: GridSpec
    params: SearchParams
    elapsed_s: float
    reliable_views: bool
    _rng: np.random.Generator
    _maps: Any  #: the host's ``utility.SearchMaps``
    _gp_reports: np.ndarray
    _uav_cell: tuple[float, float]
    _sightings: list[tuple[tuple[int, int], float]]
    _decay_log: float
    kernel: Callable[..., np.ndarray]
    _set_weights: Callable[[], None]
    #: the drift model behind G_p's reports (None: the paper's G_p)
    prior: DriftPrior | None = None

    def _init_prior(self) -> None:
        self.prior = None
        self._prior_s = 0.0  # when the drift map was last put into G_p
        self._prior_stale = False  # a report, share or look since then
        self._extent_m = (self.grid.cell_m, self.grid.cell_m)
        self._auto_fix: tuple | None = None  # "auto", paper's G_p: the last report (xy, v, t)
        self._auto_looks: list[tuple] = []  # and the looks since it (t, xy, glint)
        if self.params.prior == "drift":
            self._start_drift()

    def share(self, *, route: Route | None = None, forecast: Forecast | None = None) -> bool:
        """The ASV's shared route and the forecast current and wind, when the UAV knows them.

        With ``prior = "drift"`` (or ``"auto"`` and either given) they restart the drift model
        from the last report and ``True`` is returned; the paper's G_p has no use for them
        (``False``).
        """
        check_plan(route, forecast)
        if self.prior is None:
            if not self._auto_may_switch() or (route is None and forecast is None):
                return False
            self._start_drift()
        if self.prior.share(route, forecast):
            self._prior_stale = True
        return True

    def set_footprint(self, east_m: float, north_m: float) -> None:
        """The camera's footprint at the search altitude, its east and north extent (m): where a
        look can see the helipad (the drift prior; the paper's G_l marks one cell)."""
        for name, v in (("east_m", east_m), ("north_m", north_m)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r}: must be a finite length > 0 (m)")
        self._extent_m = (float(east_m), float(north_m))
        if self.prior is not None:
            self.prior.extent_m = self._extent_m

    def _report_prior(self, xy: np.ndarray, velocity_mps, t_s: float) -> bool:
        """A report true at ``t_s`` (s) for the drift model; ``False`` when the paper's G_p
        takes it (``"auto"`` without a meaningful speed: kept for a later start)."""
        if self.prior is None:
            speed = math.nan if velocity_mps is None else math.hypot(*velocity_mps[:2])
            if not (self._auto_may_switch() and speed >= self.params.prior_auto_min_speed_mps):
                self._auto_fix, self._auto_looks = (xy, velocity_mps, t_s), []
                return False
            self._start_drift()
        self.prior.report(xy, velocity_mps, t_s)
        self._prior_stale = True
        return True

    def _auto_may_switch(self) -> bool:
        """``"auto"`` may start the drift model (with ``pulse = "euler"`` it stays the paper's:
        the drift prior rebuilds G_p from kept sightings, which needs impulses)."""
        return self.params.prior == "auto" and self.params.pulse == "impulse"

    def _start_drift(self) -> None:
        """The drift model from here on: from the kept report and looks, G_l out of eq. (1)."""
        self.prior = DriftPrior(self.grid, self.params, rng=self._rng)
        self.prior.extent_m = self._extent_m
        if self._auto_fix is not None:
            self.prior.report(*self._auto_fix)
        for t_s, xy, glint in self._auto_looks:
            self.prior.look(t_s, xy, glint=glint)
        self._auto_fix, self._auto_looks = None, []
        self._set_weights()
        self._prior_stale = True
        self._maps.touch()

    def _rebuilt_gp(self) -> np.ndarray:
        """G_p (n, m) from the reports' part and the kept sightings, each decayed as it is."""
        rebuilt = self._gp_reports.copy()
        sigma = self.params.sighting_sigma
        for other, made in self._sightings:
            decayed = math.exp(self._decay_log - made)
            np.maximum(rebuilt, decayed * self.kernel(other, sigma), out=rebuilt)
        return rebuilt

    def _refresh_prior(self) -> None:
        """The arrival map now as G_p's reports' part, with the sightings over it."""
        g, p = self.grid, self.params
        ci, cj = self._uav_cell
        uav = ((ci - g.n // 2) * g.cell_m, (cj - g.m // 2) * g.cell_m)
        self._gp_reports[...] = self.prior.arrival_map(
            self.elapsed_s,
            uav,
            speed_mps=CRUISE_MPS if p.prior_speed_mps is None else p.prior_speed_mps,
            dwell_s=p.prior_dwell_s,
        )
        self._maps.gp[...] = self._rebuilt_gp()
        self._prior_s = self.elapsed_s
        self._prior_stale = False
        self._maps.touch()

    def _fresh_prior(self) -> None:
        """Before G_p is read: the drift map again after an input or once it is
        ``prior_refresh_s`` old."""
        if self.prior is None:
            return
        if self._prior_stale or self.elapsed_s - self._prior_s >= self.params.prior_refresh_s:
            self._refresh_prior()

    def return_point(self) -> np.ndarray | None:
        """Where the return flies to start the search: once the drift model acts, where the
        UAV meets the particles round the cell with the best chance of a find per second (the
        peak of G_p's report term; :meth:`DriftPrior.meeting_point`); else None, the last
        known position (the paper's return)."""
        if self.prior is None:
            return None
        self._fresh_prior()
        term = self._gp_reports
        if not float(term.max()) > 0.0:
            return None
        i, j = (int(v) for v in np.unravel_index(int(np.argmax(term)), term.shape))
        meet = self.prior.meeting_point((i, j))  # where they are met, not the cell's centre
        if meet is not None:
            return meet
        return np.asarray(self.grid.cell_to_enu(i, j), dtype=np.float64)

    def _sighting_supported(self, xy: np.ndarray) -> bool:
        """Whether a sighting at ``xy`` (2,) m may count: always without the drift model;
        with it, where at least ``prior_sighting_support`` of its particles can be within two
        cells (a whitecap far from anywhere the ASV can have drifted is not the ASV)."""
        least = self.params.prior_sighting_support
        if self.prior is None or least <= 0:
            return True
        return self.prior.support(self.elapsed_s, xy, 2.0 * self.grid.cell_m) >= least

    def _look(self, xy: np.ndarray) -> None:
        """A look from above ``xy`` (2,) m found nothing (glint: the views are not reliable)."""
        glint = not self.reliable_views
        if self.prior is not None:
            self.prior.look(self.elapsed_s, xy, glint=glint)
            self._prior_stale = True
        elif self.params.prior == "auto":
            self._auto_looks.append((self.elapsed_s, xy, glint))
