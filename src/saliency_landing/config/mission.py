"""Parameters of the UAV's mission: altitudes, speeds, confirmation, glint, inspection."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .declare import check, param, validate

_DEG = "deg"


@dataclass(frozen=True)
class MissionParams:
    """The UAV's behaviour (Sec. V-C and VI): the altitudes and e are the paper's.

    Options beyond the paper declare ``as_paper``, the paper's value (:meth:`Params.paper`).
    """

    a_h: float = param(30.0, gt=0, unit="m", paper=30.0, eq="Sec. IV", doc="search altitude")
    a_m: float = param(
        15.0, gt=0, unit="m", paper=15.0, eq="Sec. V-C", doc="end of close-in phase 1"
    )
    a_l: float = param(4.0, gt=0, unit="m", paper=4.0, eq="Sec. V-C", doc="decision altitude")
    e_m: float = param(
        1.0,
        ge=0,
        unit="m",
        paper=1.0,
        eq="Sec. V-C",
        doc="expected relative pose error e in a_l = f (w + e) / h",
    )
    prep_altitude_m: float = param(
        2.0, gt=0, unit="m", eq="Sec. VI", doc="preparatory move: this high above the helipad"
    )
    touchdown_altitude_m: float = param(
        0.4,
        gt=0,
        unit="m",
        doc="the final descent: below this height above the deck camera the landing keeps "
        "within 6 cm of its axis and goes on without the marker until the land detector",
    )
    cruise_speed_mps: float | None = param(
        None,
        gt=0,
        unit="m/s",
        doc="horizontal cruise speed; unset: the mission plan's (a scenario's uav.speed_mps)",
    )
    descent_speed_mps: float = param(1.0, gt=0, unit="m/s", doc="descent speed of the inspection")
    landing_descent_mps: float = param(
        0.3, gt=0, unit="m/s", doc="descent speed of the assisted landing, to the touchdown"
    )
    max_sites: int = param(
        900,
        ge=1,
        doc="vantage points before the search is exhausted (the grid's 900 cells)",
        see="docs/decisions/0035-max-sites.md",
    )
    battery_reserve_s: float = param(
        60.0, ge=0, unit="s", doc="abort when less than this plus the flight home remains"
    )
    learn_min_altitude_m: float = param(
        1.5, gt=0, unit="m", doc="learning starts this high above the pad"
    )
    min_object_value: float = param(
        0.35, ge=0, le=1, eq="eq. 9", doc="objects of eq. (9) below this value are ignored"
    )
    min_box_similarity: float = param(
        0.2, ge=0, le=1, eq="eq. 10", doc="Phi of eq. (10) to the recalled box an object needs"
    )
    confirm_baseline_m: float = param(
        10.0,
        ge=0,
        unit="m",
        doc="an object is queued only when seen from UAV positions this far apart",
        see="docs/decisions/0014-confirm-baseline-m.md",
    )
    confirm_spread_ratio: float = param(
        0.5, ge=0, le=1, doc="and its surface positions' RMS scatter below this times the UAV's"
    )
    confirm_min_persistence: float = param(
        0.5, ge=0, le=1, doc="and seen in this fraction of the frames with it well in view"
    )
    confirm_min_observations: int = param(3, ge=1, doc="and in at least this many clear frames")
    confirm_strong_observations: int = param(
        0,
        ge=0,
        doc="a track seen in this many frames with persistence >= 0.9 confirms without clear "
        "views (0: off)",
        see="docs/decisions/0043-confirm-strong-observations.md",
    )
    track_max_speed_mps: float = param(
        3.0, ge=0, le=20, unit="m/s", see="docs/decisions/0051-track-max-speed-mps.md",
        doc="an object whose positions fit a course up to this fast is followed (0: held still)",
    )  # fmt: skip
    track_min_speed_mps: float = param(
        0.25, ge=0, unit="m/s", doc="and at least this fast, over ground and relative to the UAV"
    )
    glint_tilt_deg: float = param(
        18.0,
        ge=0,
        le=90,
        unit=_DEG,
        doc="a view confirms an object only if the facet mirroring the sun into the camera "
        "from it is tilted at least this much (needs the plan's sun position)",
    )
    glint_learn: bool = param(
        True,
        doc="learn the glint's radius from the frames (glint_tilt_deg until then)",
        see="docs/decisions/0015-glint-learn.md",
    )
    glint_learn_task: bool = param(
        False,
        doc="learn it while hovering at the remote site; False: from the return's look only",
        see="docs/decisions/0016-glint-learn-task.md",
    )
    glint_min_frames: int = param(
        100, ge=1, doc="frames at the search altitude before the learned radius counts"
    )
    glint_excess_dn: float = param(
        5.0, gt=0, unit="DN", doc="mean brightness above the background that marks the glint"
    )
    glint_margin_deg: float = param(2.0, ge=0, le=90, unit=_DEG, doc="added to the learned radius")
    glint_hover_deg: float = param(
        6.0,
        le=90,
        unit=_DEG,
        expect="must be a finite number <= 90 (negative: off)",
        doc="where the glint covers the nadir, hover this far beyond its edge on the sun's "
        "side (at most 0.45 of a cell; negative: off)",
        see="docs/decisions/0017-glint-hover-deg.md",
    )
    glint_nadir_deg: float = param(
        2.0,
        ge=-90,
        le=90,
        unit=_DEG,
        as_paper=6.0,
        doc="the glint covers the nadir when it reaches more than this past it (sweeps, "
        "sunward hovers and the glint weights then); Params.paper() uses 6",
        see="docs/decisions/0018-glint-nadir-deg.md",
    )
    glint_sweep: bool = param(
        True,
        as_paper=False,
        doc="where the glint covers the nadir, fly each vantage point's cell along the sun's "
        "axis instead of hovering",
        see="docs/decisions/0019-glint-sweep.md",
    )
    glint_search_weights: Literal["calm", "paper"] = param(
        "calm",
        as_paper="paper",
        doc="where the glint covers the nadir, the weights the global search chooses with: "
        '"calm" (SearchParams.calm_w_a, calm_proximity_sigma) or the "paper"\'s',
        see="docs/decisions/0021-glint-search-weights.md",
    )
    sweep_proximity_at_cell: bool = param(
        True,
        as_paper=False,
        eq="eq. 3",
        doc="after a sweep, G_v is centred on the swept cell, not on the UAV, until the next "
        "vantage point is chosen",
        see="docs/decisions/0022-sweep-proximity-at-cell.md",
    )
    glint_sweep_baseline_m: float = param(
        6.0,
        ge=0,
        unit="m",
        doc="while sweeping, the baseline that confirms an object",
        see="docs/decisions/0020-glint-sweep-baseline-m.md",
    )
    border_min_box_similarity: float = param(
        0.5,
        ge=0,
        le=1,
        doc="a view cut by the image border confirms only an object at least this like the "
        "recalled box",
    )
    border_margin_px: int = param(
        0, ge=0, unit="px", doc="objects this close to the image border are not observed"
    )
    acquire_radius_m: float = param(
        4.0, gt=0, unit="m", doc="an object re-found this close to a candidate is the candidate"
    )
    acquire_frames: int = param(
        20, ge=1, doc="frames without the candidate among the leading objects before it is lost"
    )
    acquire_window_m: float = param(
        6.0,
        ge=0,
        unit="m",
        as_paper=0.0,
        doc="when no object is re-found near a candidate, the saliency within this distance "
        "is thresholded on its own (0: off)",
        see="docs/decisions/0028-acquire-window-m.md",
    )
    phase_timeout_s: float = param(
        60.0, gt=0, unit="s", doc="a close-in phase without progress for this long is given up"
    )
    early_reject_frames: int = param(
        25,
        ge=0,
        doc="reject when phase 2 has no detection after this many frames (0: off)",
        see="docs/decisions/0034-early-reject-frames.md",
    )
    max_objects_per_site: int = param(3, ge=1, doc="observe at most this many objects a frame")
    reject_radius_m: float = param(
        6.0, ge=0, unit="m", doc="a rejected object is not inspected again this close"
    )
    reject_memory_s: float = param(600.0, ge=0, unit="s", doc="for this long")
    soft_reject_memory_s: float = param(
        120.0,
        ge=0,
        unit="s",
        doc="the memory of a rejection no detector decision backs (not re-found, track lost)",
        see="docs/decisions/0027-soft-reject-memory-s.md",
    )
    gone_after_s: float = param(
        3.0,
        ge=0,
        unit="s",
        doc="a queued candidate well inside the view is dropped after this long unseen",
        see="docs/decisions/0026-gone-after-s.md",
    )
    en_route_detection: bool = param(
        True,
        doc="look for objects while flying at a_h, not only at vantage points",
        see="docs/decisions/0029-en-route-detection.md",
    )
    return_look_m: float = param(
        160.0,
        ge=0,
        unit="m",
        doc="on the return, look for objects within this distance of the last known "
        "position (the prior's reach, sigma_v = 6 cells, and half a cell)",
        see="docs/decisions/0030-return-look-m.md",
    )
    sighting_rate: float = param(
        0.25,
        ge=0,
        eq="eq. 4",
        doc="clear unconfirmed objects are sightings only while there have been at most "
        "2 + sighting_rate x vantage points of them",
        see="docs/decisions/0009-sighting-rate.md",
    )
    overfly_radius_m: float = param(
        0.0,
        ge=0,
        unit="m",
        as_paper=0.0,
        eq="eq. 5",
        doc="a cell flown over at a_h this close to its centre counts as searched (0: only "
        "vantage points do)",
        see="docs/decisions/0033-overfly-radius-m.md",
    )
    confirm_hop_m: float = param(
        10.0,
        ge=0,
        unit="m",
        as_paper=0.0,
        doc="fly this far towards an object seen clear from too short a baseline, once per "
        "vantage point (0: off)",
        see="docs/decisions/0023-confirm-hop-m.md",
    )
    border_look: bool = param(
        True,
        as_paper=False,
        doc="fly over a vantage point's best object when the image border cut every view of it",
        see="docs/decisions/0053-border-look.md",
    )
    datum_glint_look: bool = param(
        True,
        as_paper=False,
        doc="once a mission, at the last known position, fly sunward until the cell's "
        "sunward corner is at the glint's edge and look there",
        see="docs/decisions/0031-datum-glint-look.md",
    )
    inspect_value_margin: float = param(
        0.0,
        ge=0,
        as_paper=0.0,
        eq="eq. 9",
        doc="of the queued objects within this value margin of the best, the nearest is "
        "inspected next (0: best value first)",
        see="docs/decisions/0032-inspect-value-margin.md",
    )
    soft_reject_sighting: bool = param(
        True,
        as_paper=False,
        eq="eq. 4",
        doc="a soft rejection is passed to the global search as a sighting",
        see="docs/decisions/0025-soft-reject-sighting.md",
    )
    soft_retries: int = param(
        1,
        ge=0,
        as_paper=0,
        doc="an inspection ended by a soft rejection is started again from a_h this many "
        "times (0: never)",
        see="docs/decisions/0024-soft-retries.md",
    )
    search_yaw: Literal["takeoff", "grid", "sun"] = param(
        "sun",
        as_paper="grid",
        doc='heading held after takeoff: the takeoff heading, the nearest grid axis ("grid"), '
        "or the grid axis turning the footprint's long side along the sun's axis (\"sun\")",
        see="docs/decisions/0013-search-yaw.md",
    )

    def __post_init__(self):
        validate(self)
        check_altitudes(self)


def check_altitudes(p: MissionParams) -> None:
    """a_h > a_m > a_l > prep_altitude_m > touchdown_altitude_m (Sec. V-C and VI)."""
    check(p.a_h > p.a_m > p.a_l, "a_h, a_m, a_l", (p.a_h, p.a_m, p.a_l), "must decrease")
    check(
        p.a_l > p.prep_altitude_m > p.touchdown_altitude_m,
        "prep_altitude_m",
        p.prep_altitude_m,
        "must lie between touchdown_altitude_m and a_l",
    )
