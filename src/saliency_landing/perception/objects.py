"""Objects of interest in the saliency map, ranked for close-in inspection (Sec. V-B, eq. 9-11).

S is thresholded (Otsu, or a fraction of its maximum), split into 8-connected
components, and components smaller than ``min_area_px`` (full-image pixels) are dropped.
Each object is valued with eq. (9), using the mean saliency over its own pixels
(METHOD_NOTES) and the box similarity of eq. (10) to the box recalled for the current
altitude; eq. (11) ranks them best first.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..config import ObjectParams
from .saliency import SaliencyMaps, box_from_map, check_box


def box_similarity(a, b) -> float:
    """Phi of eq. (10): ``min(aw, bw)/max(aw, bw) * min(ah, bh)/max(ah, bh)`` for boxes ``(x, y, w, h)``.

    1 for boxes of equal size, wherever they are; in (0, 1] otherwise.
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
    t = saliency_threshold(s, p)
    mask = (s > t).astype(np.uint8)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    scale = maps.scale
    H, W = maps.image_shape
    area_scale = scale * scale
    # Mean saliency per label in one pass.
    sums = np.bincount(labels.ravel(), weights=s.ravel().astype(np.float64), minlength=n)
    objects: list[SalientObject] = []
    for k in range(1, n):
        u, v, w, h, count = (int(val) for val in stats[k])
        area = count * area_scale
        if area < p.min_area_px:
            continue
        x0, y0, bw, bh = box_from_map((u, v, w, h), scale)
        x1, y1 = min(W, x0 + bw), min(H, y0 + bh)
        x0, y0 = max(0, x0), max(0, y0)
        box = (x0, y0, x1 - x0, y1 - y0)
        mean_s = float(sums[k] / count)
        phi = box_similarity(recalled, box) if recalled is not None else 0.0
        value = p.alpha_s * mean_s + (1.0 - p.alpha_s) * phi
        cx, cy = centroids[k]
        objects.append(
            SalientObject(
                box_px=box,
                centroid_px=(float(cx) * scale, float(cy) * scale),
                area_px=int(area),
                mean_saliency=mean_s,
                box_similarity=float(phi),
                value=float(value),
            )
        )
    objects.sort(key=lambda o: o.value, reverse=True)
    return objects
