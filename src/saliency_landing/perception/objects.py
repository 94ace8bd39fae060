"""Objects of interest in the saliency map, ranked for close-in inspection (Sec. V-B, eq. 9-11).

S is thresholded (Otsu, or a fraction of its maximum), split into 8-connected
components, and components smaller than ``min_area_px`` (full-image pixels) are dropped.
With a recalled box, S is also thresholded at the higher ``refine_fractions`` of its
maximum: the coarse centre-surround scales spread a halo around a hull on calm water,
and one threshold then returns the halo, several times the hull's size. Of components
nested in one another across thresholds (one inside the other, pixel for pixel), only
the best-valued one by eq. (9) is kept, so the recalled size picks the threshold; disjoint
components never compete, however their boxes overlap.
Each object is valued with eq. (9), using the mean saliency over its own pixels (s-bar
read as in docs/paper-mapping.md) and the box similarity of eq. (10) to the box recalled
for the current altitude; eq. (11) ranks them best first.

S is min-max normalised per frame, so eq. (9) says how an object ranks within its frame,
not whether it stands out at all: on an empty sea the strongest wave crests or glint
streaks still reach values like a real hull's. Each object therefore also carries its
``surround_ratio``: the mean of S in a ring around its box (half the box's longer side
wide, clipped to the image) over the mean of S inside the box. A hull on open water is
an island (ratio well below 1); a streak inside a glint or whitecap field is not (~1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..config import ObjectParams
from .saliency import SaliencyMaps, check_box


def box_similarity(a, b) -> float:
    """Phi of eq. (10): ``min(aw, bw)/max(aw, bw) * min(ah, bh)/max(ah, bh)``.

    ``a`` and ``b`` are boxes ``(x, y, w, h)`` in pixels. 1 for boxes of equal size,
    wherever they are; in (0, 1] otherwise.
    """
    _, _, aw, ah = check_box(a, "a")
    _, _, bw, bh = check_box(b, "b")
    return (min(aw, bw) / max(aw, bw)) * (min(ah, bh) / max(ah, bh))


@dataclass(frozen=True)
class SalientObject:
    """A connected component of the thresholded saliency map, in full-image pixels."""

    box_px: tuple[int, int, int, int]  #: (x, y, w, h), clipped to the image
    centroid_px: tuple[float, float]  #: centroid of the component's pixels
    area_px: int  #: component area in full-image pixels
    mean_saliency: float  #: s-bar of eq. (9): mean S over the component's pixels
    box_similarity: float  #: Phi of eq. (10) to the recalled box (0 without one)
    value: float  #: v(o) of eq. (9)
    #: mean S in the ring around the box over mean S inside it (see the module docstring)
    surround_ratio: float = 0.0


def _box_sum(integral: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> float:
    """Sum of the map over ``[y0, y1) x [x0, x1)`` from its ``cv2.integral``."""
    return float(integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0])


def surround_ratio(integral: np.ndarray, box_map: tuple[int, int, int, int]) -> float:
    """Mean of the map in the ring around ``box_map`` (map pixels) over its mean inside the box.

    The ring is ``max(w, h) // 2 + 1`` map pixels wide, clipped to the map; ``inf`` when
    the box is flat zero, 0 when the ring is empty (the box fills the map).
    """
    u, v, w, h = box_map
    mh, mw = integral.shape[0] - 1, integral.shape[1] - 1
    inner = _box_sum(integral, u, v, u + w, v + h)
    m = max(w, h) // 2 + 1
    x0, y0, x1, y1 = max(0, u - m), max(0, v - m), min(mw, u + w + m), min(mh, v + h + m)
    ring_area = (x1 - x0) * (y1 - y0) - w * h
    if ring_area <= 0:
        return 0.0
    ring = _box_sum(integral, x0, y0, x1, y1) - inner
    if inner <= 0:
        return math.inf
    return (ring / ring_area) / (inner / (w * h))


def saliency_threshold(saliency: np.ndarray, params: ObjectParams) -> float:
    """The threshold on S in [0, 1]: Otsu's, or ``threshold_fraction * max(S)``."""
    if params.threshold == "fraction":
        return params.threshold_fraction * float(saliency.max())
    s8 = np.clip(saliency * 255.0 + 0.5, 0, 255).astype(np.uint8)
    t, _ = cv2.threshold(s8, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return float(t) / 255.0


def find_objects(
    maps: SaliencyMaps, *, recalled_box_px=None, params: ObjectParams | None = None
) -> list[SalientObject]:
    """Objects of interest O(t) of ``maps.saliency``, ranked by v(o) (eq. 9-11), best first.

    ``recalled_box_px``: the box b-hat recalled for the current altitude (full-image
    pixels), or None, in which case Phi = 0 and objects rank by mean saliency alone.
    Boxes, centroids and areas are in full-image pixels. An empty list when S is flat.
    """
    if not isinstance(maps, SaliencyMaps):
        raise ValueError(f"maps must be SaliencyMaps, got {type(maps).__name__}")
    p = params or ObjectParams()
    recalled = None if recalled_box_px is None else check_box(recalled_box_px, "recalled_box_px")
    s = maps.saliency
    if float(s.max()) - float(s.min()) <= 1e-6:
        return []
    base = saliency_threshold(s, p)
    thresholds = [base]
    if recalled is not None and p.refine_fractions:
        peak = float(s.max())
        thresholds += sorted({f * peak for f in p.refine_fractions if f * peak > base})
    integral = cv2.integral(s, sdepth=cv2.CV_64F)
    rows: list[tuple] = []
    parent_labels = None
    paths: dict[int, tuple[int, ...]] = {}
    for t in thresholds:
        level_rows, labels, level_paths = _components(s, t, maps, recalled, p, parent_labels, paths)
        rows += level_rows
        parent_labels, paths = labels, level_paths
    if len(thresholds) > 1 and rows:
        # Components of several thresholds nest (S > t2 lies inside S > t1): of each chain of
        # nested components only the best-valued one stands; disjoint ones never compete.
        rows.sort(key=lambda r: r[5], reverse=True)
        kept, kept_paths, kept_prefixes = [], set(), set()
        for r in rows:
            path = r[7]
            if path in kept_prefixes or any(path[:i] in kept_paths for i in range(1, len(path))):
                continue  # a kept component lies inside it, or it lies inside a kept one
            kept.append(r)
            kept_paths.add(path)
            kept_prefixes.update(path[:i] for i in range(1, len(path) + 1))
        rows = kept
    objects = [
        SalientObject(
            box_px=box,
            centroid_px=centroid,
            area_px=area_px,
            mean_saliency=mean_s,
            box_similarity=phi,
            value=value,
            surround_ratio=surround_ratio(integral, box_map),
        )
        for box, centroid, area_px, mean_s, phi, value, box_map, _ in rows
    ]
    objects.sort(key=lambda o: o.value, reverse=True)
    return objects


def _components(s, t, maps, recalled, p, parent_labels, parent_paths):
    """The objects of ``S > t`` as rows ``(box, centroid, area, mean S, Phi, value, map box,
    path)``, with the label image and each label's path: the labels of the components that
    hold it at the lower thresholds, then its own."""
    mask = (s > t).astype(np.uint8)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if parent_labels is None:
        paths = {k: (k,) for k in range(1, n)}
    else:
        # every pixel of a component at a higher threshold lies in one component below it
        parent = np.zeros(n, np.int64)
        inside = mask.astype(bool)
        parent[labels[inside]] = parent_labels[inside]
        paths = {k: parent_paths[int(parent[k])] + (k,) for k in range(1, n)}
    scale = maps.scale
    H, W = maps.image_shape
    area_scale = scale * scale
    keep = np.flatnonzero(stats[:, 4] * area_scale >= p.min_area_px)
    keep = keep[keep > 0]
    if keep.size == 0:
        return [], labels, paths
    # Mean saliency per label in one pass.
    sums = np.bincount(labels.ravel(), weights=s.ravel().astype(np.float64), minlength=n)
    st = stats[keep].astype(np.int64)
    half = scale // 2
    # box_from_map, clipped to the image
    x0 = scale * st[:, 0] - half
    y0 = scale * st[:, 1] - half
    x1 = np.minimum(W, x0 + scale * st[:, 2])
    y1 = np.minimum(H, y0 + scale * st[:, 3])
    x0, y0 = np.maximum(0, x0), np.maximum(0, y0)
    bw, bh = x1 - x0, y1 - y0
    mean_s = sums[keep] / st[:, 4]
    if recalled is not None:
        rw, rh = float(recalled[2]), float(recalled[3])
        phi = (np.minimum(bw, rw) / np.maximum(bw, rw)) * (np.minimum(bh, rh) / np.maximum(bh, rh))
    else:
        phi = np.zeros(len(keep))
    value = p.alpha_s * mean_s + (1.0 - p.alpha_s) * phi
    cents = centroids[keep] * scale
    rows = [
        (
            (int(x0[i]), int(y0[i]), int(bw[i]), int(bh[i])),
            (float(cents[i, 0]), float(cents[i, 1])),
            int(st[i, 4] * area_scale),
            float(mean_s[i]),
            float(phi[i]),
            float(value[i]),
            tuple(int(v) for v in st[i, :4]),
            paths[int(keep[i])],
        )
        for i in range(len(keep))
    ]
    return rows, labels, paths
