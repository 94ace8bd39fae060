"""Helipad templates: the built-in pattern and pads measured from images (Sec. V-C).

The built-in helipad is a black square of side L with a white ring (outer radius 0.45 L,
width 0.05 L) around a white H (bars 0.10 L wide and 0.50 L tall centred at x = +-0.17 L,
crossbar 0.10 L tall): :func:`helipad_pattern` draws it. A :class:`HelipadTemplate` is the
reference model the detector compares against ("stored offline"): the built-in pad
(:meth:`HelipadTemplate.default`) or a user's pad measured from its image
(:meth:`HelipadTemplate.from_image`); the ring's outer radius r of gamma = f r / a is
``template.ring_outer * template.size_m``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..config import HelipadParams
from ..errors import ConfigError

#: The built-in pattern's geometry in units of the helipad's side L (centre 0, x right, y down).
RING_OUTER = 0.45  #: outer radius of the white ring
RING_WIDTH = 0.05  #: radial width of the ring
BAR_WIDTH = 0.10  #: width of each of the H's two vertical bars
BAR_HEIGHT = 0.50  #: height of the bars
BAR_OFFSET = 0.17  #: x of the bars' centre lines, +-
CROSS_HEIGHT = 0.10  #: height of the crossbar, which spans the bars' centre lines
DEFAULT_GAP_BAND = (0.75, 0.88)  #: the built-in pad's dark gap, radii / ring centre line

REFERENCE_PX = 256  #: side of a template's binary reference image, px
_MEASURE_PX = 512  #: side at which :meth:`HelipadTemplate.from_image` measures the pad, px


def helipad_pattern(size_px: int, *, supersample: int = 4) -> np.ndarray:
    """The built-in helipad seen from above, ``size_px x size_px`` ``uint8`` (0 black, 255 white).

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


# --------------------------------------------------------------------------- templates


@dataclass(frozen=True, eq=False)
class HelipadTemplate:
    """A helipad's reference model: a ring around a symbol on a square of side ``size_m``.

    Radii are in units of the side L, about the ring's centre. ``binary`` is the pad at
    ``REFERENCE_PX`` px a side, the ring's centre at its centre pixel (``(n - 1) / 2``),
    True where the ring or the symbol is (either polarity). ``light``: the ring and the
    symbol are lighter than the square (the detector inverts frames otherwise).
    """

    size_m: float  #: side of the square, m
    ring_outer: float  #: outer radius of the ring / L
    ring_width: float  #: radial width of the ring / L
    symbol_radius: float  #: the symbol's farthest point from the ring's centre / L
    gap_band: tuple[float, float]  #: the dark gap's radii / ring centre-line radius
    binary: np.ndarray  #: (REFERENCE_PX, REFERENCE_PX) bool: ring and symbol
    light: bool = True
    ring_center: tuple[float, float] = (0.5, 0.5)  #: in ``image``, (x, y) / L from its corner
    image: np.ndarray | None = None  #: the source image (uint8 grey or BGR); None: built-in
    #: The detector works at the frame's scale: it also inspects each Hough centre at the
    #: ring radius the altitude predicts (gamma of Sec. V-C) when Hough's radius is off it
    #: by more than half the ring's width, compares the symbol's fill with
    #: :meth:`symbol_at` that scale and takes eq. (12)'s d against the nearer of the
    #: full-resolution and the at-scale moments. False for the built-in pad, whose
    #: detections follow Hough's radius and the full-resolution fill and moments alone.
    at_scale: bool = False

    @classmethod
    def default(cls, size_m: float = 1.0) -> HelipadTemplate:
        """The built-in pad (:func:`helipad_pattern`) of side ``size_m`` metres."""
        _check_size(size_m)
        binary = helipad_pattern(REFERENCE_PX) >= 128
        corner = math.hypot(BAR_OFFSET + BAR_WIDTH / 2, BAR_HEIGHT / 2)
        return cls(float(size_m), RING_OUTER, RING_WIDTH, corner, DEFAULT_GAP_BAND, binary, True)

    @classmethod
    def load(cls, path: str | Path, size_m: float, *, key="helipad.template") -> HelipadTemplate:
        """The template of the pad image at ``path`` (any format cv2.imread reads); errors
        name ``key`` and the path."""
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        where = f"{key} = {str(path)!r}"
        if image is None:
            raise ConfigError(f"{where}: not a readable image file")
        if image.dtype != np.uint8:
            raise ConfigError(f"{where}: must be an 8-bit image, got {image.dtype}")
        if image.ndim == 3 and image.shape[2] == 4:
            image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
        try:
            return cls.from_image(image, size_m)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None

    @classmethod
    def from_image(cls, image: np.ndarray, size_m: float) -> HelipadTemplate:
        """Measure a pad from a top-down ``uint8`` grey (H, W) or BGR (H, W, 3) image of its
        square (filling the image, any resolution); ConfigError saying what is missing."""
        _check_size(size_m)
        grey = _template_grey(image)
        n = _MEASURE_PX
        area = cv2.INTER_AREA if grey.shape[0] >= n else cv2.INTER_LINEAR
        g = cv2.resize(grey, (n, n), interpolation=area)
        frac, light = _foreground(g)
        ring = _find_ring(frac >= 0.5)
        cx, cy, r_out, r_in = _ring_radii(frac, ring)
        rr = np.hypot(np.arange(n)[None, :] - cx, np.arange(n)[:, None] - cy)
        symbol = (frac >= 0.5) & (rr < r_in - 1.5)
        hole_px = math.pi * (r_in - 1.5) ** 2
        if np.count_nonzero(symbol) < 0.02 * hole_px:
            raise ConfigError("image: nothing inside the ring (a pad needs a symbol in its ring)")
        if np.count_nonzero(symbol) > 0.9 * hole_px:
            raise ConfigError("image: the ring is filled (a pad needs a symbol in its ring)")
        s = (float(rr[symbol].max()) + 0.5) / n
        outer, width, inner = r_out / n, (r_out - r_in) / n, r_in / n
        mid, gap = outer - width / 2, inner - s
        band = ((s - 0.2 * gap) / mid, (inner - 0.4 * gap) / mid)
        k, c = REFERENCE_PX / n, (REFERENCE_PX - 1) / 2
        M = np.array([[k, 0.0, c - k * cx], [0.0, k, c - k * cy]])
        ref = cv2.warpAffine(frac, M, (REFERENCE_PX, REFERENCE_PX), flags=cv2.INTER_LINEAR)
        if image.ndim == 3 and _is_grey(image):
            image = grey
        centre = ((cx + 0.5) / n, (cy + 0.5) / n)
        image = np.array(image, copy=True)
        image.setflags(write=False)
        return cls(float(size_m), outer, width, s, band, ref >= 0.5, light, centre, image, True)

    @property
    def ring_mid(self) -> float:
        """Radius of the ring's centre line / L."""
        return self.ring_outer - self.ring_width / 2

    @property
    def ring_inner(self) -> float:
        """Inner radius of the ring / L."""
        return self.ring_outer - self.ring_width

    @property
    def ring_outer_m(self) -> float:
        """The ring's outer radius r of gamma = f r / a, metres (Sec. V-C)."""
        return self.ring_outer * self.size_m

    @property
    def interior_limit(self) -> float:
        """Largest interior disk (radius / ring centre line) clear of the ring."""
        inner = self.ring_inner
        return (inner - 0.25 * (inner - self.symbol_radius)) / self.ring_mid

    @property
    def coloured(self) -> bool:
        """Whether the source image has colour."""
        return self.image is not None and self.image.ndim == 3

    def reference(self, interior_fraction: float, hu_floor: float):
        """Raw Hu moments (7,), their eq. (12) log scaling (7,) and the symbol's fill of the
        interior disk of ``interior_fraction`` of the ring's centre line."""
        n = self.binary.shape[0]
        rho = interior_fraction * (self.ring_mid * n)
        grid = np.arange(n) - (n - 1) / 2
        disk = grid[None, :] ** 2 + grid[:, None] ** 2 <= rho * rho
        h = self.binary & disk
        raw = cv2.HuMoments(cv2.moments(h.astype(np.uint8), binaryImage=True)).ravel()
        return raw, hu_log_moments(h, hu_floor), float(h.sum() / disk.sum())

    def fill_at(self, interior_fraction: float, disk_px: float) -> float:
        """The symbol's fill of the interior disk (``interior_fraction`` of the ring's centre
        line) seen ``disk_px`` px in radius: the reference resampled to that scale, smoothed
        as the detector smooths a frame (3x3 Gaussian) and binarised by Otsu in the disk."""
        return self.appearance_at(interior_fraction, disk_px)[0]

    def appearance_at(self, interior_fraction: float, disk_px: float) -> tuple[float, float]:
        """What the detector should measure with the interior disk seen ``disk_px`` px in
        radius (the reference resampled to that scale, 3x3 Gaussian, Otsu in the disk): the
        symbol's fill (:meth:`fill_at`) and the ring's contrast over the gap band (its
        brightest annulus minus the band's mean, / the symbol's contrast in the disk; at
        most 1); the sharp pad's values when the disk is too small to measure."""
        sharp = self.fill, 1.0
        n = self.binary.shape[0]
        mid_px = disk_px / interior_fraction  # the ring's centre line at that scale, px
        m = max(8, round(n * mid_px / (self.ring_mid * n)))
        img = cv2.resize(self.binary.view(np.uint8) * 255, (m, m), interpolation=cv2.INTER_AREA)
        img = cv2.GaussianBlur(img, (3, 3), 0)
        grid = np.arange(m) - (m - 1) / 2
        rr = np.sqrt(grid[None, :] ** 2 + grid[:, None] ** 2)
        values = img[rr <= disk_px]
        if values.size < 16:
            return sharp
        t = otsu_threshold(values)
        bright, dark = values[values > t], values[values <= t]
        lo, hi = self.gap_band
        gap = img[(rr >= lo * mid_px) & (rr <= hi * mid_px)]
        if bright.size == 0 or dark.size == 0 or gap.size == 0:
            return sharp
        fill = float(bright.size / values.size)
        contrast = float(bright.mean()) - float(dark.mean())
        outer = self.ring_outer / self.ring_mid * mid_px
        step = max(0.5, outer / 40)
        band = (rr >= 0.7 * outer) & (rr < 1.1 * outer)
        idx = ((rr[band] - 0.7 * outer) / step).astype(np.int32)
        counts = np.bincount(idx)
        prof = np.bincount(idx, img[band].astype(np.float64)) / np.maximum(counts, 1)
        ring = (float(prof[counts > 0].max()) - float(gap.mean())) / contrast
        return fill, float(min(1.0, max(ring, 0.0)))

    def symbol_at(
        self, interior_fraction: float, disk_px: float, hu_floor: float, views: int = 8
    ) -> tuple[np.ndarray, float]:
        """Eq. (12)'s log-scaled Hu moments (7,) and the fill of the symbol as the detector
        binarises it with the interior disk seen ``disk_px`` px in radius: the means over
        ``views`` renderings at that scale (rotations k pi / (2 views), sub-pixel offsets
        from a fixed seed), each box-filtered to the pixel, 3x3 Gaussian, Otsu in the disk;
        the full-resolution values when the disk is too small to measure."""
        n = self.binary.shape[0]
        k = disk_px / (interior_fraction * self.ring_mid * n)  # frame px per reference px
        half = math.ceil(disk_px) + 3
        box = max(1, round(1.0 / k))
        src = cv2.blur(self.binary.view(np.uint8) * np.float32(255), (box, box))
        offsets = np.random.default_rng(0).uniform(-0.5, 0.5, (views, 2))
        grid = np.arange(2 * half + 1, dtype=np.float32)
        c = (n - 1) / 2
        logs, fills = [], []
        for v in range(views):
            a = 0.5 * math.pi * v / views
            R = k * np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            centre = half + offsets[v]
            M = np.c_[R, centre - R @ np.array([c, c])]
            img = cv2.warpAffine(src, M, (2 * half + 1, 2 * half + 1), flags=cv2.INTER_LINEAR)
            img = cv2.GaussianBlur(np.clip(img + 0.5, 0, 255).astype(np.uint8), (3, 3), 0)
            rr = np.hypot(grid[None, :] - centre[0], grid[:, None] - centre[1])
            inside = rr <= disk_px
            values = img[inside]
            if values.size < 16:
                break
            white = inside & (img > otsu_threshold(values))
            if not white.any() or white.sum() == values.size:
                break
            logs.append(hu_log_moments(white, hu_floor))
            fills.append(float(white.sum() / values.size))
        if len(logs) < views:
            _, logm, fill = self.reference(interior_fraction, hu_floor)
            return logm, fill
        return np.mean(logs, axis=0), float(np.mean(fills))

    @functools.cached_property
    def reference_log_moments(self) -> np.ndarray:
        """Eq. (12)'s log-scaled reference (7,) at the default interior disk and hu_floor."""
        return self.reference(*_default_disk(self))[1]

    @functools.cached_property
    def fill(self) -> float:
        """The symbol's fill of the default interior disk."""
        return self.reference(*_default_disk(self))[2]

    def pattern(self, size_px: int, *, colour: bool = False) -> np.ndarray:
        """The pad at ``size_px`` a side: uint8 grey (N, N), or BGR (N, N, 3) with ``colour``
        when the image has colour."""
        if self.image is None:
            return helipad_pattern(size_px)
        img = self.image if colour else _template_grey(self.image)
        area = cv2.INTER_AREA if img.shape[0] >= size_px else cv2.INTER_LINEAR
        return cv2.resize(img, (int(size_px), int(size_px)), interpolation=area)


def template_from_params(params: HelipadParams) -> HelipadTemplate:
    """The template ``params.template`` names (an image file), or the built-in pad."""
    if params.template is None:
        return HelipadTemplate.default(params.size_m)
    return HelipadTemplate.load(params.template, params.size_m)


def _default_disk(template: HelipadTemplate) -> tuple[float, float]:
    p = HelipadParams()
    return min(p.interior_fraction, template.interior_limit), p.hu_floor


def _check_size(size_m) -> None:
    ok = isinstance(size_m, int | float) and not isinstance(size_m, bool)
    if not (ok and math.isfinite(size_m) and size_m > 0):
        raise ConfigError(f"size_m = {size_m!r}: must be a number > 0 (the pad's side, m)")


def _is_grey(image: np.ndarray) -> bool:
    b, g, r = cv2.split(image)
    return max(float(cv2.norm(b, g, cv2.NORM_INF)), float(cv2.norm(g, r, cv2.NORM_INF))) <= 2


def _template_grey(image) -> np.ndarray:
    """The pad image as uint8 grey (H, W); ConfigError for any other array."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        dtype = getattr(image, "dtype", type(image).__name__)
        raise ConfigError(f"image dtype = {dtype}: must be a uint8 grey or BGR image")
    if image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    elif image.ndim != 2:
        raise ConfigError(f"image shape = {image.shape}: must be (H, W) grey or (H, W, 3) BGR")
    h, w = image.shape
    if h != w:
        raise ConfigError(f"image size = {w}x{h} px: must be square (the pad's square filling it)")
    if h < 32:
        raise ConfigError(f"image size = {w}x{h} px: must be at least 32 px a side")
    return image


def _foreground(g: np.ndarray) -> tuple[np.ndarray, bool]:
    """How much of each pixel is ring or symbol (float32 0..1) and whether they are light."""
    b = 8
    border = np.concatenate([g[:b].ravel(), g[-b:].ravel(), g[:, :b].ravel(), g[:, -b:].ravel()])
    square = float(np.median(border))
    t = otsu_threshold(g)
    light = square <= t
    other = g[g > t] if light else g[g <= t]
    mark = float(np.median(other)) if other.size else square
    if abs(mark - square) < 30:
        contrast = f"{abs(mark - square):.0f} < 30 grey levels"
        raise ConfigError(f"image: no ring or symbol stands out from the square ({contrast})")
    frac = (g.astype(np.float32) - square) / (mark - square)
    return np.clip(frac, 0.0, 1.0), light


def _find_ring(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest circular component with a circular hole: (outer, hole) contours."""
    contours, hier = cv2.findContours(mask.view(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    best, best_area = None, 0.0
    for k, c in enumerate(contours):
        if hier is None or hier[0][k][3] != -1 or hier[0][k][2] == -1:
            continue
        area = cv2.contourArea(c)
        holes = [j for j in range(len(contours)) if hier[0][j][3] == k]
        hole = max(holes, key=lambda j: cv2.contourArea(contours[j]))
        if area <= best_area or not _circular(c) or not _circular(contours[hole]):
            continue
        if not 0.3 < cv2.contourArea(contours[hole]) / area < 0.99:
            continue
        best, best_area = (c, contours[hole]), area
    if best is None:
        raise ConfigError("image: no ring found (a pad needs a circle around its symbol)")
    return best


def _circular(contour: np.ndarray) -> bool:
    """A closed contour whose area is at least 90 % of its enclosing circle's."""
    (_, _), r = cv2.minEnclosingCircle(contour)
    return r >= 8 and cv2.contourArea(contour) >= 0.9 * math.pi * r * r


def _ring_radii(frac: np.ndarray, ring) -> tuple[float, float, float, float]:
    """The ring's centre (px) and outer and inner radii (px) where its coverage crosses 0.5."""
    n = frac.shape[0]
    outer, hole = ring
    zone = np.zeros((n, n), np.uint8)
    cv2.drawContours(zone, [outer], -1, 1, thickness=-1)
    cv2.drawContours(zone, [hole], -1, 0, thickness=-1)
    zone = cv2.dilate(zone, np.ones((7, 7), np.uint8))
    cv2.drawContours(zone, [hole], -1, 1, thickness=3)
    m = cv2.moments((frac * zone).astype(np.float32))
    cx, cy = m["m10"] / m["m00"], m["m01"] / m["m00"]
    ys, xs = np.nonzero(zone)
    rr = np.hypot(xs - cx, ys - cy)
    step = 0.25
    idx = (rr / step).astype(np.int64)
    counts = np.bincount(idx)
    prof = np.bincount(idx, frac[ys, xs]) / np.maximum(counts, 1)
    prof[counts == 0] = np.nan
    peak = int(np.nanargmax(prof))
    return float(cx), float(cy), _crossing(prof, peak, +1, step), _crossing(prof, peak, -1, step)


def _crossing(prof: np.ndarray, start: int, direction: int, step: float) -> float:
    """The radius where ``prof`` (NaN: no pixel) first drops below 0.5 from ``start``."""
    k, last = start, start
    while 0 <= k + direction < prof.size:
        k += direction
        if np.isnan(prof[k]):
            continue
        a, b = prof[last], prof[k]
        if b < 0.5 <= a:
            t = (a - 0.5) / (a - b)
            return (last + t * (k - last) + 0.5) * step
        last = k
    return (last + 0.5) * step


# --------------------------------------------------------------------------- moments


def hu_log_moments(binary: np.ndarray, floor: float = 1e-4) -> np.ndarray:
    """``m_i = -log10(max(|h_i|, floor))`` of the 7 Hu moments of a binary image (eq. 12).

    ``binary``: 2-D array, non-zero = foreground. Returns float64 ``(7,)``; an empty image
    gives the floor's value everywhere.
    """
    hu = cv2.HuMoments(cv2.moments(np.asarray(binary, np.uint8), binaryImage=True)).ravel()
    return -np.log10(np.maximum(np.abs(hu), floor))


def otsu_threshold(values: np.ndarray) -> float:
    t, _ = cv2.threshold(values.reshape(-1, 1), 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return float(t)
