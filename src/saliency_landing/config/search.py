"""Parameters of the global search (Sec. IV, eq. 1-6)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .declare import check, param, validate

#: The global search strategies: the paper's utility grid and the baselines of
#: ``search.patterns`` (``search.make_search`` builds each by this name).
StrategyName = Literal["utility", "lawnmower", "expanding-square", "hover"]

#: The paper's cell side, metres: (n, m) = (30, 30) cells of 900 m^2 (Sec. VII).
PAPER_CELL_M = 30.0
#: Most cells along each grid axis (the paper's grid has 30); its maps stay a few MB.
MAX_GRID_CELLS = 500
#: Largest cell side, metres.
MAX_CELL_M = 1000.0


@dataclass(frozen=True)
class SearchParams:
    """The global search (Sec. IV, eq. 1-6).

    The paper gives tau = 0.2 without a unit; read as 0.2 h (720 s), the memories of
    eq. (4)-(5) last for the length of a search, and the instants of eq. (4)-(5) act
    as impulses (``pulse = "impulse"``): a report sets G_p to at least the report's
    kernel, a visit sets the cell's G_l to 0. ``tau_s = 0.2, pulse = "euler",
    report_memory = "decay"`` is the literal reading.

    Beyond the paper (each declares the value that gives the paper's search, which
    :meth:`Params.paper` sets): the calm weights while views are reliable
    (``calm_w_a``, ``calm_proximity_sigma``), sightings and rejections fed back into
    G_p (``sighting_sigma``), a rejected or sighted object's cell searched next
    (``search_ruled_out_cell``, ``search_sighted_cell``), the reports held in G_p
    (``report_memory``) and G_l's own time constant (``visit_tau_s``).
    """

    grid_n: int = param(30, ge=1, le=MAX_GRID_CELLS, paper=30, eq="Sec. IV", doc="cells east-west")
    grid_m: int = param(
        30, ge=1, le=MAX_GRID_CELLS, paper=30, eq="Sec. IV", doc="cells north-south"
    )
    cell_m: float = param(
        0.0,
        ge=0,
        le=MAX_CELL_M,
        unit="m",
        paper=PAPER_CELL_M,
        as_paper=0.0,
        paper_note="the paper's 900 m^2 cells are 'about the footprint'; 0 derives the side "
        "from the camera's footprint at a_h (25 m for the paper's camera at 30 m)",
        eq="Sec. IV",
        doc="cell side; 0 derives it from the camera footprint at a_h",
        see="docs/decisions/0012-cell-m.md",
    )
    sigma_v: float = param(
        6.0,
        gt=0,
        unit="cells",
        paper=6.0,
        eq="eq. 3-4",
        doc="width of the proximity and report kernels",
    )
    proximity_sigma: float = param(
        0.0, ge=0, unit="cells", doc="width of the proximity kernel G_v alone (0: sigma_v)"
    )
    calm_w_a: float = param(
        0.0001,
        ge=0,
        le=1,
        as_paper=0.03,
        eq="eq. 1",
        doc="while the mission reports its views reliable, G_a weighs min(calm_w_a, w_a) and "
        "the rest of w_a goes to w_l: an orderly spiral of 1-cell hops",
        see="docs/decisions/0006-calm-w-a.md",
    )
    calm_proximity_sigma: float = param(
        1.5,
        ge=0,
        unit="cells",
        as_paper=0.0,
        eq="eq. 3",
        doc="while views are reliable, G_v's width (0: proximity_sigma)",
        see="docs/decisions/0007-calm-proximity-sigma.md",
    )
    tau_s: float = param(
        720.0,
        gt=0,
        unit="s",
        paper=0.2,
        as_paper=720.0,
        paper_note="the paper's tau = 0.2 has no unit; read as 0.2 h (0.2 s forgets a visit "
        "within a second)",
        eq="eq. 4-5",
        doc="time constant of eq. (4)-(5)",
        see="docs/decisions/0002-tau-s.md",
    )
    visit_tau_s: float = param(
        3600.0,
        ge=0,
        unit="s",
        as_paper=0.0,
        eq="eq. 5",
        doc="time constant of G_l alone (0: tau_s)",
        see="docs/decisions/0004-visit-tau-s.md",
    )
    pulse: Literal["impulse", "euler"] = param(
        "impulse", eq="eq. 4-5", doc="how the instants kappa = 1 and phi = 1 act"
    )
    report_memory: Literal["hold", "decay"] = param(
        "hold",
        as_paper="decay",
        eq="eq. 4",
        doc='the position reports\' part of G_p: "hold" it as reported, or let it "decay" '
        "with tau (the sightings decay either way)",
        see="docs/decisions/0003-report-memory.md",
    )
    sighting_sigma: float = param(
        1.0,
        ge=0,
        unit="cells",
        as_paper=0.0,
        eq="eq. 4",
        doc="width of an unconfirmed sighting's kappa = 1 in G_p and of a rejection's ruling "
        "out (0: ignore both)",
        see="docs/decisions/0008-sighting-sigma.md",
    )
    search_ruled_out_cell: bool = param(
        True,
        as_paper=False,
        doc="a ruled-out object's cell, unless searched lately (G_l < 0.5), is the next "
        "vantage point; False: the argmax of Psi",
        see="docs/decisions/0011-search-ruled-out-cell.md",
    )
    search_sighted_cell: bool = param(
        True,
        as_paper=False,
        doc="a sighting's cell, unless searched lately (G_l < 0.5), is the next vantage point; "
        "False: G_p alone, as under eq. (4)",
        see="docs/decisions/0005-search-sighted-cell.md",
    )
    rule_out: Literal["remove", "scale"] = param(
        "remove",
        doc='what a rejection does to G_p: "remove" the sightings at its cell, or "scale" G_p '
        "by 1 - K (never below the reports)",
        see="docs/decisions/0010-rule-out.md",
    )
    strategy: StrategyName = param(
        "utility", doc="which search flies: the paper's utility grid or a baseline"
    )
    datum: Literal["last-known", "predicted"] = param(
        "last-known",
        doc='where the expanding square is centred: the "last-known" position, or the '
        '"predicted" one (the last report moved with its velocity to the present, the centre '
        "moving on with it, as IAMSAR prescribes)",
        see="docs/decisions/0046-datum.md",
    )
    prior: Literal["paper", "drift", "auto"] = param(
        "auto",
        as_paper="paper",
        eq="eq. 4-5",
        see="docs/decisions/0047-prior.md",
        doc='G_p\'s reports term: the "paper"\'s kernel at the last report, or the "drift" '
        "model's probability at the UAV's arrival per second of the look (route, forecast, "
        "dead reckoning), with each look that finds nothing lowering it (negative "
        'information) in place of G_l; "auto": the paper\'s until the UAV knows more than a '
        "position (a shared route or forecast, a report at prior_auto_min_speed_mps or more; "
        'with pulse = "euler" it stays the paper\'s)',
    )
    prior_auto_min_speed_mps: float = param(
        0.25,
        ge=0,
        unit="m/s",
        doc='with "auto", a reported speed from which the drift model takes over (the 95th '
        "percentile of the speed of the reported velocity's 0.1 m/s error per axis)",
    )
    prior_speed_mps: float | None = param(
        None,
        gt=0,
        unit="m/s",
        doc="the UAV's speed between vantage points, for the drift prior's arrival times; "
        "unset: the mission's cruise speed",
    )
    prior_dwell_s: float = param(
        20.0,
        ge=0,
        unit="s",
        doc="the local search's time at a vantage point, for the drift prior's cost of a look",
    )
    prior_particles: int = param(16000, ge=100, le=200_000, doc='particles of the "drift" prior')
    prior_refresh_s: float = param(
        1.0,
        gt=0,
        unit="s",
        doc='the "drift" prior\'s map is recomputed when read once it is this old',
    )
    prior_max_speed_mps: float = param(
        0.5,
        ge=0,
        unit="m/s",
        doc='with the position alone known, the fastest drift the "drift" prior allows',
    )
    prior_max_drift_m: float = param(
        150.0,
        gt=0,
        unit="m",
        doc='with the position alone known, how far from it the "drift" prior lets the ASV '
        "go before it holds station",
    )
    prior_sighting_support: float = param(
        1e-3,
        ge=0,
        le=1,
        doc="with the drift prior, a sighting counts only where at least this share of its "
        "particles can be (within two cells, whatever the looks found); 0: every sighting",
        see="docs/decisions/0052-prior-sighting-support.md",
    )
    detection_hit_rate: float = param(
        0.99,
        ge=0,
        le=1,
        doc="probability that a look finds the helipad wholly in its footprint (the "
        "detector's measured rate)",
    )
    glint_detection_factor: float = param(
        0.5,
        ge=0,
        le=1,
        doc="the hit rate's factor for a look while the glint covers the view",
    )
    w_v: float = param(0.1, ge=0, le=1, paper=0.1, eq="eq. 1", doc="omega_v")
    w_p: float = param(0.47, ge=0, le=1, paper=0.47, eq="eq. 1", doc="omega_p")
    w_l: float = param(0.4, ge=0, le=1, paper=0.4, eq="eq. 1", doc="omega_l")
    w_a: float = param(0.03, ge=0, le=1, paper=0.03, eq="eq. 1", doc="omega_a")

    def __post_init__(self):
        validate(self)
        total = self.w_v + self.w_p + self.w_l + self.w_a
        check(abs(total - 1.0) <= 1e-6, "w_v + w_p + w_l + w_a", round(total, 9), "must sum to 1")
        check(
            self.report_memory == "decay" or self.pulse == "impulse",
            "report_memory",
            self.report_memory,
            'needs pulse = "impulse" (with "euler" a report enters G_p over one step only)',
        )
        check(
            self.prior != "drift" or self.pulse == "impulse",
            "prior",
            self.prior,
            'needs pulse = "impulse" (the sightings are kept to rebuild G_p from the map)',
        )
