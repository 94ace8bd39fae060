"""The helipad's pattern, the moment detector (eq. 12-13) and the inspection decision (eq. 14-15).

The helipad is a black square of side L with a white ring (outer radius 0.45 L, width
0.05 L) around a white H (bars 0.10 L wide and 0.50 L tall centred at x = +-0.17 L,
crossbar 0.10 L tall). :func:`helipad_pattern` is the single definition of that
geometry: the simulator draws it and the detector's reference moments come from it.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Geometry in units of the helipad's side L (centre at 0, x right, y down).
RING_OUTER = 0.45
RING_WIDTH = 0.05
BAR_WIDTH = 0.10
BAR_HEIGHT = 0.50
BAR_OFFSET = 0.17
CROSS_HEIGHT = 0.10


def helipad_pattern(size_px: int, *, supersample: int = 4) -> np.ndarray:
    """The helipad seen straight from above, ``size_px x size_px`` ``uint8`` (0 black, 255 white).

    Drawn at ``supersample`` times the size and area-averaged, so edges are anti-aliased.
    """
    if not (isinstance(size_px, int | np.integer) and size_px >= 4):
        raise ValueError(f"size_px must be an integer >= 4, got {size_px!r}")
    n = int(size_px) * supersample
    img = np.zeros((n, n), np.uint8)
    c = (n - 1) / 2
    shift = 4
    k = 1 << shift

    def px(v: float) -> int:
        return round(v * n * k)

    centre = (round(c * k), round(c * k))
    ring_r = RING_OUTER - RING_WIDTH / 2
    cv2.circle(
        img,
        centre,
        px(ring_r),
        255,
        thickness=max(1, round(RING_WIDTH * n)),
        lineType=cv2.LINE_AA,
        shift=shift,
    )
    for sx in (-1, 1):
        x0 = c + (sx * BAR_OFFSET - BAR_WIDTH / 2) * n
        x1 = c + (sx * BAR_OFFSET + BAR_WIDTH / 2) * n
        y0, y1 = c - BAR_HEIGHT / 2 * n, c + BAR_HEIGHT / 2 * n
        cv2.rectangle(img, (round(x0), round(y0)), (round(x1), round(y1)), 255, thickness=-1)
    x0, x1 = c - BAR_OFFSET * n, c + BAR_OFFSET * n
    y0, y1 = c - CROSS_HEIGHT / 2 * n, c + CROSS_HEIGHT / 2 * n
    cv2.rectangle(img, (round(x0), round(y0)), (round(x1), round(y1)), 255, thickness=-1)
    if supersample > 1:
        img = cv2.resize(img, (int(size_px), int(size_px)), interpolation=cv2.INTER_AREA)
    return img
