"""Motion blur of the downward frame along the ground's image velocity over the shutter.

The streak is ``-(R_cam[:2, :2] v) f / z`` times the shutter time: the image velocity of
the ground ``z`` metres below a camera moving at ``v``. The surface is blurred layer by
layer before the layers are multiplied (blur(colour detail) = blur(colour) blur(detail)
where the colour is even along the streak, as the smooth half-resolution layer is); the
bodies are drawn on the sharp surface and blurred with it, around them only.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .raster import Scratch


class MotionBlur:
    """Blur plans and the blurring of a nadir frame of ``size`` (w, h) px, focal ``focal_px``,
    with ``shutter_s`` the exposure time at exposure 1."""

    def __init__(self, size, focal_px: float, shutter_s: float, scratch: Scratch):
        self._size = size
        self._focal = focal_px
        self.shutter_s = shutter_s
        self._scratch = scratch

    def streak(self, vel: np.ndarray, s: float, c: float, cz: float, exposure: float):
        """The streak in the image (x, y pixels) over the shutter time, moving at ``vel``
        (ENU m/s) ``cz`` metres above the datum with the yaw's sine and cosine ``s``, ``c``;
        None when it is shorter than half a pixel (or the UAV is still)."""
        vx, vy = vel[:2].tolist()
        if not (vx or vy):
            return None
        # -(R_cam[:2, :2] @ v) f / z: the ground's image velocity.
        shutter = self.shutter_s * exposure
        v_img = np.array([-(s * vx - c * vy), c * vx + s * vy]) * (self._focal / cz)
        if math.hypot(*v_img.tolist()) * shutter < 0.5:
            return None
        return v_img * shutter

    def body_region(self, visible, half: int):
        """With a blur kernel of ``half`` pixels a side: the regions (x0, y0, x1, y1) that the
        blur of the visible bodies writes (their box grown by ``half``) and reads (grown by
        ``half`` again), clipped to the image; None if no body is drawn in it."""
        if not visible:
            return None
        W, H = self._size
        xs, ys = [], []
        for _, _, points, px in visible:
            drawn = px[: len(points.local) + points.n_out]  # all but the shadow's outline
            xs += (float(drawn[:, 0].min()), float(drawn[:, 0].max()))
            ys += (float(drawn[:, 1].min()), float(drawn[:, 1].max()))
        # Two pixels out: the anti-aliased edges (and the sprites' warps) stay inside.
        bx0, by0 = math.floor(min(xs)) - 2, math.floor(min(ys)) - 2
        bx1, by1 = math.ceil(max(xs)) + 3, math.ceil(max(ys)) + 3
        out = (max(0, bx0 - half), max(0, by0 - half), min(W, bx1 + half), min(H, by1 + half))
        if out[2] <= out[0] or out[3] <= out[1]:
            return None
        grown = (bx0 - 2 * half, by0 - 2 * half, bx1 + 2 * half, by1 + 2 * half)
        return out, (max(0, grown[0]), max(0, grown[1]), min(W, grown[2]), min(H, grown[3]))

    def sharp_canvas(self, sharp, region) -> np.ndarray:
        """A full-frame buffer holding the sharp surface (``sharp``: the half-resolution
        colour and the fine layer, unblurred) over the read region of ``region``
        (:meth:`body_region`), the same as the unblurred frame's there. Elsewhere it is
        stale: the bodies are drawn inside their box only."""
        W, H = self._size
        x0, y0, x1, y1 = region[1]
        colour, detail = sharp
        buf = self._scratch
        h, w = y1 - y0, x1 - x0
        # The colour layer upsampled (half pixel j is full pixel 2j, by the same exact affine
        # as the whole frame's) times the fine layer.
        up = np.array([[0.5, 0.0, 0.5 * x0], [0.0, 0.5, 0.5 * y0]])
        colour = cv2.warpAffine(
            colour, up, (w, h), dst=buf.get("sc3", (h, w, 3)),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        detail3 = cv2.cvtColor(
            detail[y0:y1, x0:x1], cv2.COLOR_GRAY2BGR, dst=buf.get("sd3", (h, w, 3))
        )
        canvas = buf.get("sharp", (H, W, 3))
        cv2.multiply(colour, detail3, dst=canvas[y0:y1, x0:x1], scale=1 / 128)
        return canvas

    def blur_bodies(self, frame, canvas, region, kernel) -> None:
        """Blur the bodies drawn on the sharp ``canvas`` into ``frame``: ``region``, the
        regions that the blur writes and reads (:meth:`body_region`). The read region's
        edges are reflected (as the image's are for the whole frame): inside the image,
        that reaches only pixels beyond the written region, within the kernel's half."""
        (ox0, oy0, ox1, oy1), (x0, y0, x1, y1) = region
        h, w = y1 - y0, x1 - x0
        blurred = cv2.filter2D(
            canvas[y0:y1, x0:x1], -1, kernel, dst=self._scratch.get("sb", (h, w, 3)),
            borderType=cv2.BORDER_REFLECT_101 | cv2.BORDER_ISOLATED,
        )  # fmt: skip
        frame[oy0:oy1, ox0:ox1] = blurred[oy0 - y0 : oy1 - y0, ox0 - x0 : ox1 - x0]
