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


def _box_sums(integral: np.ndarray, x0, y0, x1, y1) -> np.ndarray:
    """Sums (N,) float64 of the map over ``[y0, y1) x [x0, x1)`` (int arrays (N,)) from its
    ``cv2.integral``."""
    return integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0]


def surround_ratios(integral: np.ndarray, boxes_map) -> np.ndarray:
    """:func:`surround_ratio` of every box of ``boxes_map`` (N, 4) int map pixels: (N,) float64."""
    b = np.asarray(boxes_map, dtype=np.int64).reshape(-1, 4)
    u, v, w, h = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    mh, mw = integral.shape[0] - 1, integral.shape[1] - 1
    inner = _box_sums(integral, u, v, u + w, v + h)
    m = np.maximum(w, h) // 2 + 1
    x0, y0 = np.maximum(0, u - m), np.maximum(0, v - m)
    x1, y1 = np.minimum(mw, u + w + m), np.minimum(mh, v + h + m)
    ring_area = (x1 - x0) * (y1 - y0) - w * h
    ring = _box_sums(integral, x0, y0, x1, y1) - inner
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (ring / ring_area) / (inner / (w * h))
    ratio[inner <= 0] = math.inf
    ratio[ring_area <= 0] = 0.0
    return ratio


def surround_ratio(integral: np.ndarray, box_map: tuple[int, int, int, int]) -> float:
    """Mean of the map in the ring around ``box_map`` (map pixels) over its mean inside the box.

    The ring is ``max(w, h) // 2 + 1`` map pixels wide, clipped to the map; ``inf`` when
    the box is flat zero, 0 when the ring is empty (the box fills the map).
    """
    return float(surround_ratios(integral, [box_map])[0])


def saliency_threshold(saliency: np.ndarray, params: ObjectParams) -> float:
    """The threshold on S in [0, 1]: Otsu's, or ``threshold_fraction * max(S)``."""
    if params.threshold == "fraction":
        return params.threshold_fraction * float(saliency.max())
    s8 = np.clip(saliency * 255.0 + 0.5, 0, 255).astype(np.uint8)
    t, _ = cv2.threshold(s8, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return float(t) / 255.0


_DEFAULT_PARAMS: list[ObjectParams] = []  # ObjectParams(), built on first use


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
    if params is None:
        if not _DEFAULT_PARAMS:
            _DEFAULT_PARAMS.append(ObjectParams())
        params = _DEFAULT_PARAMS[0]
    p = params
    recalled = None if recalled_box_px is None else check_box(recalled_box_px, "recalled_box_px")
    s = maps.saliency
    peak = float(s.max())
    if peak - float(s.min()) <= 1e-6:
        return []
    base = saliency_threshold(s, p)
    thresholds = [base]
    if recalled is not None and p.refine_fractions:
        thresholds += sorted({f * peak for f in p.refine_fractions if f * peak > base})
    rows = _component_rows(s, thresholds, maps, recalled, p)
    if len(thresholds) > 1 and rows:
        rows = _outermost_or_best(rows)
    objects = [
        SalientObject(
            box_px=box,
            centroid_px=centroid,
            area_px=area_px,
            mean_saliency=mean_s,
            box_similarity=phi,
            value=value,
            surround_ratio=ratio,
        )
        for box, centroid, area_px, mean_s, phi, value, _, ratio in rows
    ]
    objects.sort(key=lambda o: o.value, reverse=True)
    return objects


def _outermost_or_best(rows: list[tuple]) -> list[tuple]:
    """Of each chain of nested components (S > t2 lies inside S > t1) the best-valued row
    only; disjoint ones never compete. Rows as :func:`_component_rows`'s, path at 6."""
    rows = sorted(rows, key=lambda r: r[5], reverse=True)
    kept, kept_paths, kept_prefixes = [], set(), set()
    for r in rows:
        path = r[6]
        if path in kept_prefixes or any(path[:i] in kept_paths for i in range(1, len(path))):
            continue  # a kept component lies inside it, or it lies inside a kept one
        kept.append(r)
        kept_paths.add(path)
        kept_prefixes.update(path[:i] for i in range(1, len(path) + 1))
    return kept


def _labelled_levels(s: np.ndarray, thresholds: list[float]):
    """The 8-connected components of ``S > t`` for each of the rising ``thresholds``.

    Labels are numbered across the levels (level k's component j is ``offset_k + j``; the
    ``offset_k`` are background). Returns the flat indices ``pixels`` (P,) of every level's
    pixels in raster order, level by level, their labels ``lab`` (P,), each label's
    ``parent`` (L,): the label of the component holding it one level down (0 at the
    first level), and the count ``L`` of labels.
    """
    pixels, lab, parent_px, child_px = [], [], [], []
    offset, previous, previous_offset = 0, None, 0
    flat = None
    for t in thresholds:
        mask = s > t
        n, labels = cv2.connectedComponents(mask.view(np.uint8), connectivity=8)
        # S > t lies inside the previous level's S > t' (t >= t'): its pixels, in order
        flat = np.flatnonzero(mask) if flat is None else flat[mask.ravel()[flat]]
        level = labels.ravel()[flat] + offset
        if previous is not None:
            # every pixel of a component at a higher threshold lies in one component below it
            child_px.append(level)
            parent_px.append(previous.ravel()[flat] + previous_offset)
        pixels.append(flat)
        lab.append(level)
        previous, previous_offset, offset = labels, offset, offset + n
    parent = np.zeros(offset, np.int64)
    if child_px:
        parent[np.concatenate(child_px)] = np.concatenate(parent_px)
    return np.concatenate(pixels), np.concatenate(lab), parent, offset


def _component_rows(s, thresholds, maps: SaliencyMaps, recalled, p: ObjectParams) -> list[tuple]:
    """The objects of ``S > t`` for each threshold, as rows ``(box, centroid, area, mean S,
    Phi, value, path, surround ratio)``, level by level in label order; a path is the
    labels of the components that hold it at the lower thresholds, then its own.

    Only components of at least ``min_area_px`` are kept: a component's parent is at
    least as large, so every kept one's parent is kept.
    """
    pixels, lab, parent, n = _labelled_levels(s, thresholds)
    scale = maps.scale
    area_scale = scale * scale
    area = np.bincount(lab, minlength=n)
    keep = np.flatnonzero(area * area_scale >= p.min_area_px)  # backgrounds have no area
    if keep.size == 0:
        return []
    keys = keep.tolist()
    paths: dict[int, tuple[int, ...]] = {0: ()}
    for k, q in zip(keys, parent[keep].tolist(), strict=True):
        paths[k] = paths[q] + (k,)
    st, centroids = _label_stats(pixels, lab, area, s.shape[1], keep)
    sums = np.bincount(lab, weights=s.ravel()[pixels].astype(np.float64), minlength=n)
    H, W = maps.image_shape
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
    integral = cv2.integral(s, sdepth=cv2.CV_64F)
    return list(
        zip(
            map(tuple, np.stack([x0, y0, bw, bh], axis=1).tolist()),
            map(tuple, (centroids * scale).tolist()),
            (st[:, 4] * area_scale).tolist(),
            mean_s.tolist(),
            phi.tolist(),
            value.tolist(),
            [paths[k] for k in keys],
            surround_ratios(integral, st[:, :4]).tolist(),
            strict=True,
        )
    )


_NO_ROW = np.iinfo(np.int64).max


def _label_stats(pixels, lab, area, width: int, keep) -> tuple[np.ndarray, np.ndarray]:
    """OpenCV's component statistics of the labels ``keep`` (K,): ``(left, top, width,
    height, area)`` (K, 5) int64 and centroids ``(x, y)`` (K, 2) float64, map pixels.

    ``pixels`` (P,) are the flat indices of the labelled pixels, ``lab`` (P,) their labels,
    ``area`` (n,) each label's pixel count and ``width`` the map's width. A centroid is the
    exact integer sum of its pixels' coordinates over the area, as OpenCV computes it.
    """
    n = area.size
    y, x = np.divmod(pixels, width)
    x0 = np.full(n, width, np.int64)
    y0 = np.full(n, _NO_ROW, np.int64)
    x1 = np.full(n, -1, np.int64)
    y1 = np.full(n, -1, np.int64)
    np.minimum.at(x0, lab, x)
    np.minimum.at(y0, lab, y)
    np.maximum.at(x1, lab, x)
    np.maximum.at(y1, lab, y)
    sx = np.bincount(lab, weights=x, minlength=n)
    sy = np.bincount(lab, weights=y, minlength=n)
    a = area[keep]
    st = np.stack([x0[keep], y0[keep], x1[keep] - x0[keep] + 1, y1[keep] - y0[keep] + 1, a], 1)
    return st, np.stack([sx[keep] / a, sy[keep] / a], axis=1)
