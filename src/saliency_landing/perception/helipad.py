"""The helipad's pattern, the moment detector (eq. 12-13) and the inspection decision (eq. 14-15).

The helipad is a black square of side L with a white ring (outer radius 0.45 L, width
0.05 L) around a white H (bars 0.10 L wide and 0.50 L tall centred at x = +-0.17 L,
crossbar 0.10 L tall). The constants below are the single definition of that geometry:
:func:`helipad_pattern` draws it (for the simulator and the detector's reference moments)
and the ring's outer radius r of gamma = f r / a is ``RING_OUTER * HelipadParams.size_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import PinholeCamera, check_altitude
from ..config import HelipadParams
from .saliency import check_bgr_image

#: Geometry in units of the helipad's side L (centre at 0, x right, y down).
RING_OUTER = 0.45  #: outer radius of the white ring
RING_WIDTH = 0.05  #: radial width of the ring
BAR_WIDTH = 0.10  #: width of each of the H's two vertical bars
BAR_HEIGHT = 0.50  #: height of the bars
BAR_OFFSET = 0.17  #: x of the bars' centre lines, +-
CROSS_HEIGHT = 0.10  #: height of the crossbar, which spans the bars' centre lines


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


# --------------------------------------------------------------------------- moment detector


def hu_log_moments(binary: np.ndarray, floor: float = 1e-4) -> np.ndarray:
    """``m_i = -log10(max(|h_i|, floor))`` of the 7 Hu moments of a binary image (eq. 12).

    ``binary``: 2-D array, non-zero = foreground. Returns float64 ``(7,)``; an empty image
    gives the floor's value everywhere.
    """
    hu = cv2.HuMoments(cv2.moments(np.asarray(binary, np.uint8), binaryImage=True)).ravel()
    return -np.log10(np.maximum(np.abs(hu), floor))


def _ring_radius_px(size_px: float) -> float:
    """Radius of the ring's centre line for a helipad of side ``size_px``."""
    return (RING_OUTER - RING_WIDTH / 2) * size_px


def _otsu(values: np.ndarray) -> float:
    t, _ = cv2.threshold(values.reshape(-1, 1), 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return float(t)


@dataclass(frozen=True)
class HelipadDetection:
    """An accepted circle q(t) of eq. (13): centre and ring radius (full-image px) and d_q."""

    center_px: tuple[float, float]
    radius_px: float  #: outer radius of the white ring
    dissimilarity: float  #: eq. (12) between the H's log-Hu moments and the template's


@dataclass(frozen=True)
class _Inspection:
    center_px: tuple[float, float]
    ring_radius_px: float
    dissimilarity: float


class HelipadDetector:
    """Hough circles + Hu moments (Sec. V-C, eq. 12-13) for a nadir pinhole camera.

    For each frame:

    1. ``HoughCircles`` restricted to radii ``[gamma(1-delta), gamma(1+delta)]``,
       ``gamma = f r / a``, on the pyramid level where gamma is nearest
       ``hough_target_radius_px`` (so a 4 m frame costs as little as a 15 m one).
    2. For each of the ``max_candidates`` strongest circles, at full resolution: the
       ring's radius from the radial grey profile (the brightest annulus), then the
       disk of ``interior_fraction`` of that radius is binarised (Otsu after a 3x3
       blur) and its white centroid becomes the centre (iterated; the H is centrally
       symmetric, so this is sub-pixel and undoes Hough's centre error).
    3. The log-scaled Hu moments of that binary H (``hu_floor``) are compared with the
       template's, rendered offline from :func:`helipad_pattern`: eq. (12).
    4. Structural checks reject look-alikes the moments alone cannot: the binarised
       region must have contrast (``min_contrast``, so a ring without an H fails), a
       bright ring must surround it (``min_ring_contrast``, so buoys fail), its centroid
       must be near the circle's centre (``max_center_shift``) and its area fraction
       near the template's (``fill_tolerance``).
    5. Eq. (13): the candidate with the smallest d_c < ``params.xi`` wins.
    """

    def __init__(self, camera: PinholeCamera, params: HelipadParams | None = None):
        if params is None:
            params = HelipadParams()
        if not isinstance(params, HelipadParams):
            raise ValueError(f"params must be a HelipadParams, got {params!r}")
        focal = getattr(camera, "focal_px", None)
        if not isinstance(focal, float) or not math.isfinite(focal) or focal <= 0:
            raise ValueError(f"camera must be a PinholeCamera with focal_px > 0, got {camera!r}")
        self.camera = camera
        self.params = params
        n = 256
        binary = helipad_pattern(n) >= 128
        c = (n - 1) / 2
        rho = params.interior_fraction * _ring_radius_px(n)
        grid = np.arange(n) - c
        disk = grid[None, :] ** 2 + grid[:, None] ** 2 <= rho * rho
        h = binary & disk
        #: h_r: raw Hu moments of the template's H (inside the ring), eq. (12).
        self.reference_moments = cv2.HuMoments(
            cv2.moments(h.astype(np.uint8), binaryImage=True)
        ).ravel()
        #: The log-scaled reference that eq. (12) compares against.
        self.reference_log_moments = hu_log_moments(h, params.hu_floor)
        #: Fraction of the interior disk that the H covers.
        self.reference_fill = float(h.sum() / disk.sum())

    @property
    def threshold(self) -> float:
        """Xi of eq. (13): a circle is accepted only with a dissimilarity below it."""
        return self.params.xi

    def expected_radius_px(self, altitude_m: float) -> float:
        """gamma = f r / a, r = ``RING_OUTER * size_m``: the ring's outer radius in px."""
        radius_m = RING_OUTER * self.params.size_m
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
        for x, y, r in self.circles(grey, alt):
            found = self._inspect(grey, x, y, r)
            if found is None or found.dissimilarity >= xi:
                continue
            if best is None or found.dissimilarity < best.dissimilarity:
                best = found
        if best is None:
            return None
        outer = best.ring_radius_px * RING_OUTER / (RING_OUTER - RING_WIDTH / 2)
        return HelipadDetection(
            center_px=best.center_px, radius_px=float(outer), dissimilarity=best.dissimilarity
        )

    def _inspect(self, grey: np.ndarray, x: float, y: float, r: float) -> _Inspection | None:
        """Steps 2-4 for one Hough circle; None when a check fails."""
        p = self.params
        H, W = grey.shape
        half = math.ceil(1.15 * r) + 2
        x0, x1 = max(0, math.floor(x) - half), min(W, math.floor(x) + half + 1)
        y0, y1 = max(0, math.floor(y) - half), min(H, math.floor(y) + half + 1)
        if x1 - x0 < 5 or y1 - y0 < 5:
            return None
        patch = cv2.GaussianBlur(grey[y0:y1, x0:x1], (3, 3), 0)
        xs = np.arange(x0, x1, dtype=np.float32)
        ys = np.arange(y0, y1, dtype=np.float32)
        cx, cy = x, y

        def distances(px: float, py: float) -> np.ndarray:
            return np.sqrt((ys[:, None] - py) ** 2 + (xs[None, :] - px) ** 2)

        def ring_radius(rr: np.ndarray) -> tuple[float, float]:
            """Radius and mean grey of the brightest annulus in [0.7 r, 1.1 r]."""
            step = max(0.5, r / 40)
            lo = 0.7 * r
            band = (rr >= lo) & (rr < 1.1 * r)
            idx = ((rr[band] - lo) / step).astype(np.int32)
            counts = np.bincount(idx)
            sums = np.bincount(idx, patch[band].astype(np.float64))
            prof = np.where(counts > 0, sums / np.maximum(counts, 1), -1.0)
            k = int(np.argmax(prof))
            return lo + (k + 0.5) * step, float(prof[k])

        rr = distances(cx, cy)
        ring_r, _ = ring_radius(rr)
        for _ in range(4):
            rho = p.interior_fraction * ring_r
            if cx - rho < 0 or cy - rho < 0 or cx + rho > W - 1 or cy + rho > H - 1:
                return None  # the H is not fully in view
            inside = rr <= rho
            values = patch[inside]
            if values.size < 16:
                return None
            t = _otsu(values)
            white = inside & (patch > t)
            m = cv2.moments(white.view(np.uint8), binaryImage=True)
            if m["m00"] <= 0:
                return None
            nx, ny = x0 + m["m10"] / m["m00"], y0 + m["m01"] / m["m00"]
            moved = math.hypot(nx - cx, ny - cy)
            cx, cy = nx, ny
            rr = distances(cx, cy)
            if math.hypot(cx - x, cy - y) > p.max_center_shift * r:
                return None  # not centred in the circle
            if moved < 0.25:
                break
        ring_r, ring_grey = ring_radius(rr)
        bright = values[values > t]
        dark = values[values <= t]
        if bright.size == 0 or dark.size == 0:
            return None
        contrast = float(bright.mean()) - float(dark.mean())
        if contrast < p.min_contrast:
            return None  # a flat interior: a ring without an H, or texture
        gap = patch[(rr >= 0.75 * ring_r) & (rr <= 0.88 * ring_r)]
        if gap.size == 0 or ring_grey - float(gap.mean()) < p.min_ring_contrast * contrast:
            return None  # no bright ring around it
        fill = float(np.count_nonzero(white)) / float(np.count_nonzero(inside))
        if abs(fill / self.reference_fill - 1.0) > p.fill_tolerance:
            return None
        logm = hu_log_moments(white, p.hu_floor)
        d = float(np.sqrt(np.sum((logm - self.reference_log_moments) ** 2)))
        return _Inspection(center_px=(float(cx), float(cy)), ring_radius_px=ring_r, dissimilarity=d)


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
