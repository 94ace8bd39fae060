"""Objects of interest geo-located on the surface, confirmed across viewpoints before inspection.

Saliency ranks what is in one frame (eq. 9-11), but some of what stands out at 30 m is
tied to the camera rather than the world: sun glint sits where the sun's reflection
angle puts it in the image, and sparkles and whitecaps come and go between frames. A
close-in inspection costs about a minute, so an object is only queued for one when its
surface position agrees over ``min_observations`` frames taken from UAV positions at
least ``min_baseline_m`` apart, the spread of its surface positions staying below
``max_spread_ratio`` times that baseline: a world-fixed object passes, a camera-fixed
artefact moves with the UAV (spread ~ baseline) and does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ObjectTrack:
    """Observations that agree on one surface position."""

    enu_m: np.ndarray  #: running mean of the observed surface position (2,)
    value: float  #: best object value of eq. (9) seen
    first_s: float
    last_s: float
    observations: int = 1
    uav_min: np.ndarray = field(default_factory=lambda: np.full(2, np.inf))
    uav_max: np.ndarray = field(default_factory=lambda: np.full(2, -np.inf))
    seen_min: np.ndarray = field(default_factory=lambda: np.full(2, np.inf))
    seen_max: np.ndarray = field(default_factory=lambda: np.full(2, -np.inf))
    source: str = "site"

    @property
    def baseline_m(self) -> float:
        """Diagonal of the box spanned by the UAV positions it was seen from."""
        return float(np.hypot(*(self.uav_max - self.uav_min)))

    @property
    def spread_m(self) -> float:
        """Diagonal of the box spanned by its observed surface positions."""
        return float(np.hypot(*(self.seen_max - self.seen_min)))


@dataclass
class Candidate:
    """A confirmed object waiting for close-in inspection."""

    enu_m: np.ndarray
    value: float
    seen_time_s: float
    source: str
    observations: int = 1


class CandidateBook:
    """Object tracks, confirmed candidates and rejected positions (with forgetting)."""

    def __init__(
        self,
        *,
        merge_radius_m: float = 3.0,
        min_observations: int = 3,
        min_baseline_m: float = 4.0,
        max_spread_ratio: float = 0.5,
        track_timeout_s: float = 15.0,
        reject_radius_m: float = 6.0,
        reject_memory_s: float = 600.0,
    ):
        for name, v in (
            ("merge_radius_m", merge_radius_m),
            ("min_baseline_m", min_baseline_m),
            ("track_timeout_s", track_timeout_s),
            ("reject_radius_m", reject_radius_m),
            ("reject_memory_s", reject_memory_s),
        ):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if min_observations < 1:
            raise ValueError(f"min_observations must be >= 1, got {min_observations!r}")
        self.merge_radius_m = merge_radius_m
        self.min_observations = int(min_observations)
        self.min_baseline_m = min_baseline_m
        self.max_spread_ratio = max_spread_ratio
        self.track_timeout_s = track_timeout_s
        self.reject_radius_m = reject_radius_m
        self.reject_memory_s = reject_memory_s
        self.tracks: list[ObjectTrack] = []
        self.rejected: list[tuple[np.ndarray, float]] = []

    def is_rejected(self, time_s: float, enu_m) -> bool:
        p = np.asarray(enu_m, dtype=np.float64)
        return any(
            time_s - when < self.reject_memory_s and math.hypot(*(p - where)) < self.reject_radius_m
            for where, when in self.rejected
        )

    def reject(self, time_s: float, enu_m) -> None:
        p = np.asarray(enu_m, dtype=np.float64).copy()
        self.rejected.append((p, time_s))
        self.tracks = [
            tr for tr in self.tracks if math.hypot(*(tr.enu_m - p)) >= self.reject_radius_m
        ]

    def observe(
        self, time_s: float, enu_m, value: float, uav_enu_m, source: str
    ) -> ObjectTrack | None:
        """Add one frame's object at surface position ``enu_m``; returns its track (None if rejected there)."""
        p = np.asarray(enu_m, dtype=np.float64)
        if self.is_rejected(time_s, p):
            return None
        uav = np.asarray(uav_enu_m, dtype=np.float64)[:2]
        best, best_d = None, self.merge_radius_m
        for tr in self.tracks:
            d = math.hypot(*(tr.enu_m - p))
            if d < best_d:
                best, best_d = tr, d
        if best is None:
            best = ObjectTrack(
                enu_m=p.copy(), value=float(value), first_s=time_s, last_s=time_s, source=source
            )
            self.tracks.append(best)
        else:
            best.observations += 1
            best.enu_m = best.enu_m + (p - best.enu_m) / best.observations
            best.value = max(best.value, float(value))
            best.last_s = time_s
        best.uav_min = np.minimum(best.uav_min, uav)
        best.uav_max = np.maximum(best.uav_max, uav)
        best.seen_min = np.minimum(best.seen_min, p)
        best.seen_max = np.maximum(best.seen_max, p)
        return best

    def expire(self, time_s: float) -> None:
        """Forget unconfirmed tracks not seen for ``track_timeout_s``."""
        self.tracks = [
            tr
            for tr in self.tracks
            if time_s - tr.last_s <= self.track_timeout_s or self.confirmed(tr)
        ]

    def confirmed(self, track: ObjectTrack) -> bool:
        baseline = track.baseline_m
        return (
            track.observations >= self.min_observations
            and baseline >= self.min_baseline_m
            and track.spread_m <= self.max_spread_ratio * baseline
        )

    def queue(self, time_s: float) -> list[Candidate]:
        """Confirmed, not rejected objects, best value first."""
        out = [
            Candidate(tr.enu_m.copy(), tr.value, tr.last_s, tr.source, tr.observations)
            for tr in self.tracks
            if self.confirmed(tr) and not self.is_rejected(time_s, tr.enu_m)
        ]
        out.sort(key=lambda c: (-c.value, c.enu_m[0], c.enu_m[1]))
        return out

    def take(self, candidate: Candidate) -> None:
        """Remove the track behind ``candidate`` (it is being inspected)."""
        self.tracks = [tr for tr in self.tracks if math.hypot(*(tr.enu_m - candidate.enu_m)) > 1e-9]
