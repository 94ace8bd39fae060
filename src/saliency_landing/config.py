"""Parameters with the paper's defaults (Sec. VII), and validated loading from TOML.

Every parameter group is a frozen dataclass whose ``__post_init__`` checks ranges and
raises :class:`~saliency_landing.errors.ConfigError` naming the field and value.
:func:`from_mapping` builds any such dataclass (nested ones included) from a plain
mapping, checking unknown keys and types and naming the full key path; the scenario
loader uses the same function with :class:`~saliency_landing.errors.ScenarioError`.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .errors import ConfigError

# --------------------------------------------------------------------------- helpers


def check(
    cond: bool, name: str, value: Any, expectation: str, error: type[Exception] = ConfigError
):
    """Raise ``error`` with ``"<name> = <value>: <expectation>"`` unless ``cond`` holds."""
    if not cond:
        raise error(f"{name} = {value!r}: {expectation}")


def check_finite(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    check(
        isinstance(value, int | float) and math.isfinite(value),
        name,
        value,
        "must be a finite number",
        error,
    )


def check_positive(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    check_finite(name, value, error)
    check(value > 0, name, value, "must be > 0", error)


def check_nonnegative(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    check_finite(name, value, error)
    check(value >= 0, name, value, "must be >= 0", error)


def check_unit(name: str, value: float, error: type[Exception] = ConfigError) -> None:
    check_finite(name, value, error)
    check(0 <= value <= 1, name, value, "must be in [0, 1]", error)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(value: Any, tp: Any, path: str, error: type[Exception]) -> Any:
    """Check ``value`` against the annotation ``tp`` and convert lists to tuples."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise error(f"{path} = {value!r}: must be a table")
        return from_mapping(tp, value, path=path, error=error)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        last: Exception | None = None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, path, error)
            except error as exc:  # try the next alternative
                last = exc
        assert last is not None
        raise last
    if origin is Literal:
        if value not in args:
            raise error(f"{path} = {value!r}: must be one of {', '.join(repr(a) for a in args)}")
        return value
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise error(f"{path} = {value!r}: must be an array")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise error(f"{path} = {value!r}: must have {len(args)} elements")
            return tuple(
                _convert(v, a, f"{path}[{k}]", error)
                for k, (v, a) in enumerate(zip(value, args, strict=True))
            )
        inner = args[0] if args else Any
        return tuple(_convert(v, inner, f"{path}[{k}]", error) for k, v in enumerate(value))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise error(f"{path} = {value!r}: must be a number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise error(f"{path} = {value!r}: must be an integer")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise error(f"{path} = {value!r}: must be true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise error(f"{path} = {value!r}: must be a string")
        return value
    raise error(f"{path}: unsupported type {_type_name(tp)}")  # pragma: no cover


def from_mapping(
    cls: type, data: Mapping[str, Any], *, path: str = "", error: type[Exception] = ConfigError
):
    """Build the dataclass ``cls`` from ``data``, naming the full key path in every error.

    Unknown keys, wrong types and the range checks of each dataclass's ``__post_init__``
    raise ``error`` whose message starts with the key path (``target.speed_mps = -1: ...``).
    Lists become tuples; missing keys take the dataclass defaults.
    """
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    prefix = f"{path}." if path else ""
    for key in data:
        if key not in names:
            raise error(f"{prefix}{key}: unknown key (expected one of: {', '.join(sorted(names))})")
    kwargs = {
        key: _convert(value, hints[key], f"{prefix}{key}", error) for key, value in data.items()
    }
    try:
        return cls(**kwargs)
    except error as exc:
        msg = str(exc)
        # __post_init__ names the bare field; prefix it with the section path.
        if path and not msg.startswith(prefix):
            raise error(f"{prefix}{msg}") from None
        raise


def to_dict(obj: Any) -> Any:
    """A dataclass as a TOML/JSON-friendly nested dict (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [to_dict(v) for v in obj]
    return obj


# --------------------------------------------------------------------------- perception

ScalingName = Literal["itti", "uniqueness", "minmax"]
WeightMaps = Literal["channels", "intensity-colour", "on-off"]
FusionMode = Literal["average", "excitation-inhibition"]


@dataclass(frozen=True)
class SaliencyParams:
    """Bottom-up saliency (Sec. V-A, Itti et al. 1998 with METHOD_NOTES' fixes)."""

    levels: int = 8  #: pyramid levels (scales 0..levels-1)
    center_scales: tuple[int, ...] = (2, 3, 4)  #: centre scales c
    surround_deltas: tuple[int, ...] = (3, 4)  #: surround s = c + delta
    common_scale: int = 2  #: pyramid scale at which maps are aggregated
    scaling: ScalingName = "itti"  #: per-map magnitude scaling operator
    weight_maps: WeightMaps = "channels"  #: which maps the top-down weights apply to
    fusion: FusionMode = "average"  #: weighted average, or VOCUS excitation/inhibition

    def __post_init__(self):
        check(self.levels >= 3, "levels", self.levels, "must be >= 3")
        check(len(self.center_scales) > 0, "center_scales", self.center_scales, "must not be empty")
        check(
            all(c >= 0 for c in self.center_scales),
            "center_scales",
            self.center_scales,
            "must be >= 0",
        )
        check(
            len(self.surround_deltas) > 0,
            "surround_deltas",
            self.surround_deltas,
            "must not be empty",
        )
        check(
            all(d >= 1 for d in self.surround_deltas),
            "surround_deltas",
            self.surround_deltas,
            "must be >= 1",
        )
        check(
            any(c + d < self.levels for c in self.center_scales for d in self.surround_deltas),
            "levels",
            self.levels,
            "leaves no centre/surround pair",
        )
        check(
            0 <= self.common_scale < self.levels,
            "common_scale",
            self.common_scale,
            "must be a pyramid level",
        )


@dataclass(frozen=True)
class AppearanceParams:
    """Learning the helipad's appearance (eq. 7-8)."""

    beta: float = 0.5  #: learning rate of eq. (7)
    eps: float = 1e-3  #: added to the inside and outside means of the VOCUS ratio
    weight_min: float = 0.05  #: clamp of the instantaneous weights
    weight_max: float = 20.0
    freeze_ratio: float = (
        1.0  #: freeze learning when the box's inside/outside saliency ratio falls below this
    )

    def __post_init__(self):
        check(0 < self.beta <= 1, "beta", self.beta, "must be in (0, 1]")
        check_positive("eps", self.eps)
        check_positive("weight_min", self.weight_min)
        check(
            self.weight_max > self.weight_min, "weight_max", self.weight_max, "must be > weight_min"
        )
        check_nonnegative("freeze_ratio", self.freeze_ratio)


@dataclass(frozen=True)
class ObjectParams:
    """Objects of interest (eq. 9-11)."""

    alpha_s: float = 0.7  #: weight of mean saliency against box similarity in eq. (9)
    #: how S is thresholded. Otsu on S sits in its long background tail: measured at 30 m,
    #: it merges the ASV with the sea around it (boxes ~3x too big, mean saliency diluted)
    threshold: Literal["otsu", "fraction"] = "fraction"
    threshold_fraction: float = 0.5  #: with threshold = "fraction": fraction of max(S)
    min_area_px: int = 30  #: smallest object kept, in full-image pixels
    #: with a recalled box: S is also thresholded at these higher fractions of max(S), and of
    #: nested components (a hull inside the halo the coarse scales spread around it) only the
    #: best-valued one is kept. Empty: one threshold, as in the paper
    refine_fractions: tuple[float, ...] = (0.6, 0.7, 0.8)

    def __post_init__(self):
        check_unit("alpha_s", self.alpha_s)
        check(
            isinstance(self.refine_fractions, tuple)
            and all(isinstance(f, int | float) and 0 < f < 1 for f in self.refine_fractions),
            "refine_fractions",
            self.refine_fractions,
            "must be a list of fractions in (0, 1)",
        )
        check(
            0 < self.threshold_fraction < 1,
            "threshold_fraction",
            self.threshold_fraction,
            "must be in (0, 1)",
        )
        check(self.min_area_px >= 1, "min_area_px", self.min_area_px, "must be >= 1")


@dataclass(frozen=True)
class TrackerParams:
    """CamShift on the background-suppressed saliency map."""

    suppression: Literal["mean", "threshold"] = "mean"  #: max(0, S - mean S) or S * [S > tau]
    suppression_tau: float = 0.3
    max_iterations: int = 10
    epsilon_px: float = 1.0
    min_mass: float = (
        1e-3  #: total mass (sum of the suppressed map in the window) below which the target is lost
    )
    #: lost when the window's peak falls below this fraction of the frame's peak
    min_peak_fraction: float = 0.2
    #: pyramid level CamShift runs at (0 = full image): OpenCV pads the window by 10 px a
    #: side when it resizes it, 40 image px on the 160x120 map, which merges nearby objects
    camshift_level: int = 0

    def __post_init__(self):
        check(self.camshift_level >= 0, "camshift_level", self.camshift_level, "must be >= 0")
        check_unit("suppression_tau", self.suppression_tau)
        check(self.max_iterations >= 1, "max_iterations", self.max_iterations, "must be >= 1")
        check_positive("epsilon_px", self.epsilon_px)
        check_nonnegative("min_mass", self.min_mass)
        check_unit("min_peak_fraction", self.min_peak_fraction)


@dataclass(frozen=True)
class HelipadParams:
    """The moment detector and the decision rule (Sec. V-C, eq. 12-15)."""

    size_m: float = 1.0  #: side of the black square helipad
    circle_radius_m: float = 0.45  #: radius r of the white circle around the H
    delta: float = 0.25  #: radius tolerance: search radii in [gamma(1-delta), gamma(1+delta)]
    xi: float = 7.0  #: dissimilarity threshold of eq. (13), on log-scaled Hu moments
    #: eq. (13)-(15) use min(xi, max_dissimilarity): with -log10 moments, true pads give
    #: d <= ~0.4 and the nearest look-alikes d >= ~1.1, so the paper's xi = 7 never binds
    max_dissimilarity: float = 0.8
    alpha: float = 0.3  #: weight of the success ratio in eq. (15)
    #: eq. (15) also requires |D| / frames >= this (0 = the paper's rule)
    min_hit_ratio: float = 0.0
    hough_method: Literal["gradient", "gradient-alt"] = "gradient"
    hough_param1: float = 100.0  #: Canny high threshold
    hough_param2: float = 30.0  #: accumulator threshold (or circle perfectness for gradient-alt)
    #: Hough runs on the pyramid level where gamma is nearest this, in pixels
    hough_target_radius_px: float = 24.0
    max_candidates: int = 6  #: strongest Hough circles inspected per frame
    #: m_i = -log10(max(|h_i|, hu_floor)); with 1e-12 the noise of the vanishing
    #: phi3..phi7 dominates eq. (12) (true pads measure d ~ 9, above xi = 7)
    hu_floor: float = 1e-4
    #: the moments are those of the disk of this fraction of the ring's radius: the H
    interior_fraction: float = 0.85
    min_contrast: float = 40.0  #: grey levels between the binarised H and its background
    #: the ring must outshine the gap inside it by this fraction of the H's contrast
    min_ring_contrast: float = 0.3
    #: the H's centroid may sit this fraction of the radius off the Hough centre
    max_center_shift: float = 0.15
    #: relative tolerance of the H's area fraction against the template's
    fill_tolerance: float = 0.5

    def __post_init__(self):
        check_positive("size_m", self.size_m)
        check_positive("circle_radius_m", self.circle_radius_m)
        check(
            self.circle_radius_m <= self.size_m / 2,
            "circle_radius_m",
            self.circle_radius_m,
            "must be <= size_m / 2",
        )
        check(0 < self.delta < 1, "delta", self.delta, "must be in (0, 1)")
        check_positive("xi", self.xi)
        check_positive("max_dissimilarity", self.max_dissimilarity)
        check_unit("alpha", self.alpha)
        check_unit("min_hit_ratio", self.min_hit_ratio)
        check_positive("hough_param1", self.hough_param1)
        check_positive("hough_param2", self.hough_param2)
        check_positive("hough_target_radius_px", self.hough_target_radius_px)
        check(self.max_candidates >= 1, "max_candidates", self.max_candidates, "must be >= 1")
        check(0 < self.hu_floor < 1, "hu_floor", self.hu_floor, "must be in (0, 1)")
        check(
            0 < self.interior_fraction < 1,
            "interior_fraction",
            self.interior_fraction,
            "must be in (0, 1)",
        )
        check_nonnegative("min_contrast", self.min_contrast)
        check_nonnegative("min_ring_contrast", self.min_ring_contrast)
        check_positive("max_center_shift", self.max_center_shift)
        check_positive("fill_tolerance", self.fill_tolerance)


@dataclass(frozen=True)
class MarkerParams:
    """The station's ArUco marker (Sec. VI)."""

    dictionary: str = "DICT_4X4_50"
    size_m: float = 0.3  #: printed side of the marker under the UAV
    corner_refinement: Literal["none", "subpix", "contour", "apriltag"] = "subpix"
    marker_id: int = -1  #: the UAV's marker id; -1 accepts any id (the largest marker wins)
    edge_refinement: bool = True  #: corners from lines fitted to the marker's edges (undistorted)

    def __post_init__(self):
        check(
            self.dictionary.startswith("DICT_"),
            "dictionary",
            self.dictionary,
            "must name a cv2.aruco dictionary",
        )
        check_positive("size_m", self.size_m)
        check(self.marker_id >= -1, "marker_id", self.marker_id, "must be >= 0, or -1 for any")


# --------------------------------------------------------------------------- search


@dataclass(frozen=True)
class SearchParams:
    """The global search (Sec. IV, eq. 1-6).

    The paper gives tau = 0.2 without a unit. Read as seconds on the 10 Hz control clock
    (METHOD_NOTES), a visit or a position report is forgotten within a second, and the
    search degenerates into a random walk near the UAV. We read it as 0.2 h (720 s), so
    memories last for the length of a search, and model the instants of eq. (4)-(5) as
    impulses (``pulse = "impulse"``): a report sets G_p to at least the report's kernel,
    a visit sets the cell's G_l to 0. ``tau_s = 0.2, pulse = "euler", report_memory =
    "decay"`` is the literal reading.

    ``report_memory = "hold"`` (beyond the paper, default) keeps the position reports' part
    of G_p as it was reported: eq. (4) decays it to nothing between reports, and where the
    helipad reports only at takeoff its last known position, still the centre of where it
    can have drifted, then weighs less and less against G_v and the sightings, which draw
    the spiral away and leave holes in it (README). The sightings still decay with tau.

    The omega weights, sigma_v and tau are the paper's. Beyond the paper, and on by default
    because 100 randomised missions found the helipad sooner with them (README): the calm
    weights while views are reliable (``calm_w_a``, ``calm_proximity_sigma``), sightings
    and rejections fed back into G_p (``sighting_sigma``), and a rejected object's cell
    searched next (``search_ruled_out_cell``). ``calm_w_a = 0.03, calm_proximity_sigma = 0,
    sighting_sigma = 0, search_ruled_out_cell = false`` is the paper's search throughout.
    """

    grid_n: int = 30  #: cells east-west
    grid_m: int = 30  #: cells north-south
    cell_m: float = 0.0  #: cell side in metres; 0 derives it from the camera footprint at a_h
    sigma_v: float = 6.0  #: width of the proximity and report kernels, in cells
    #: width of the proximity kernel G_v alone, in cells (0: sigma_v, as in eq. 3)
    proximity_sigma: float = 0.0
    #: while the mission reports its views reliable (the sun's glint clear of the nadir,
    #: or swept: MissionParams.glint_search_weights), G_a weighs min(calm_w_a, w_a) (the
    #: rest of w_a goes to w_l), G_v calm_proximity_sigma cells wide (0: proximity_sigma):
    #: an orderly spiral of 1-cell hops, as tight as an expanding square. Otherwise the
    #: paper's noise keeps the search revisiting. calm_w_a = w_a, calm_proximity_sigma = 0
    #: keep the paper's search throughout (README, "How we read the paper").
    calm_w_a: float = 0.0001
    calm_proximity_sigma: float = 1.5
    tau_s: float = 720.0  #: time constant of eq. (4)-(5), seconds
    #: time constant of G_l alone (eq. 5), seconds; 0: tau_s. A visited cell's G_l is back
    #: to 0.63 one tau_s (12 min) later, and with the reports held (report_memory) the
    #: cells round the last known position then outbid the spiral's edge: revisits near
    #: it late in a search, where the helipad has drifted out (README)
    visit_tau_s: float = 3600.0
    dt_s: float = 0.1  #: Euler step (the 10 Hz control tick), seconds
    pulse: Literal["impulse", "euler"] = "impulse"  #: how the instants kappa = 1 and phi = 1 act
    #: the position reports' part of G_p: "hold" it as reported, or let it "decay" with
    #: tau as eq. (4) does between reports (the sightings decay either way)
    report_memory: Literal["hold", "decay"] = "hold"
    #: kernel width, in cells, of an unconfirmed sighting's kappa = 1 in G_p, and of a
    #: rejection's ruling out (0: ignore both, the paper's search)
    sighting_sigma: float = 1.0
    #: a ruled-out object's cell, unless searched lately (G_l < 0.5: within visit_tau_s
    #: ln 2), is the next vantage point (the UAV is above the object then, and the inspection
    #: looked at the object, not round it); False: the argmax of Psi, as after anything else
    search_ruled_out_cell: bool = True
    #: a sighting's cell, unless searched lately (G_l < 0.5), is the next vantage point
    #: (the latest sighting's, unless a ruled-out cell comes after it): with the reports held
    #: (report_memory), a sighting's kernel in G_p stands out little among the unsearched
    #: cells near the last known position, and the spiral would come to it only in its
    #: turn; False: G_p alone, as under eq. (4)
    search_sighted_cell: bool = True
    #: what a rejection does to G_p (search.GlobalSearch.rule_out): "remove" the sightings
    #: at its cell, G_p recomputed from the reports and the other sightings, or "scale" G_p
    #: by 1 - K (its neighbours keep K (1 - K) of the sighting); not below the reports either way
    rule_out: Literal["remove", "scale"] = "remove"
    #: which search flies: the paper's utility grid or a baseline (search.make_search)
    strategy: Literal["utility", "lawnmower", "expanding-square", "hover"] = "utility"
    w_v: float = 0.1
    w_p: float = 0.47
    w_l: float = 0.4
    w_a: float = 0.03

    def __post_init__(self):
        check(self.grid_n >= 1, "grid_n", self.grid_n, "must be >= 1")
        check(self.grid_m >= 1, "grid_m", self.grid_m, "must be >= 1")
        check_nonnegative("cell_m", self.cell_m)
        check_positive("sigma_v", self.sigma_v)
        check_positive("tau_s", self.tau_s)
        check_nonnegative("visit_tau_s", self.visit_tau_s)
        check_nonnegative("sighting_sigma", self.sighting_sigma)
        check_nonnegative("proximity_sigma", self.proximity_sigma)
        check_positive("dt_s", self.dt_s)
        check(
            self.dt_s < self.tau_s,
            "dt_s",
            self.dt_s,
            f"must be < tau_s = {self.tau_s} for stable Euler steps",
        )
        check(
            self.visit_tau_s == 0 or self.dt_s < self.visit_tau_s,
            "dt_s",
            self.dt_s,
            f"must be < visit_tau_s = {self.visit_tau_s} for stable Euler steps",
        )
        for name in ("w_v", "w_p", "w_l", "w_a"):
            check_unit(name, getattr(self, name))
        check_nonnegative("calm_proximity_sigma", self.calm_proximity_sigma)
        check_unit("calm_w_a", self.calm_w_a)
        total = self.w_v + self.w_p + self.w_l + self.w_a
        check(abs(total - 1.0) <= 1e-6, "w_v + w_p + w_l + w_a", round(total, 9), "must sum to 1")
        check(
            self.report_memory == "decay" or self.pulse == "impulse",
            "report_memory",
            self.report_memory,
            'needs pulse = "impulse" (with "euler" a report enters G_p over one step only)',
        )


# --------------------------------------------------------------------------- mission


@dataclass(frozen=True)
class MissionParams:
    """The UAV's behaviour (Sec. V-C and VI).

    Beyond the paper: ``confirm_baseline_m`` and ``confirm_spread_ratio`` (an object is
    queued for inspection only when seen from UAV positions this far apart, the RMS scatter
    of its surface positions below the ratio times that of the UAV positions, and seen in at
    least ``confirm_min_persistence`` of the frames that had its position well in view, in
    at least ``confirm_min_observations`` clear frames: its box off the image border, or cut by
    it but still at least ``border_min_box_similarity`` like the recalled box, and, when the
    plan gives the sun, the view out of the sun's glint by ``glint_tilt_deg``),
    ``border_margin_px``
    (objects touching the image border are not observed), ``min_box_similarity`` (Phi of
    eq. 10 to the recalled box), ``acquire_radius_m`` (an object re-found this close to a
    candidate is the candidate), ``phase_timeout_s`` (a close-in phase that makes no
    progress for this long is given up), ``early_reject_frames`` (phase 2 gives up when the
    moment detector found nothing in its first frames), ``reject_radius_m`` / ``reject_memory_s`` (a
    rejected object is not inspected again this close, for this long), ``soft_reject_memory_s``
    (the shorter memory of a rejection that no detector decision backs: the object was not
    re-found, or the track left it; a frame can miss a real hull), ``gone_after_s`` (a queued
    candidate well inside the view is dropped only when no frame has shown it for this long) and
    ``en_route_detection`` (look for objects while flying at a_h, not only at vantage points).
    """

    a_h: float = 30.0  #: search altitude, m
    a_m: float = 15.0  #: end of close-in phase 1, m
    a_l: float = 4.0  #: decision altitude, m
    e_m: float = 1.0  #: expected relative pose error in a_l = f (w + e) / h, m
    prep_altitude_m: float = 2.0  #: preparatory move: this high above the helipad
    touchdown_altitude_m: float = 0.4  #: cut the motors when the marker is seen this low
    cruise_speed_mps: float = 5.0
    descent_speed_mps: float = 1.0
    landing_descent_mps: float = 0.3
    #: vantage points before the search is exhausted (the grid's 900 cells: the time
    #: budget ends a search first; 120 stopped missions with 450 s left, README)
    max_sites: int = 900
    battery_reserve_s: float = 60.0  #: abort when less than this plus the flight home remains
    learn_min_altitude_m: float = 1.5  #: start learning this high above the pad
    min_object_value: float = 0.35  #: objects of eq. (9) below this value are ignored
    min_box_similarity: float = 0.2
    confirm_baseline_m: float = 10.0
    confirm_spread_ratio: float = 0.5
    confirm_min_persistence: float = 0.5
    confirm_min_observations: int = 3
    #: a track seen in this many frames, clear or not, with persistence >= 0.9 confirms
    #: without clear views (0: off; an experiment for sea state 3, where the glint's
    #: radius covers the nadir and hovers see nothing clear near the frame's centre)
    confirm_strong_observations: int = 0
    #: a view confirms an object only if the facet mirroring the sun into the camera from it
    #: is tilted at least this much (out of the glint); needs the plan's sun position
    glint_tilt_deg: float = 18.0
    #: learn the glint's radius from the frames (mission.glint), glint_tilt_deg until then
    glint_learn: bool = True
    #: learn it while hovering at the remote site, the camera on until it is learned (the
    #: task is flown over the same water and sun); False: from the return's look only, so
    #: its first frames are judged with glint_tilt_deg
    glint_learn_task: bool = False
    glint_min_frames: int = 100  #: frames at the search altitude before the learned radius counts
    glint_excess_dn: float = 5.0  #: mean brightness above the background that marks the glint
    glint_margin_deg: float = 2.0  #: added to the learned radius
    #: where the glint covers the nadir (glint_nadir_deg), hover this many degrees beyond
    #: its edge on the sun's side of a vantage point or candidate, so that it is seen out of
    #: the glint (the offset is at most 0.45 of a cell; a negative value turns this off)
    glint_hover_deg: float = 6.0
    #: the glint covers the nadir when it reaches more than this past it (sweeps, sunward
    #: hovers and the paper's weights then; below, the calm spiral of hovers)
    glint_nadir_deg: float = 2.0
    #: where the glint covers the nadir (:attr:`glint_nadir_deg`), a hover sees a fifth of
    #: its cell clear: instead, fly each vantage point's cell along the sun's axis, from its
    #: nearer end, the footprint's long side along it, so the clear band beyond the glint
    #: crosses the whole cell (README, "How we read the paper"); False: hover
    glint_sweep: bool = True
    #: where the glint covers the nadir, the weights the global search chooses with: "calm"
    #: (the orderly spiral of SearchParams.calm_w_a and calm_proximity_sigma, as while the
    #: nadir is clear) or "paper" (the paper's omega and sigma_v, which revisit at random)
    glint_search_weights: Literal["calm", "paper"] = "calm"
    #: after sweeping a cell, G_v (eq. 3) is centred on the cell, not on the UAV, until the
    #: next vantage point is chosen: the sweep ends 10-27 m outside its cell along the sun's
    #: axis, which pulls the next choice along that axis and leaves holes in the spiral
    sweep_proximity_at_cell: bool = True
    #: while sweeping, the baseline that confirms an object (replaces confirm_baseline_m):
    #: the clear band is 6-8 m deep along the sweep, and the spread ratio still tells
    #: world-fixed objects from camera-fixed ones
    glint_sweep_baseline_m: float = 6.0
    #: a view cut by the image border confirms only an object at least this like the recalled box
    border_min_box_similarity: float = 0.5
    border_margin_px: int = 0
    acquire_radius_m: float = 4.0
    #: frames without the candidate among the leading objects before it is given up as lost
    #: (sea state 3's clutter outranks a hull in some frames)
    acquire_frames: int = 20
    #: when no object is re-found near a candidate, the saliency within this distance of
    #: it is thresholded on its own (a glint elsewhere in view can raise the frame's
    #: threshold above a hull; not where the glint covers the nadir); 0: off
    acquire_window_m: float = 6.0
    phase_timeout_s: float = 60.0
    early_reject_frames: int = (
        25  #: reject when phase 2 has no detection after this many frames (0: off)
    )
    max_objects_per_site: int = 3  #: observe at most this many objects a frame
    reject_radius_m: float = 6.0
    reject_memory_s: float = 600.0
    soft_reject_memory_s: float = 120.0
    gone_after_s: float = 3.0
    en_route_detection: bool = True
    #: on the return, look for objects within this distance of the last known position:
    #: the reach of the search's prior (sigma_v = 6 cells, 150 m) and half a cell. 90 m
    #: (chosen for the 70 m drift of paper-moving-asv) flew over ASVs drifted further
    #: without looking; a sighting there is what only the utility search acts on (README)
    return_look_m: float = 160.0
    #: objects seen clear but not confirmed are passed to the global search as sightings
    #: (eq. 4) only while there have been at most 2 + sighting_rate x vantage points of
    #: them, this one included: where the sea makes many (whitecaps), one says little
    sighting_rate: float = 0.25
    #: a cell flown over at a_h with the camera on, this close to its centre, counts as
    #: searched (eq. 5; search.overfly); 0: only vantage points do (6 was measured: README)
    overfly_radius_m: float = 0.0
    #: when a vantage point's frames leave an object seen clear often enough but from too
    #: short a baseline (confirm_baseline_m), the UAV flies this far towards it, at a_h,
    #: looking, once per vantage point, so that the object can be confirmed (not where the
    #: glint covers the nadir: clear sightings there are mostly whitecaps); 0: off
    confirm_hop_m: float = 10.0
    #: at the last known position (the search's first site, its most likely cell), where
    #: the glint leaves the nadir clear but hides the sun's side of the hover's footprint
    #: (it starts Z - 2R past the nadir, towards the sun), fly sunward, looking, until the
    #: cell's sunward corner is at the glint's edge, then take the site's frames there:
    #: a hull a few metres sunward of the datum is otherwise seen only in the glint, and the
    #: next vantage points' footprints do not reach it (quick campaign seed 0 mission 3).
    #: Once a mission; False: off
    datum_glint_look: bool = True
    #: which queued object a vantage point (or the climb after a rejection) inspects next:
    #: of those whose value is within this margin of the best, the nearest to the UAV.
    #: Values hardly tell a sister ship from the ASV, and the queue holds objects confirmed
    #: on the way, which can be 200 m off (campaign seed 7 mission 44: flown to, rejected,
    #: and the ASV beside the vantage point inspected too late). 0: best value first,
    #: whatever the distance
    inspect_value_margin: float = 0.0
    #: a soft rejection (no detector decision: the track left the object, or it was not
    #: re-found) is passed to the global search as a sighting (eq. 4), so that the search
    #: comes back once soft_reject_memory_s is over; False: the rejection is all
    soft_reject_sighting: bool = True
    #: an inspection ended by a soft rejection is started again from a_h this many times
    #: before the rejection holds (CamShift leaves a real hull now and then; not where the
    #: glint covers the nadir, where it is mostly whitecaps that get away); 0: never
    soft_retries: int = 1
    #: the heading held after takeoff: the takeoff heading; the nearest of the grid's axes
    #: (north, east, south, west), so the footprint's sides run along the cells'; or "sun":
    #: of the grid's axes, the nearest that turns the footprint's long side along the sun's
    #: axis ("grid" when the sun is unknown or overhead). Beyond a hover's glint, on its
    #: sun's side, a cell is seen clear only from the next vantage point towards the sun,
    #: where the footprint reaches that far along the sun's axis (README)
    search_yaw: Literal["takeoff", "grid", "sun"] = "sun"

    def __post_init__(self):
        for name in ("a_h", "a_m", "a_l", "prep_altitude_m", "touchdown_altitude_m"):
            check_positive(name, getattr(self, name))
        check(
            self.a_h > self.a_m > self.a_l,
            "a_h, a_m, a_l",
            (self.a_h, self.a_m, self.a_l),
            "must decrease",
        )
        check(
            self.a_l > self.prep_altitude_m > self.touchdown_altitude_m,
            "prep_altitude_m",
            self.prep_altitude_m,
            "must lie between touchdown_altitude_m and a_l",
        )
        check_nonnegative("e_m", self.e_m)
        for name in ("cruise_speed_mps", "descent_speed_mps", "landing_descent_mps"):
            check_positive(name, getattr(self, name))
        check(self.max_sites >= 1, "max_sites", self.max_sites, "must be >= 1")
        check_nonnegative("battery_reserve_s", self.battery_reserve_s)
        check_positive("learn_min_altitude_m", self.learn_min_altitude_m)
        check_unit("min_object_value", self.min_object_value)
        check_unit("min_box_similarity", self.min_box_similarity)
        check_nonnegative("confirm_baseline_m", self.confirm_baseline_m)
        check_unit("confirm_spread_ratio", self.confirm_spread_ratio)
        check_unit("confirm_min_persistence", self.confirm_min_persistence)
        check_unit("border_min_box_similarity", self.border_min_box_similarity)
        for name in ("glint_tilt_deg", "glint_margin_deg"):
            value = getattr(self, name)
            check(0 <= value <= 90, name, value, "must be in [0, 90]")
        check(
            -90 <= self.glint_nadir_deg <= 90,
            "glint_nadir_deg",
            self.glint_nadir_deg,
            "must be in [-90, 90]",
        )
        check(
            math.isfinite(self.glint_hover_deg) and self.glint_hover_deg <= 90,
            "glint_hover_deg",
            self.glint_hover_deg,
            "must be a finite number <= 90 (negative: off)",
        )
        check(
            self.confirm_strong_observations >= 0,
            "confirm_strong_observations",
            self.confirm_strong_observations,
            "must be >= 0",
        )
        check(self.glint_min_frames >= 1, "glint_min_frames", self.glint_min_frames, "must be >= 1")
        check_positive("glint_excess_dn", self.glint_excess_dn)
        check(
            self.confirm_min_observations >= 1,
            "confirm_min_observations",
            self.confirm_min_observations,
            "must be >= 1",
        )
        check(self.border_margin_px >= 0, "border_margin_px", self.border_margin_px, "must be >= 0")
        check_positive("acquire_radius_m", self.acquire_radius_m)
        check(self.acquire_frames >= 1, "acquire_frames", self.acquire_frames, "must be >= 1")
        check_nonnegative("acquire_window_m", self.acquire_window_m)
        check_nonnegative("return_look_m", self.return_look_m)
        check_nonnegative("overfly_radius_m", self.overfly_radius_m)
        check_nonnegative("sighting_rate", self.sighting_rate)
        check_nonnegative("confirm_hop_m", self.confirm_hop_m)
        check_nonnegative("inspect_value_margin", self.inspect_value_margin)
        check_nonnegative("glint_sweep_baseline_m", self.glint_sweep_baseline_m)
        check(self.soft_retries >= 0, "soft_retries", self.soft_retries, "must be >= 0")
        check_positive("phase_timeout_s", self.phase_timeout_s)
        check(
            self.early_reject_frames >= 0,
            "early_reject_frames",
            self.early_reject_frames,
            "must be >= 0",
        )
        check(
            self.max_objects_per_site >= 1,
            "max_objects_per_site",
            self.max_objects_per_site,
            "must be >= 1",
        )
        check_nonnegative("reject_radius_m", self.reject_radius_m)
        check_nonnegative("reject_memory_s", self.reject_memory_s)
        check_nonnegative("soft_reject_memory_s", self.soft_reject_memory_s)
        check_nonnegative("gone_after_s", self.gone_after_s)


@dataclass(frozen=True)
class Params:
    """All tunable parameters. ``--params FILE`` overrides any subset of them."""

    saliency: SaliencyParams = field(default_factory=SaliencyParams)
    appearance: AppearanceParams = field(default_factory=AppearanceParams)
    objects: ObjectParams = field(default_factory=ObjectParams)
    tracking: TrackerParams = field(default_factory=TrackerParams)
    helipad: HelipadParams = field(default_factory=HelipadParams)
    marker: MarkerParams = field(default_factory=MarkerParams)
    search: SearchParams = field(default_factory=SearchParams)
    mission: MissionParams = field(default_factory=MissionParams)


def read_toml(path: str | Path, error: type[Exception] = ConfigError) -> dict[str, Any]:
    """Read a TOML file, turning I/O and syntax errors into ``error`` naming the file."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{p}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise error(f"{p}: cannot read ({exc.strerror})") from None


def params_from_dict(data: Mapping[str, Any]) -> Params:
    """Validated :class:`Params` from a nested mapping (missing keys keep the paper's defaults)."""
    return from_mapping(Params, data, path="", error=ConfigError)


def load_params(path: str | Path | None) -> Params:
    """Load a parameter TOML file; ``None`` gives the paper's defaults."""
    if path is None:
        return Params()
    return params_from_dict(read_toml(path))


def dump_params_toml(params: Params) -> str:
    """Serialise parameters as TOML that :func:`load_params` reads back to an equal object."""
    lines: list[str] = []
    for section, values in to_dict(params).items():
        lines.append(f"[{section}]")
        for key, value in values.items():
            lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return str(value)
