"""CamShift on the background-suppressed saliency map (Sec. V-A and V-C; Bradski 1998).

OpenCV's CamShift sizes its window from the second moments of the mass inside it, so a
saliency floor would inflate the window: the map is first suppressed to
``max(0, S - mean(S))`` (or ``S * [S > tau]``). It is then brought up the pyramid to
``camshift_level`` (the full image by default) because CamShift pads the window by 10 px
a side when it resizes it: on the 160x120 map that is 40 image pixels, enough to merge
the helipad's ASV with a decoy beside it. The target is lost when the window holds
no mass (OpenCV then returns an empty box) or only a weak peak compared with the
frame's; the caller re-initialises with :meth:`SaliencyTracker.init`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..config import TrackerParams
from .saliency import SaliencyMaps, box_from_map, box_to_map, check_box, pyramid_sizes


@dataclass(frozen=True)
class TrackResult:
    """One CamShift step. When ``lost``, box and centre are the last good ones."""

    box_px: tuple[int, int, int, int]  #: (x, y, w, h) full-image pixels
    center_px: tuple[float, float]  #: centre of CamShift's rotated box, full-image pixels
    lost: bool
    reason: str  #: "tracking", or why the target was lost


def suppress_background(saliency: np.ndarray, params: TrackerParams) -> np.ndarray:
    """``max(0, S - mean(S))`` or ``S * [S > tau]`` (float32), the map CamShift follows."""
    if params.suppression == "mean":
        return np.maximum(saliency - np.float32(saliency.mean()), 0.0).astype(np.float32)
    return np.where(saliency > params.suppression_tau, saliency, 0.0).astype(np.float32)


class SaliencyTracker:
    """CamShift on successive saliency maps, with lost-target detection."""

    def __init__(self, params: TrackerParams | None = None):
        if params is None:
            params = TrackerParams()
        if not isinstance(params, TrackerParams):
            raise ValueError(f"params must be a TrackerParams, got {params!r}")
        self.params = params
        self._box: tuple[int, int, int, int] | None = None
        self._center: tuple[float, float] = (math.nan, math.nan)
        #: True until :meth:`init`, and after a loss.
        self.lost = True

    @property
    def box_px(self) -> tuple[int, int, int, int] | None:
        """The current window in full-image pixels (None before :meth:`init`)."""
        return self._box

    def init(self, box_px) -> None:
        """Start (or restart) tracking from the box ``(x, y, w, h)`` in full-image pixels."""
        box = check_box(box_px)
        self._box = box
        self._center = (box[0] + box[2] / 2, box[1] + box[3] / 2)
        self.lost = False

    def update(
        self, maps: SaliencyMaps, *, max_size_px: tuple[float, float] | None = None
    ) -> TrackResult:
        """One CamShift step on ``maps.saliency``; never raises on map content.

        ``max_size_px`` ``(w, h)`` bounds the window: where CamShift's window would grow
        past it (clutter next to the target feeding its second moments), the step is
        redone as a plain mean shift of the previous window, clipped to that size, so the
        window follows the mode without swallowing its neighbourhood.
        """
        if not isinstance(maps, SaliencyMaps):
            raise ValueError(f"maps must be SaliencyMaps, got {type(maps).__name__}")
        if self._box is None or self.lost:
            return self._lost("not initialised" if self._box is None else "lost: init again")
        p = self.params
        prob = suppress_background(maps.saliency, p)
        peak = float(prob.max())
        if peak <= 0.0:
            return self._lost("empty saliency map")
        # CamShift at camshift_level: pixel u of level l sits at image pixel 2**l * u.
        map_level = round(math.log2(maps.scale))
        level = min(p.camshift_level, map_level)
        H, W = maps.image_shape
        sizes = pyramid_sizes(H, W, map_level + 1)
        for lev in range(map_level - 1, level - 1, -1):
            prob = cv2.pyrUp(prob, dstsize=sizes[lev])
        scale = 2**level
        window = box_to_map(self._box, scale, prob.shape)
        criteria = (
            cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT,
            p.max_iterations,
            p.epsilon_px / scale,
        )
        rot, (u, v, w, h) = cv2.CamShift(prob, window, criteria)
        (rcx, rcy), (rw, rh), _ = rot
        if w <= 0 or h <= 0 or rw <= 0 or rh <= 0:
            return self._lost("no mass in the window")
        if max_size_px is not None and (w * scale > max_size_px[0] or h * scale > max_size_px[1]):
            wu, wv, ww, wh = window
            ww = max(1, min(ww, round(max_size_px[0] / scale)))
            wh = max(1, min(wh, round(max_size_px[1] / scale)))
            cx, cy = wu + window[2] / 2, wv + window[3] / 2
            start = (max(0, round(cx - ww / 2)), max(0, round(cy - wh / 2)), ww, wh)
            _, (u, v, w, h) = cv2.meanShift(prob, start, criteria)
            rcx, rcy = u + w / 2, v + h / 2
        inside = prob[v : v + h, u : u + w]
        if inside.size == 0 or float(inside.sum()) < p.min_mass:
            return self._lost("no mass in the window")
        if float(inside.max()) < p.min_peak_fraction * peak:
            return self._lost("window peak below min_peak_fraction of the frame's peak")
        x0, y0, bw, bh = box_from_map((u, v, w, h), scale)
        x1, y1 = min(W, x0 + bw), min(H, y0 + bh)
        x0, y0 = max(0, x0), max(0, y0)
        self._box = (x0, y0, x1 - x0, y1 - y0)
        self._center = (float(rcx) * scale, float(rcy) * scale)
        return TrackResult(self._box, self._center, False, "tracking")

    def _lost(self, reason: str) -> TrackResult:
        self.lost = True
        box = self._box if self._box is not None else (0, 0, 0, 0)
        return TrackResult(box, self._center, True, reason)
