"""The helipad detector: Hough circles and Hu moments (eq. 12-13), the inspection decision
(eq. 14-15).

The reference model is a :class:`~.helipad_template.HelipadTemplate` (re-exported here with
:func:`helipad_pattern`, :func:`hu_log_moments` and :func:`template_from_params`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import PinholeCamera, check_altitude
from ..config import HelipadParams
from .helipad_template import (
    HelipadTemplate,
    helipad_pattern,
    hu_log_moments,
    otsu_threshold,
    template_from_params,
)
from .saliency import check_bgr_image

__all__ = [
    "HelipadDetection",
    "HelipadDetector",
    "HelipadTemplate",
    "InspectionDecision",
    "InspectionVerdict",
    "helipad_pattern",
    "hu_log_moments",
    "template_from_params",
]

# --------------------------------------------------------------------------- moment detector


@dataclass(frozen=True)
class HelipadDetection:
    """An accepted circle q(t) of eq. (13): centre and ring radius (full-image px) and d_q."""

    center_px: tuple[float, float]
    radius_px: float  #: outer radius of the ring
    dissimilarity: float  #: eq. (12) between the symbol's log-Hu moments and the template's
    ring_outer: float | None = None  #: the template's ring outer radius / side (None: unknown)

    @property
    def side_px(self) -> float | None:
        """Side of the pad's square, px (None without ``ring_outer``)."""
        return None if self.ring_outer is None else self.radius_px / self.ring_outer


@dataclass(frozen=True)
class _Inspection:
    center_px: tuple[float, float]
    ring_radius_px: float
    dissimilarity: float


class HelipadDetector:
    """Hough circles + Hu moments (Sec. V-C, eq. 12-13) for a nadir pinhole camera.

    Every reference value comes from ``template`` (default: ``params.template``'s image,
    or the built-in pad). For each frame:

    1. ``HoughCircles`` with radii in ``gamma (1 +- delta)``, ``gamma = f r / a``,
       ``r = template.ring_outer_m``, on the pyramid level where gamma is nearest
       ``hough_target_radius_px``.
    2. Per strongest circle (``max_candidates``), at full resolution (inverted for a dark
       pad), at Hough's radius (with ``template.at_scale``, while no circle has passed,
       a circle that fails there is retried at gamma when they differ by over half the
       ring's width): the ring's centre line (brightest annulus near that radius), then
       the interior disk (``interior_fraction`` of it, inside the template's ring)
       binarised by Otsu; its bright centroid becomes the centre (iterated, sub-pixel
       for a symmetric symbol).
    3. Eq. (12): the symbol's log-scaled Hu moments against the template's (with
       ``template.at_scale``, the nearer of the full-resolution and the at-scale ones,
       :meth:`HelipadTemplate.symbol_at`).
    4. Structural checks: contrast (``min_contrast``), the ring brighter than the
       template's gap band (``min_ring_contrast``), the centroid near the circle's centre
       (``max_center_shift``), the fill near the template's (``fill_tolerance``; at the
       frame's scale with ``template.at_scale``).
    5. Eq. (13): the candidate with the smallest d_c < ``params.xi`` wins.
    """

    def __init__(
        self,
        camera: PinholeCamera,
        params: HelipadParams | None = None,
        template: HelipadTemplate | None = None,
    ):
        if params is None:
            params = HelipadParams()
        if not isinstance(params, HelipadParams):
            raise ValueError(f"params must be a HelipadParams, got {params!r}")
        focal = getattr(camera, "focal_px", None)
        if not isinstance(focal, float) or not math.isfinite(focal) or focal <= 0:
            raise ValueError(f"camera must be a PinholeCamera with focal_px > 0, got {camera!r}")
        if template is None:
            template = template_from_params(params)
        if not isinstance(template, HelipadTemplate):
            raise ValueError(f"template must be a HelipadTemplate or None, got {template!r}")
        self.camera = camera
        self.params = params
        #: The reference model (Sec. V-C): ring geometry, symbol, size.
        self.template = template
        #: The interior disk's radius / the ring's centre line (inside the template's ring).
        self.interior_fraction = min(params.interior_fraction, template.interior_limit)
        raw, logm, fill = template.reference(self.interior_fraction, params.hu_floor)
        #: h_r: raw Hu moments of the template's symbol (inside the ring), eq. (12).
        self.reference_moments = raw
        #: The log-scaled reference that eq. (12) compares against.
        self.reference_log_moments = logm
        #: Fraction of the interior disk that the symbol covers.
        self.reference_fill = fill
        self._fills: dict[int, tuple[float, float]] = {}  # appearance_at by 1/4 px of radius
        self._symbols: dict[int, tuple[np.ndarray, float]] = {}  # symbol_at by 1/4 px

    @property
    def threshold(self) -> float:
        """Xi of eq. (13): a circle is accepted only with a dissimilarity below it."""
        return self.params.xi

    def expected_radius_px(self, altitude_m: float) -> float:
        """gamma = f r / a, r = ``template.ring_outer_m``: the ring's outer radius in px."""
        radius_m = self.template.ring_outer_m
        return self.camera.focal_px * radius_m / check_altitude(altitude_m)

    def circles(self, grey: np.ndarray, altitude_m: float) -> list[tuple[float, float, float]]:
        """Hough circles ``(x, y, r)`` in full-image px, radii in gamma (1 +- delta), best first."""
        p = self.params
        gamma = self.expected_radius_px(altitude_m)
        level = max(0, round(math.log2(gamma / p.hough_target_radius_px)))
        img = grey
        for _ in range(level):
            img = cv2.pyrDown(img)
        if min(img.shape[:2]) < 8:
            return []
        k = 2**level
        g = gamma / k
        rmin = max(2, math.floor(g * (1 - p.delta)))
        rmax = max(rmin + 1, math.ceil(g * (1 + p.delta)))
        img = cv2.GaussianBlur(img, (5, 5), 1.0)
        if p.hough_method == "gradient":
            method, dp = cv2.HOUGH_GRADIENT, 1.0
        else:
            method, dp = cv2.HOUGH_GRADIENT_ALT, 1.5
        found = cv2.HoughCircles(
            img,
            method,
            dp,
            float(rmin),
            param1=p.hough_param1,
            param2=p.hough_param2,
            minRadius=rmin,
            maxRadius=rmax,
        )
        if found is None:
            return []
        # Pixel u of pyramid level l sits at full-image pixel 2**l * u.
        return [
            (float(x) * k, float(y) * k, float(r) * k)
            for x, y, r in found.reshape(-1, 3)[: p.max_candidates]
        ]

    def detect(self, image, altitude_m: float) -> HelipadDetection | None:
        """The helipad in an ``HxWx3 uint8`` BGR frame taken from ``altitude_m`` metres, or None.

        Implements eq. (12)-(13); returns the accepted circle q(t) with d_q, or ``None``
        when no circle passes (never raises on image content).
        """
        img = check_bgr_image(image)
        alt = check_altitude(altitude_m)
        grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        best: _Inspection | None = None
        xi = self.threshold
        tpl = self.template
        gamma = self.expected_radius_px(alt)
        off = 0.5 * tpl.ring_width / tpl.ring_outer * gamma if tpl.at_scale else None
        for x, y, r in self.circles(grey, alt):
            found = self._inspect(grey, x, y, r, reseed=tpl.at_scale)
            if found is not None and found.dissimilarity >= xi:
                found = None
            if found is None and best is None and off is not None and abs(r - gamma) > off:
                found = self._inspect(grey, x, y, gamma)  # Hough's radius off the ring
                if found is not None and found.dissimilarity >= xi:
                    found = None
            if found is not None and (best is None or found.dissimilarity < best.dissimilarity):
                best = found
        if best is None:
            return None
        outer = best.ring_radius_px * tpl.ring_outer / tpl.ring_mid
        return HelipadDetection(
            center_px=best.center_px,
            radius_px=float(outer),
            dissimilarity=best.dissimilarity,
            ring_outer=tpl.ring_outer,
        )

    def _reference_at(self, disk_px: float) -> tuple[float, float]:
        """The template's fill and ring-over-gap factor for an interior disk of ``disk_px`` px
        radius (:meth:`HelipadTemplate.appearance_at`; the full-resolution fill and 1.0
        without ``template.at_scale``, whose fill :meth:`_symbol_at` then replaces)."""
        if not self.template.at_scale:
            return self.reference_fill, 1.0
        key = round(4 * disk_px)
        found = self._fills.get(key)
        if found is None:
            found = self.template.appearance_at(self.interior_fraction, key / 4)
            self._fills[key] = found
        return found

    def _symbol_at(self, disk_px: float) -> tuple[np.ndarray, float]:
        """The template's symbol at the frame's scale (:meth:`HelipadTemplate.symbol_at`),
        cached by 1/4 px of the interior disk's radius."""
        key = round(4 * disk_px)
        found = self._symbols.get(key)
        if found is None:
            found = self.template.symbol_at(self.interior_fraction, key / 4, self.params.hu_floor)
            self._symbols[key] = found
        return found

    def _inspect(
        self, grey: np.ndarray, x: float, y: float, r: float, reseed: bool = False
    ) -> _Inspection | None:
        """Steps 2-4 for one Hough circle; None when a check fails (``reseed``: a centroid
        off the circle is inspected once more as the circle's centre)."""
        p = self.params
        H, W = grey.shape
        half = math.ceil(1.15 * r) + 2
        x0, x1 = max(0, math.floor(x) - half), min(W, math.floor(x) + half + 1)
        y0, y1 = max(0, math.floor(y) - half), min(H, math.floor(y) + half + 1)
        if x1 - x0 < 5 or y1 - y0 < 5:
            return None
        patch = cv2.GaussianBlur(grey[y0:y1, x0:x1], (3, 3), 0)
        if not self.template.light:
            patch = 255 - patch  # a dark symbol and ring on a light square
        xs = np.arange(x0, x1, dtype=np.float32)
        ys = np.arange(y0, y1, dtype=np.float32)
        cx, cy = x, y

        def distances(px: float, py: float) -> np.ndarray:
            return np.sqrt((ys[:, None] - py) ** 2 + (xs[None, :] - px) ** 2)

        rr = distances(cx, cy)
        ring_r, _ = _brightest_annulus(patch, rr, r)
        # At the frame's scale the centroid is taken over a disk that the ring cannot enter
        # while the centre is within max_center_shift of Hough's.
        margin = p.max_center_shift * r if self.template.at_scale else 0.0
        for _ in range(4):
            rho = self.interior_fraction * ring_r - margin
            disk = _binarised_disk(patch, rr, (cx, cy), rho, (W, H))
            if disk is None:
                return None  # the H is not fully in view, or too small
            inside, values, t, white = disk
            m = cv2.moments(white.view(np.uint8), binaryImage=True)
            if m["m00"] <= 0:
                return None
            nx, ny = x0 + m["m10"] / m["m00"], y0 + m["m01"] / m["m00"]
            moved = math.hypot(nx - cx, ny - cy)
            cx, cy = nx, ny
            rr = distances(cx, cy)
            if math.hypot(cx - x, cy - y) > p.max_center_shift * r:
                if reseed:  # Hough's centre off the symbol's: once more from the centroid
                    return self._inspect(grey, cx, cy, r, reseed=False)
                return None  # not centred in the circle
            if moved < 0.25:
                break
        ring_r, ring_grey = _brightest_annulus(patch, rr, r)
        if margin > 0:  # the interior disk about the converged centre
            rho = self.interior_fraction * ring_r
            disk = _binarised_disk(patch, rr, (cx, cy), rho, (W, H))
            if disk is None:
                return None
            inside, values, t, white = disk
        bright = values[values > t]
        dark = values[values <= t]
        if bright.size == 0 or dark.size == 0:
            return None
        contrast = float(bright.mean()) - float(dark.mean())
        if contrast < p.min_contrast:
            return None  # a flat interior: a ring without an H, or texture
        lo, hi = self.template.gap_band
        gap = patch[(rr >= lo * ring_r) & (rr <= hi * ring_r)]
        ref_fill, ring_factor = self._reference_at(rho)
        need = p.min_ring_contrast * contrast * ring_factor
        if gap.size == 0 or ring_grey - float(gap.mean()) < need:
            return None  # no bright ring around it
        fill = float(np.count_nonzero(white)) / float(np.count_nonzero(inside))
        refs = [self.reference_log_moments]
        if self.template.at_scale:  # the symbol as seen at the frame's scale
            scale_logm, ref_fill = self._symbol_at(rho)
            refs.append(scale_logm)
        if abs(fill / ref_fill - 1.0) > p.fill_tolerance:
            return None  # not the symbol's share of the interior
        logm = hu_log_moments(white, p.hu_floor)
        d = min(float(np.sqrt(np.sum((logm - ref) ** 2))) for ref in refs)  # nearest, eq. (12)
        return _Inspection(center_px=(float(cx), float(cy)), ring_radius_px=ring_r, dissimilarity=d)


def _brightest_annulus(patch: np.ndarray, rr: np.ndarray, r: float) -> tuple[float, float]:
    """Radius (px) and mean grey of the brightest annulus in [0.7 r, 1.1 r]; ``rr``: each
    pixel's distance (px) from the centre."""
    step = max(0.5, r / 40)
    lo = 0.7 * r
    band = (rr >= lo) & (rr < 1.1 * r)
    idx = ((rr[band] - lo) / step).astype(np.int32)
    counts = np.bincount(idx)
    sums = np.bincount(idx, patch[band].astype(np.float64))
    prof = np.where(counts > 0, sums / np.maximum(counts, 1), -1.0)
    k = int(np.argmax(prof))
    return lo + (k + 0.5) * step, float(prof[k])


def _binarised_disk(patch, rr, centre, rho, size):
    """The disk ``rr <= rho`` (bool mask), its grey values, their Otsu threshold and the
    bright mask; None when the disk leaves the ``size = (W, H)`` frame or has < 16 px."""
    (cx, cy), (W, H) = centre, size
    if cx - rho < 0 or cy - rho < 0 or cx + rho > W - 1 or cy + rho > H - 1:
        return None
    inside = rr <= rho
    values = patch[inside]
    if values.size < 16:
        return None
    t = otsu_threshold(values)
    return inside, values, t, inside & (patch > t)


# --------------------------------------------------------------------------- decision


@dataclass(frozen=True)
class InspectionVerdict:
    """The outcome of eq. (15) at the decision altitude a_l."""

    accepted: bool
    score: float  #: (1 - alpha) s + alpha |D| / frames
    hits: int  #: |D|: frames with an accepted circle since t_d
    frames: int  #: processed frames since t_d
    mean_similarity: float  #: s = 1 - mean(D) / xi (0 when D is empty)
    reason: str


class InspectionDecision:
    """Accumulates D(t) (eq. 14) over phase 2 of a close-in inspection and decides with eq. (15).

    Eq. (15) mixes a dissimilarity with a success ratio; it is read with the similarity
    ``s = 1 - mean(D) / xi``: the helipad is accepted when ``(1 - alpha) s + alpha |D| /
    frames > 0.5`` (and ``|D| / frames >= min_hit_ratio``); an empty D means "absent".
    """

    def __init__(self, params: HelipadParams | None = None):
        if params is None:
            params = HelipadParams()
        if not isinstance(params, HelipadParams):
            raise ValueError(f"params must be a HelipadParams, got {params!r}")
        self.params = params
        self._xi = params.xi
        self.reset()

    def reset(self) -> None:
        """Start phase 2 (t_d): D = {} and no frames (eq. 14)."""
        self._dissimilarities: list[float] = []
        self._frames = 0

    @property
    def frames(self) -> int:
        """Frames processed since :meth:`reset` (t - t_d of eq. 15, in frames)."""
        return self._frames

    @property
    def hits(self) -> int:
        """|D|: frames with an accepted circle since :meth:`reset` (eq. 14)."""
        return len(self._dissimilarities)

    def add(self, detection: HelipadDetection | None) -> None:
        """Record one processed frame: its detection (appended to D) or None (eq. 14)."""
        if detection is not None and not isinstance(detection, HelipadDetection):
            raise ValueError(f"detection must be a HelipadDetection or None, got {detection!r}")
        self._frames += 1
        if detection is not None:
            self._dissimilarities.append(float(detection.dissimilarity))

    def decide(self) -> InspectionVerdict:
        """Eq. (15) over the frames since :meth:`reset`."""
        p = self.params
        frames, hits = self._frames, len(self._dissimilarities)
        if frames == 0:
            return InspectionVerdict(False, 0.0, 0, 0, 0.0, "no frames processed")
        if hits == 0:
            return InspectionVerdict(False, 0.0, 0, frames, 0.0, "no detection (D is empty)")
        mean_d = float(np.mean(self._dissimilarities))
        similarity = max(0.0, 1.0 - mean_d / self._xi)
        ratio = hits / frames
        score = (1.0 - p.alpha) * similarity + p.alpha * ratio
        if ratio < p.min_hit_ratio:
            accepted, reason = False, f"hit ratio {ratio:.2f} < min_hit_ratio {p.min_hit_ratio}"
        elif score > 0.5:
            accepted, reason = True, f"score {score:.3f} > 0.5"
        else:
            accepted, reason = False, f"score {score:.3f} <= 0.5"
        return InspectionVerdict(accepted, float(score), hits, frames, similarity, reason)
