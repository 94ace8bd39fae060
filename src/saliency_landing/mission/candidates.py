"""Objects of interest geo-located on the surface, confirmed across viewpoints before inspection.

Beyond the paper: see docs/decisions/0014-confirm-baseline-m.md.

Saliency ranks what is in one frame (eq. 9-11), but some of what stands out at 30 m is
tied to the camera rather than the world: sun glint sits where the sun's reflection
angle puts it in the image, and sparkles and whitecaps come and go between frames. A
close-in inspection costs about a minute, so an object is only queued for one when its
surface position agrees over ``min_observations`` clear views (its box off the image border,
where a cut object's centroid is not its centre, and, when the sun's position is known, the
surface point outside the sun's glint: wave facets there light up in world-fixed places as
long as the glint zone, which moves with the UAV, covers them) taken from UAV positions at
least ``min_baseline_m`` apart (the diagonal of their bounding box), and the RMS scatter
of its surface positions about their mean stays below ``max_spread_ratio`` times the RMS
scatter of the UAV positions: a camera-fixed artefact moves with the UAV (ratio ~ 1), a
world-fixed object does not (ratio ~ its localisation noise over the baseline). RMS
rather than extremes, because one frame that sees a hull half out of view, or only the
halo beside it, must not undo twenty that saw it well.

A boat under way is world-fixed too, but not still: each track also fits its positions
against time (least squares), and when the fit explains most of their scatter with a speed
a boat can have, over the ground and relative to the UAV (a camera-fixed artefact moves
with the UAV), the track is moving: new observations are matched to where it is now, its
scatter is measured about the fitted course, and its candidate carries the velocity so that
the close-in flies to where the object has gone (docs/decisions/0051-track-max-speed-mps.md).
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
    source: str = "site"
    #: running sums for the RMS scatters: of the observed positions and of the UAV positions
    seen_sum: np.ndarray = field(default_factory=lambda: np.zeros(2))
    seen_sq: float = 0.0
    uav_sum: np.ndarray = field(default_factory=lambda: np.zeros(2))
    uav_sq: float = 0.0
    surround_sum: float = 0.0  #: sum of the objects' surround ratios (perception.objects)
    frames_seen: int = 0  #: frames with at least one observation of it
    #: observations that were clear views: the box off the image border and out of the glint
    clear_observations: int = 0
    frames_in_view: int = 0  #: frames in which its position was well inside the view
    seen_frame: int = -1
    #: running sums for the fit of position against time (time from first_s)
    t_sum: float = 0.0
    tt_sum: float = 0.0
    tp_sum: np.ndarray = field(default_factory=lambda: np.zeros(2))
    tu_sum: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: the fitted velocity (2,) when the track is moving (see CandidateBook.motion), else None
    velocity_mps: np.ndarray | None = None
    track_id: int = -1

    def _times(self) -> tuple[float, float]:
        """The observations' mean time after ``first_s`` (s) and their sum of squared
        deviations from it (s^2)."""
        n = self.observations
        t_mean = self.t_sum / n
        return t_mean, self.tt_sum - n * t_mean * t_mean

    def position_at(self, time_s: float) -> np.ndarray:
        """Where it is at ``time_s``: its mean position, moved along its velocity if moving
        (for at most ``PREDICT_S`` after it was last seen)."""
        if self.velocity_mps is None:
            return self.enu_m
        until = min(time_s, self.last_s + PREDICT_S)
        return self.enu_m + self.velocity_mps * (until - (self.first_s + self._times()[0]))

    def fit(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The least-squares fit of its positions against time, and of the UAV's: velocity
        (2,), the UAV's velocity (2,), the time span (s) and the share of the positions'
        scatter the velocity explains (0-1)."""
        n = self.observations
        t_mean, stt = self._times()
        span = self.last_s - self.first_s
        if n < 3 or stt <= 1e-9:
            return np.zeros(2), np.zeros(2), span, 0.0
        v = (self.tp_sum - t_mean * self.seen_sum) / stt
        vu = (self.tu_sum - t_mean * self.uav_sum) / stt
        scatter = n * self.spread_m**2
        explained = float(v @ v) * stt / scatter if scatter > 1e-12 else 0.0
        return v, vu, span, min(1.0, explained)

    @property
    def persistence(self) -> float:
        """Fraction of the frames that had it well in view that also saw it (1 before any)."""
        if self.frames_in_view <= 0:
            return 1.0
        return min(1.0, self.frames_seen / self.frames_in_view)

    @property
    def surround_ratio(self) -> float:
        """Mean surround ratio of its observations: ~0.5 for a hull on open water, ~1 in glint."""
        return self.surround_sum / self.observations

    @property
    def baseline_m(self) -> float:
        """Diagonal of the box spanned by the UAV positions it was seen from."""
        return float(np.hypot(*(self.uav_max - self.uav_min)))

    @staticmethod
    def _rms(total: np.ndarray, sq: float, n: int) -> float:
        mean = total / n
        return math.sqrt(max(0.0, sq / n - float(mean @ mean)))

    @property
    def spread_m(self) -> float:
        """RMS distance of its observed surface positions from their mean."""
        return self._rms(self.seen_sum, self.seen_sq, self.observations)

    @property
    def course_spread_m(self) -> float:
        """RMS distance of its observed positions from its fitted course when moving (else
        from their mean)."""
        spread = self.spread_m
        if self.velocity_mps is None:
            return spread
        v = self.velocity_mps
        explained = float(v @ v) * self._times()[1] / self.observations
        return math.sqrt(max(0.0, spread * spread - explained))

    @property
    def uav_spread_m(self) -> float:
        """RMS distance of the UAV positions it was seen from, from their mean."""
        return self._rms(self.uav_sum, self.uav_sq, self.observations)


@dataclass
class Candidate:
    """A confirmed object waiting for close-in inspection."""

    enu_m: np.ndarray
    value: float
    seen_time_s: float
    source: str
    observations: int = 1
    surround_ratio: float = 0.0  #: mean over its observations (ObjectTrack.surround_ratio)
    persistence: float = 1.0  #: ObjectTrack.persistence
    retries: int = 0  #: inspections of it already ended by a soft rejection and retried
    #: its velocity over the ground (2,) when its track is moving; ``enu_m`` is then its
    #: position at ``seen_time_s``
    velocity_mps: np.ndarray | None = None
    track_id: int = -1  #: the book's track behind it (-1: none)

    def at(self, time_s: float) -> np.ndarray:
        """Where it is at ``time_s`` (moved along its velocity for at most ``PREDICT_S``)."""
        if self.velocity_mps is None:
            return self.enu_m
        dt = min(max(time_s - self.seen_time_s, 0.0), PREDICT_S)
        return self.enu_m + self.velocity_mps * dt


#: a moving candidate's position is extrapolated for at most this long (s): a boat on a
#: route turns, and one seen long ago is looked for where it was last going
PREDICT_S = 120.0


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
        min_persistence: float = 0.0,
        track_memory_s: float = 600.0,
        strong_observations: int = 0,
        strong_persistence: float = 0.9,
        max_speed_mps: float = 0.0,
        min_speed_mps: float = 0.25,
        min_motion_span_s: float = 3.0,
        min_explained: float = 0.5,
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
        if not (0.0 <= min_persistence <= 1.0):
            raise ValueError(f"min_persistence must be in [0, 1], got {min_persistence!r}")
        self.min_persistence = float(min_persistence)
        if not (math.isfinite(track_memory_s) and track_memory_s >= 0):
            raise ValueError(f"track_memory_s must be a finite number >= 0, got {track_memory_s!r}")
        self.track_memory_s = float(track_memory_s)
        if strong_observations < 0:
            raise ValueError(f"strong_observations must be >= 0, got {strong_observations!r}")
        if not (0.0 <= strong_persistence <= 1.0):
            raise ValueError(f"strong_persistence must be in [0, 1], got {strong_persistence!r}")
        #: a track seen in this many frames (clear or not) with at least strong_persistence
        #: needs no clear view (0: off)
        self.strong_observations = int(strong_observations)
        self.strong_persistence = float(strong_persistence)
        for name, v in (
            ("max_speed_mps", max_speed_mps),
            ("min_speed_mps", min_speed_mps),
            ("min_motion_span_s", min_motion_span_s),
        ):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not (0.0 <= min_explained <= 1.0):
            raise ValueError(f"min_explained must be in [0, 1], got {min_explained!r}")
        #: tracks move when their fit shows a speed in [min_speed_mps, max_speed_mps], over
        #: the ground and relative to the UAV, over min_motion_span_s, explaining at least
        #: min_explained of their scatter (max_speed_mps 0: every track holds still)
        self.max_speed_mps = float(max_speed_mps)
        self.min_speed_mps = float(min_speed_mps)
        self.min_motion_span_s = float(min_motion_span_s)
        self.min_explained = float(min_explained)
        self._next_id = 0
        self.tracks: list[ObjectTrack] = []
        #: (position, time, memory): a rejection holds for its own memory
        self.rejected: list[tuple[np.ndarray, float, float]] = []
        self.frame = 0  #: frame counter (:meth:`new_frame`)

    def is_rejected(self, time_s: float, enu_m) -> bool:
        """Whether ``enu_m`` (2,) lies within ``reject_radius_m`` of a rejection still held
        at ``time_s`` (each holds for its own memory)."""
        p = np.asarray(enu_m, dtype=np.float64)
        return any(
            time_s - when < memory and math.hypot(*(p - where)) < self.reject_radius_m
            for where, when, memory in self.rejected
        )

    def reject(self, time_s: float, enu_m, *, memory_s: float | None = None) -> None:
        """No more inspections within ``reject_radius_m`` of ``enu_m`` for ``memory_s``.

        ``memory_s`` defaults to ``reject_memory_s`` (a shorter one for soft rejections:
        docs/decisions/0027-soft-reject-memory-s.md); the tracks there are dropped.
        """
        memory = self.reject_memory_s if memory_s is None else float(memory_s)
        if not (math.isfinite(memory) and memory >= 0):
            raise ValueError(f"memory_s must be a finite number >= 0, got {memory_s!r}")
        p = np.asarray(enu_m, dtype=np.float64).copy()
        self.rejected.append((p, time_s, memory))
        self.tracks = [
            tr
            for tr in self.tracks
            if math.hypot(*(tr.position_at(time_s) - p)) >= self.reject_radius_m
        ]

    def new_frame(self) -> None:
        """Start a frame: the observations until the next call belong to one image."""
        self.frame += 1

    def motion(self, track: ObjectTrack) -> np.ndarray | None:
        """``track``'s velocity (2,) if it is moving by the book's test, else None."""
        if self.max_speed_mps <= 0.0:
            return None
        v, vu, span, explained = track.fit()
        speed = math.hypot(*v)
        if (
            span >= self.min_motion_span_s
            and explained >= self.min_explained
            and self.min_speed_mps <= speed <= self.max_speed_mps
            and math.hypot(*(v - vu)) >= self.min_speed_mps
        ):
            return v
        return None

    def mark_in_view(self, in_view, time_s: float | None = None) -> None:
        """Count the frame for every track well inside it: ``in_view`` maps the tracks'
        positions ``(N, 2)`` (at ``time_s`` for moving ones) to N booleans."""
        if not self.tracks:
            return
        where = [tr.enu_m if time_s is None else tr.position_at(time_s) for tr in self.tracks]
        inside = np.asarray(in_view(np.array(where)), dtype=bool)
        for tr, yes in zip(self.tracks, inside, strict=True):
            tr.frames_in_view += int(yes)

    def observe(
        self,
        time_s: float,
        enu_m,
        value: float,
        uav_enu_m,
        source: str,
        *,
        surround_ratio: float = 0.0,
        clear: bool = True,
    ) -> ObjectTrack | None:
        """Add one frame's object at surface position ``enu_m``; its track (None if rejected there).

        ``clear`` is False for a partial view (the box touches the image border) or one where
        the sun's glint can light the sea: it counts towards its track's position, but only
        clear views confirm it.
        """
        p = np.asarray(enu_m, dtype=np.float64)
        if self.is_rejected(time_s, p):
            return None
        uav = np.asarray(uav_enu_m, dtype=np.float64)[:2]
        best, best_d = None, self.merge_radius_m
        for tr in self.tracks:
            d = math.hypot(*(tr.position_at(time_s) - p))
            if d < best_d:
                best, best_d = tr, d
        if best is None:
            best = ObjectTrack(
                enu_m=p.copy(),
                value=float(value),
                first_s=time_s,
                last_s=time_s,
                source=source,
                track_id=self._next_id,
            )
            self._next_id += 1
            self.tracks.append(best)
        else:
            best.observations += 1
            best.enu_m = best.enu_m + (p - best.enu_m) / best.observations
            best.value = max(best.value, float(value))
            best.last_s = time_s
        best.uav_min = np.minimum(best.uav_min, uav)
        best.uav_max = np.maximum(best.uav_max, uav)
        best.surround_sum += float(surround_ratio)
        best.clear_observations += int(bool(clear))
        if best.seen_frame != self.frame:
            best.seen_frame = self.frame
            best.frames_seen += 1
        best.seen_sum = best.seen_sum + p
        best.seen_sq += float(p @ p)
        best.uav_sum = best.uav_sum + uav
        best.uav_sq += float(uav @ uav)
        dt = time_s - best.first_s
        best.t_sum += dt
        best.tt_sum += dt * dt
        best.tp_sum = best.tp_sum + dt * p
        best.tu_sum = best.tu_sum + dt * uav
        best.velocity_mps = self.motion(best)
        return best

    def expire(self, time_s: float) -> None:
        """Forget unconfirmed tracks not seen for ``track_timeout_s``; a track with at least
        ``min_observations`` clear views is kept for ``track_memory_s``, so that a later pass
        can add the baseline one pass lacked (a hull seen well from one hover)."""
        self.tracks = [
            tr
            for tr in self.tracks
            if time_s - tr.last_s <= self.track_timeout_s
            or self.confirmed(tr)
            or (
                tr.clear_observations >= self.min_observations
                and time_s - tr.last_s <= self.track_memory_s
            )
        ]

    def confirmed(self, track: ObjectTrack) -> bool:
        """Whether ``track`` is confirmed: ``min_observations`` clear views, a baseline of
        ``min_baseline_m``, a spread within ``max_spread_ratio`` of the UAV's, persistence.

        With ``strong_observations`` > 0, as many views (clear or not) at
        ``strong_persistence`` stand in for the clear ones (an experiment, off by default:
        docs/decisions/0043-confirm-strong-observations.md).
        """
        strong = (
            0 < self.strong_observations <= track.observations
            and track.persistence >= self.strong_persistence
        )
        return (
            (track.clear_observations >= self.min_observations or strong)
            and track.baseline_m >= self.min_baseline_m
            and track.course_spread_m <= self.max_spread_ratio * track.uav_spread_m
            and track.persistence >= self.min_persistence
        )

    def queue(self, time_s: float) -> list[Candidate]:
        """Confirmed, not rejected objects, best value first."""
        out = [
            Candidate(
                tr.position_at(tr.last_s).copy(),
                tr.value,
                tr.last_s,
                tr.source,
                tr.observations,
                tr.surround_ratio,
                tr.persistence,
                velocity_mps=None if tr.velocity_mps is None else tr.velocity_mps.copy(),
                track_id=tr.track_id,
            )
            for tr in self.tracks
            if self.confirmed(tr) and not self.is_rejected(time_s, tr.position_at(time_s))
        ]
        out.sort(key=lambda c: (-c.value, c.enu_m[0], c.enu_m[1]))
        return out

    def take(self, candidate: Candidate) -> None:
        """Remove the track behind ``candidate`` (it is being inspected)."""
        if candidate.track_id >= 0:
            self.tracks = [tr for tr in self.tracks if tr.track_id != candidate.track_id]
            return
        self.tracks = [tr for tr in self.tracks if math.hypot(*(tr.enu_m - candidate.enu_m)) > 1e-9]
