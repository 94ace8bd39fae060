"""Rendered cameras: the UAV's gimbal-stabilised nadir camera and the deck's upward fisheye.

Both renderers are exact in geometry and cheap per frame. Nothing is ever drawn over
the whole world: tileable textures and sprites are synthesised once (from
:attr:`World.appearance_seed`) and each frame warps only what the camera sees.

Downward camera (:class:`DownCameraRenderer`), per frame:

* the surface is two periodic texture layers mapped onto the plane z = 0 by the exact
  ground-to-pixel affine of a nadir pinhole (``camera.ground_to_pixel``): a fine
  single-channel layer (wave facets moving at the short waves' phase speed, or grass
  blades) at full resolution, and a colour layer (water colour, whitecaps and foam
  drifting at 3 % of the wind, or grass, dry areas and dark clumps) at half resolution.
  Each comes from a mip-map level whose texels are about one pixel;
* the sun's glint is the Cox & Munk (1954) specular model, evaluated per ray on a
  coarse grid: facet-slope probability ``exp(-tan^2 b / s^2) / (pi s^2 cos^4 b)`` with
  the sea state's slope variance s^2, Schlick's Fresnel factor and
  ``1 / (4 cos(view) cos^4 b)``; the fine layer modulates it into glitter;
* platforms (the target ASV, decoy ASVs, on grass a structure) are a hull side (the
  convex hull of the waterline and the deck outline), a shadow cast along the sun, and
  the deck: its outline, gunwale and equipment as anti-aliased polygons projected
  exactly, and the helipad, the pattern drawn by :func:`perception.helipad.helipad_pattern`
  warped by the exact homography of the tilted, heaving deck plane over the square's
  exact (anti-aliased polygon) coverage. Decks are lit by the sun (Lambert) as they
  roll and pitch. Buoys are shaded discs on a cylinder, debris a flat irregular sprite;
* motion blur along the image velocity over the shutter time (the two surface layers
  blurred before they are multiplied, the colour layer by half the streak at its half
  resolution, and the bodies around them; the whole frame at once when bodies cover
  much of it), exposure (shutter and gain, applied before the sensor saturates),
  additive Gaussian read noise.

Upward camera (:class:`UpCameraRenderer`): the fisheye's per-pixel rays are computed
once; each frame maps the rays in the region of the UAV's marker plate through the
homography of the underside's plane (the ArUco marker from
``cv2.aruco.generateImageMarker`` on a white quiet zone on a dark plate) with
``cv2.remap`` (the map exact on a lattice of every 5th or 3rd pixel and bilinear in
between where that stays within 1/32 texel, else exact at every pixel); the six arms
and motors are polygons projected through the fisheye; all against a CIE standard
clear sky (ISO 15469 type 12) with the sun's disc and aureole (tabulated once, read at
a coarse grid of rays each frame).
Veiling glare from the lens adds light everywhere, strongly around the sun: when the
sun is just behind the UAV the marker's contrast collapses (the paper's Sec. VII-B
warning). A camera looking up at a UAV that sits on it sees the dark airframe only.

Pixel conventions are OpenCV's: the centre of the top-left pixel is (0, 0).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from ..camera import (
    CAM_FROM_DECK,
    FisheyeCamera,
    PinholeCamera,
    downward_camera,
    nadir_rotation,
    upward_camera,
)
from ..perception.helipad import RING_OUTER, helipad_pattern
from .scenario import Scenario, load_scenario
from .world import SeaState, World, hull_outline, rotation_rpy

_DETAIL_TEXEL_M = 0.01  # fine layer: 2048 texels = 20.48 m period
_DETAIL_TILE = 2048
_COLOUR_TEXEL_M = 0.10  # colour layer: 1024 texels = 102.4 m period
_TILE = 1024
_SPRITE_PPM = 256.0  # deck sprites: texels per metre at the finest level
_MAX_TEXELS_PER_PX = 1.25  # mip-map choice: at most this many texels per pixel
_WHITECAP_PERIOD_S = 10.0  # whitecaps: each layer breaks anew, elsewhere, this often
_WHITECAP_LAYERS = 2  # ... in this many layers, their lives evenly out of step
_WHITECAP_MEAN_LIFE = 0.25  # mean of _whitecap_life over a period (the cover's time average)
_WHITECAP_BLOCK = 32  # texels a side of the blocks whose foam is looked up before a warp
_FOAM_BGR = np.array([240.0, 240.0, 235.0])  # RGB (235, 240, 240)
_NOISE_EXTRA = 0.25  # the noise tile is this much larger than a frame (random windows)
_SKY_Z0, _SKY_DZ, _SKY_NU = -0.1, 0.02, 120  # the upward camera's sky table (_sky_table)
_MAP_STEPS = (5, 3)  # upward camera: texel maps exact every 5th or 3rd pixel (odd: _roi_maps)
_MAP_TOL = 0.03  # ... and bilinear between if within this many texels of exact


# ============================================================================ truth


@dataclass(frozen=True, eq=False)
class DownTruth:
    """What the downward frame shows, from the true geometry.

    ``helipad_center_px`` is the projection of the helipad's centre (``None`` when it is
    not below the camera), ``helipad_radius_px`` the projected outer radius of its white
    ring, ``helipad_in_view`` whether any part of the helipad square is in the image and
    ``helipad_fully_in_view`` whether all of it is. Boxes are ``(x, y, w, h)`` integer
    pixels of the object's silhouette clipped to the image, ``None`` when out of view;
    ``decoy_boxes_px`` follows ``scenario.decoys``.
    """

    helipad_center_px: tuple[float, float] | None
    helipad_radius_px: float
    helipad_in_view: bool
    helipad_fully_in_view: bool
    target_box_px: tuple[int, int, int, int] | None
    decoy_boxes_px: tuple[tuple[int, int, int, int] | None, ...]
    helipad_corners_px: np.ndarray | None = None  #: (4, 2) corners of the helipad square
    helipad_distance_m: float = 0.0  #: camera height above the helipad's centre


@dataclass(frozen=True, eq=False)
class UpTruth:
    """What the upward frame shows: the marker's corners (TL, TR, BR, BL as ArUco orders
    them) projected through the fisheye, ``None`` when the marker is not above the camera;
    ``marker_visible`` when all four are in the image and nothing hides the marker;
    ``marker_position_cam_m`` the marker's centre ``(3,)`` in the camera frame."""

    marker_corners_px: np.ndarray | None
    marker_visible: bool
    marker_position_cam_m: np.ndarray


# ============================================================================ helpers


class _Mip:
    """A mip-map: each level half the size of the previous, box-filtered (INTER_AREA)."""

    def __init__(self, base: np.ndarray, texels_per_m: float, levels: int):
        self.levels = [base]
        for _ in range(levels - 1):
            img = self.levels[-1]
            h, w = img.shape[:2]
            if h % 2 or w % 2 or h < 8 or w < 8:
                break
            self.levels.append(cv2.resize(img, (w // 2, h // 2), interpolation=cv2.INTER_AREA))
        self.texels_per_m = [texels_per_m / 2**k for k in range(len(self.levels))]

    def level(self, px_per_m: float) -> int:
        """The finest level with at most ``_MAX_TEXELS_PER_PX`` texels per pixel."""
        for k, tpm in enumerate(self.texels_per_m):
            if tpm <= _MAX_TEXELS_PER_PX * px_per_m:
                return k
        return len(self.levels) - 1

    def pick(self, px_per_m: float) -> tuple[np.ndarray, float]:
        """That level's image and its texels per metre."""
        k = self.level(px_per_m)
        return self.levels[k], self.texels_per_m[k]


def _spectral_field(rng: np.random.Generator, n: int, texel_m: float, amplitude) -> np.ndarray:
    """A periodic ``(n, n)`` float32 random field of unit std; ``amplitude(kx, ky)`` shapes its
    spectrum (rad/m, ENU axes: columns run east, rows run south)."""
    # White noise drawn directly in the half-plane spectrum (irfft2 keeps it real).
    spec = rng.standard_normal((n, n // 2 + 1)) + 1j * rng.standard_normal((n, n // 2 + 1))
    kx = 2 * np.pi * np.fft.rfftfreq(n, texel_m)[None, :]
    ky = -2 * np.pi * np.fft.fftfreq(n, texel_m)[:, None]
    kx = np.where((kx == 0) & (ky == 0), 1e-6, kx)  # the mean: zeroed below
    amp = amplitude(kx, ky)
    amp[0, 0] = 0.0
    field = np.fft.irfft2(spec * amp, s=(n, n))
    std = field.std()
    return (field / std if std > 0 else field).astype(np.float32)


def _rgb_to_bgr(rgb) -> np.ndarray:
    return np.array([rgb[2], rgb[1], rgb[0]], dtype=np.float32)


def _premultiply(bgr: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """BGRA uint8 with colour premultiplied by alpha (so bilinear warps blend correctly)."""
    a = alpha.astype(np.float32) / 255.0
    out = np.empty((*bgr.shape[:2], 4), np.uint8)
    out[..., :3] = np.clip(bgr * a[..., None] + 0.5, 0, 255).astype(np.uint8)
    out[..., 3] = alpha
    return out


class _Scratch:
    """Reusable work buffers (fresh large arrays cost page faults on every frame).

    Each view is C-contiguous: strided views into one large 2-D buffer put every row a
    multiple of 2 KiB apart, where the rows compete for the same cache sets.
    """

    def __init__(self):
        self._bufs: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype=np.uint8) -> np.ndarray:
        """A contiguous array of ``shape`` and ``dtype`` (uint8 by default) in the buffer
        ``name`` (grown as needed)."""
        dtype = np.dtype(dtype)
        n = math.prod(shape) * dtype.itemsize
        buf = self._bufs.get(name)
        if buf is None or buf.size < n:
            buf = self._bufs[name] = np.empty(n, np.uint8)
        return buf[:n].view(dtype).reshape(shape)


def _blend_premultiplied(
    dst: np.ndarray, src_bgra: np.ndarray, scratch: _Scratch, gain: float = 1.0
) -> None:
    """``dst = dst * (1 - a) + gain * src`` in place, for a premultiplied BGRA ``src``."""
    h, w = dst.shape[:2]
    alpha = cv2.extractChannel(src_bgra, 3, dst=scratch.get("alpha", (h, w)))
    if cv2.countNonZero(alpha) == 0:
        return
    inv = cv2.bitwise_not(alpha, dst=alpha)
    inv3 = cv2.merge([inv, inv, inv], dst=scratch.get("inv3", (h, w, 3)))
    cv2.multiply(dst, inv3, dst=dst, scale=1 / 255)
    colour = cv2.cvtColor(src_bgra, cv2.COLOR_BGRA2BGR, dst=scratch.get("colour3", (h, w, 3)))
    if abs(gain - 1.0) > 0.002:
        cv2.convertScaleAbs(colour, dst=colour, alpha=gain)
    cv2.add(dst, colour, dst=dst)


def _clip_box(poly: np.ndarray, width: int, height: int) -> tuple[int, int, int, int] | None:
    """Integer bounding box of the part of convex polygon ``poly`` (N, 2) inside the image."""
    xs, ys = poly[:, 0].tolist(), poly[:, 1].tolist()  # a few points: plain floats are faster
    lo, hi = (min(xs), min(ys)), (max(xs), max(ys))
    if lo[0] >= -0.5 and lo[1] >= -0.5 and hi[0] <= width - 0.5 and hi[1] <= height - 0.5:
        x0, y0 = math.floor(lo[0] + 0.5), math.floor(lo[1] + 0.5)
        x1, y1 = math.ceil(hi[0] + 0.5), math.ceil(hi[1] + 0.5)
        return (int(x0), int(y0), int(x1 - x0), int(y1 - y0))
    if hi[0] < -0.5 or hi[1] < -0.5 or lo[0] > width - 0.5 or lo[1] > height - 0.5:
        return None
    hull = cv2.convexHull(poly.astype(np.float32))
    frame = np.array(
        [[-0.5, -0.5], [width - 0.5, -0.5], [width - 0.5, height - 0.5], [-0.5, height - 0.5]],
        np.float32,
    )
    area, inter = cv2.intersectConvexConvex(hull, frame)
    if area <= 1e-6 or inter is None:
        return None
    pts = inter.reshape(-1, 2)
    x0 = max(0, math.floor(pts[:, 0].min() + 0.5))
    y0 = max(0, math.floor(pts[:, 1].min() + 0.5))
    x1 = min(width, math.ceil(pts[:, 0].max() + 0.5))
    y1 = min(height, math.ceil(pts[:, 1].max() + 0.5))
    if x1 <= x0 or y1 <= y0:
        return None
    return (int(x0), int(y0), int(x1 - x0), int(y1 - y0))


def _next(a: np.ndarray) -> np.ndarray:
    """``np.roll(a, -1, axis=0)`` without its overhead (small polygons, every frame)."""
    return np.concatenate((a[1:], a[:1]))


_PERP = np.array([-1.0, 1.0])  # (x, y)[::-1] * _PERP = (-y, x): a quarter turn


def _inset_directions(pts: np.ndarray, edges: tuple | None = None) -> np.ndarray:
    """Per vertex of the convex polygon ``pts`` (N, 2, in order, distinct vertices): the
    displacement that moves every edge a unit distance inwards. ``edges``: the polygon's
    ``(next vertices, edge vectors, edge lengths)`` if the caller has them."""
    if edges is None:
        nxt = _next(pts)
        e = nxt - pts
        length = np.hypot(e[:, 0], e[:, 1])
    else:
        nxt, e, length = edges
    length = np.maximum(length, 1e-12)
    twice_area = float(np.sum(pts[:, 0] * nxt[:, 1] - nxt[:, 0] * pts[:, 1]))
    n = e[:, ::-1] * _PERP / length[:, None] * math.copysign(1.0, twice_area)
    prev = np.concatenate((n[-1:], n[:-1]))  # the inward normals of the edges at each vertex
    return (prev + n) / (1.0 + np.sum(prev * n, axis=1))[:, None]


def _inset_convex(pts: np.ndarray, d: float, edges: tuple | None = None) -> np.ndarray:
    """The convex polygon ``pts`` (N, 2), in order, with every edge moved ``d`` inwards
    (``edges`` as for :func:`_inset_directions`)."""
    if edges is None:
        nxt = _next(pts)
        e = nxt - pts
        edges = (nxt, e, np.hypot(e[:, 0], e[:, 1]))
    keep = edges[2] > 1e-9
    if not keep.all():  # drop repeated vertices
        pts, edges = pts[keep], None
    if len(pts) < 3:
        return pts
    return pts + d * _inset_directions(pts, edges)


def _poly(pts: np.ndarray, bgr) -> tuple:
    """A flat part to draw: its vertices, their inset directions and its colour."""
    pts = np.asarray(pts, dtype=np.float64)
    return pts, _inset_directions(pts), tuple(float(v) for v in bgr)


#: OpenCV's anti-aliased fills spill ~0.65 px beyond a polygon's edges (measured on
#: squares and rectangles of 5-40 px); edges are moved in by that much before filling.
_AA_SPILL_PX = 0.65


def _hull_xy(pts) -> list:
    """Convex hull (Andrew's monotone chain) of a few points ``[(x, y), ...]``, in order,
    without repeated or collinear vertices (plain floats: faster than numpy for a few)."""
    pts = sorted(map(tuple, pts))
    if len(pts) <= 2:
        return pts

    def chain(seq):
        out = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    return chain(pts)[:-1] + chain(reversed(pts))[:-1]


def _inset_xy(pts: list, d: float) -> list:
    """The convex polygon ``pts`` ``[(x, y), ...]`` (in order, distinct vertices) with every
    edge moved ``d`` inwards: :func:`_inset_convex` in plain floats."""
    nxt = pts[1:] + pts[:1]
    twice_area = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, nxt, strict=True))
    sign = math.copysign(1.0, twice_area)
    normals = []  # the inward unit normal of each edge
    for (x0, y0), (x1, y1) in zip(pts, nxt, strict=True):
        ex, ey = x1 - x0, y1 - y0
        k = sign / max(math.hypot(ex, ey), 1e-12)
        normals.append((-ey * k, ex * k))
    out = []
    for (x, y), (px, py), (nx, ny) in zip(pts, normals[-1:] + normals[:-1], normals, strict=True):
        k = d / (1.0 + px * nx + py * ny)
        out.append((x + (px + nx) * k, y + (py + ny) * k))
    return out


def _min_edge(pts: list) -> float:
    """The shortest edge of the closed polygon ``pts`` ``[(x, y), ...]``."""
    return min(
        math.hypot(x1 - x0, y1 - y0)
        for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1], strict=True)
    )


def _fixed(pts: list) -> np.ndarray:
    """``pts`` ``[(x, y), ...]`` in OpenCV's fixed point with 4 fractional bits (shift=4)."""
    return np.array([(round(x * 16), round(y * 16)) for x, y in pts], np.int32)


def _fill_convex(img: np.ndarray, pts, colour, *, hull: bool = True) -> None:
    """Anti-aliased filled convex polygon (pixels ``(N, 2)`` or ``[(x, y), ...]``) whose
    coverage matches its area: with ``hull``, of the points' convex hull moved in by
    OpenCV's spill; otherwise the caller has moved the polygon in already."""
    pts = pts.tolist() if isinstance(pts, np.ndarray) else list(pts)
    if hull:
        pts = _hull_xy(pts)
        if len(pts) >= 3:
            pts = _inset_xy(pts, min(_AA_SPILL_PX, 0.3 * _min_edge(pts)))
    cv2.fillConvexPoly(img, _fixed(pts), colour, cv2.LINE_AA, 4)


def _noise_tile(
    rng: np.random.Generator, std_dn: float, frame_size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Positive and negative parts (flat uint8) of Gaussian noise, for saturating add/subtract."""
    n = int(frame_size * (1 + _NOISE_EXTRA))
    noise = np.round(rng.standard_normal(n) * std_dn)
    noise = np.clip(noise, -255, 255)
    return np.maximum(noise, 0).astype(np.uint8), np.maximum(-noise, 0).astype(np.uint8)


def _add_noise(frame: np.ndarray, tiles, rng: np.random.Generator) -> None:
    """Add read noise: a random contiguous window of the precomputed noise (i.i.d. per pixel)."""
    pos, neg = tiles
    size = frame.size
    start = int(rng.integers(0, pos.size - size + 1))
    cv2.add(frame, pos[start : start + size].reshape(frame.shape), dst=frame)
    cv2.subtract(frame, neg[start : start + size].reshape(frame.shape), dst=frame)


def _below_f32(bound: float) -> float:
    """The largest float32 below ``bound`` (> 0): ``x < bound`` as cv2.inRange's inclusive
    upper bound for float32 ``x``."""
    return float(np.nextafter(np.float32(bound), np.float32(0)))


_ABOVE_MINUS_2 = (-_below_f32(2.0),) * 2  # x > -2 as cv2.inRange's inclusive lower bound


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors (the same products and differences), without its
    overhead."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _as_vector(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).ravel()
    if arr.shape != (n,) or not all(map(math.isfinite, arr.tolist())):
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}")
    return arr


# ============================================================================ textures


def _detail_wavelength(sea: SeaState) -> float:
    """Wavelength (m) of the short waves in the fine layer: 15 % of the peak's, 0.3-2.5 m."""
    return float(np.clip(0.15 * sea.peak_wavelength_m, 0.3, 2.5)) if sea.state else 2.0


def _sea_textures(rng: np.random.Generator, world: World, sea: SeaState):
    """Fine wave-facet layer (uint8, mean 128) and colour layer (BGRA) of the sea."""
    sun = world.sun_direction_enu
    sun_h = sun[:2] / max(np.linalg.norm(sun[:2]), 1e-9)
    wd = world.wave_direction_rad
    wave_dir = np.array([math.cos(wd), math.sin(wd)])

    def band(wavelength_m: float, spread_exp: float, width: float):
        kp = 2 * math.pi / wavelength_m

        def amplitude(kx, ky):
            kx, ky = kx.astype(np.float32), ky.astype(np.float32)
            k = np.hypot(kx, ky) + np.float32(1e-9)
            # cos^2s of half the angle to the wind, (1 + cos)/2 to the s; its square root.
            half = np.clip(0.5 + 0.5 * (kx * wave_dir[0] + ky * wave_dir[1]) / k, 0, 1)
            spread = half ** np.float32(spread_exp / 2)
            shape = np.exp(-np.square(np.log(k / np.float32(kp)) / np.float32(width)))
            return shape * spread * np.abs(kx * sun_h[0] + ky * sun_h[1]) / k

        return amplitude

    # Facet slopes towards the sun of the short wind waves (the tile holds up to ~5 m) and
    # of the ripples on them; facets that face the bright part of the sky make ribbons.
    lam = _detail_wavelength(sea)
    waves = _spectral_field(rng, _DETAIL_TILE, _DETAIL_TEXEL_M, band(lam, 10.0, 0.45))
    ripples = _spectral_field(rng, _DETAIL_TILE, _DETAIL_TEXEL_M, band(lam / 5, 3.0, 0.6))
    z = waves + 0.6 * ripples
    z /= z.std()
    ribbons = 1.0 / (1.0 + np.exp(-(z - 0.8) / 0.35))
    ribbons = (ribbons - ribbons.mean()) / ribbons.std()
    contrast = (0.025, 0.08, 0.12, 0.15, 0.18, 0.20)[sea.state]
    detail = np.clip(128.0 * (1.0 + contrast * ribbons) + 0.5, 0, 255).astype(np.uint8)

    n = _TILE
    patches = _spectral_field(
        rng,
        n,
        _COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.5 * np.exp(-((np.hypot(kx, ky) / 1.2) ** 2)),
    )
    bright = _spectral_field(
        rng,
        n,
        _COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.0 * np.exp(-((np.hypot(kx, ky) / 3.0) ** 2)),
    )
    deep = _rgb_to_bgr((26, 58, 86))
    green = _rgb_to_bgr((38, 78, 84))
    mix = 0.5 + 0.2 * np.tanh(patches)
    colour = deep[None, None, :] * (1 - mix[..., None]) + green[None, None, :] * mix[..., None]
    colour *= (1.0 + (0.03 + 0.01 * sea.state) * bright)[..., None]
    if sea.state >= 2:  # swell shading: long waves tilt the facets towards the sun
        k_p = (2 * math.pi / sea.peak_period_s) ** 2 / 9.81

        def swell(kx, ky):
            k = np.hypot(kx, ky) + 1e-9
            cos_t = (kx * wave_dir[0] + ky * wave_dir[1]) / k
            return (
                np.exp(-(((k - k_p) / (0.3 * k_p)) ** 2))
                * np.clip(cos_t, 0, None) ** 4
                * np.abs(kx * sun_h[0] + ky * sun_h[1])
            )

        colour *= (1.0 + 0.02 * sea.state * _spectral_field(rng, n, _COLOUR_TEXEL_M, swell))[
            ..., None
        ]
    foam = np.zeros((n, n), np.float32)  # lasting foam, in the colour layer
    caps = None
    cover = sea.whitecap_fraction
    if cover > 0:
        # Whitecaps live seconds (Callaghan et al. 2012: foam decays in ~2-10 s): this one
        # is the first of the transient layers (SceneAppearance.whitecaps); its draw from
        # ``rng`` keeps the order of the draws that follow.
        caps = _whitecap_layer(rng, n, wave_dir, cover / (_WHITECAP_LAYERS * _WHITECAP_MEAN_LIFE))
        if sea.state >= 4:  # streaks of residual foam along the wind
            streaks = _wind_aligned(wave_dir, 3.0, 0.25)
            s = _spectral_field(rng, n, _COLOUR_TEXEL_M, streaks)
            foam = np.maximum(foam, 0.35 * np.clip((s - 1.6) / 0.8, 0, 1))
    colour = colour * (1 - foam[..., None]) + _FOAM_BGR[None, None, :] * foam[..., None]
    bgra = np.empty((n, n, 4), np.uint8)
    bgra[..., :3] = np.clip(colour + 0.5, 0, 255).astype(np.uint8)
    bgra[..., 3] = 255
    return detail, bgra, caps


def _wind_aligned(wave_dir: np.ndarray, along_m: float, across_m: float):
    """A Gaussian spectrum exp(-(k_along a)^2 - (k_across c)^2) in the wind's axes: patches
    about 1/a long along the wind (``wave_dir``) and 1/c across it."""
    along = wave_dir
    across = np.array([-wave_dir[1], wave_dir[0]])

    def amplitude(kx, ky):
        ka = kx * along[0] + ky * along[1]
        kc = kx * across[0] + ky * across[1]
        return np.exp(-((ka * along_m) ** 2) - (kc * across_m) ** 2)

    return amplitude


def _whitecap_layer(rng: np.random.Generator, n: int, wave_dir: np.ndarray, cover: float):
    """Whitecaps as coverage (uint8, 255 = foam) over a fraction ``cover`` of the tile:
    compact patches, longer across the wind than along it."""
    field = _spectral_field(rng, n, _COLOUR_TEXEL_M, _wind_aligned(wave_dir, 0.45, 0.9))
    thr = np.quantile(field, 1 - min(cover, 0.5))
    return np.clip((field - thr) / 0.25 * 255 + 0.5, 0, 255).astype(np.uint8)


def _whitecap_life(phase: float) -> float:
    """A whitecap's brightness over its life (``phase`` in [0, 1) of _WHITECAP_PERIOD_S): it
    breaks in a tenth of the period, then its foam fades out over the next 0.6."""
    if phase < 0.1:
        return phase / 0.1
    if phase < 0.7:
        return (1.0 - (phase - 0.1) / 0.6) ** 2
    return 0.0


def _grass_textures(rng: np.random.Generator, world: World):
    """Fine grass-blade layer (uint8, mean 128) and colour layer (BGRA) with dark clumps."""
    blades = _spectral_field(
        rng,
        _DETAIL_TILE,
        _DETAIL_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -0.5 * np.exp(-((np.hypot(kx, ky) / 120.0) ** 2)),
    )
    tufts = _spectral_field(
        rng,
        _DETAIL_TILE,
        _DETAIL_TEXEL_M,
        lambda kx, ky: np.exp(-(((np.hypot(kx, ky) - 15.0) / 8.0) ** 2)),
    )
    detail = np.clip(128.0 * (1.0 + 0.16 * blades + 0.10 * tufts), 0, 255).astype(np.uint8)

    n = _TILE
    lush = _rgb_to_bgr((72, 110, 44))
    dry = _rgb_to_bgr((140, 134, 78))
    dryness = _spectral_field(
        rng,
        n,
        _COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.8 * np.exp(-((np.hypot(kx, ky) / 2.0) ** 2)),
    )
    shade = _spectral_field(
        rng,
        n,
        _COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.0 * np.exp(-((np.hypot(kx, ky) / 6.0) ** 2)),
    )
    mix = np.clip(0.25 + 0.22 * dryness, 0, 1)
    colour = lush[None, None, :] * (1 - mix[..., None]) + dry[None, None, :] * mix[..., None]
    colour *= (1.0 + 0.08 * shade)[..., None]
    # Dark clumps about the helipad's size: from high above they look like it.
    area = (n * _COLOUR_TEXEL_M) ** 2
    count = int(rng.poisson(world.scenario.surface.patches_per_100m2 * area / 100.0))
    mask = np.zeros((n, n), np.uint8)
    core = np.zeros((n, n), np.uint8)
    ppm = 1.0 / _COLOUR_TEXEL_M
    for _ in range(count):
        cx, cy = rng.uniform(0, n, size=2)
        r = rng.uniform(0.45, 0.8) * ppm
        k = int(rng.integers(6, 11))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = r * rng.uniform(0.75, 1.1, k)
        for dx in (-n, 0, n):  # wrap around the tile's edges
            for dy in (-n, 0, n):
                if not (-2 * r < cx + dx < n + 2 * r and -2 * r < cy + dy < n + 2 * r):
                    continue
                pts = np.stack([cx + dx + rad * np.cos(ang), cy + dy + rad * np.sin(ang)], 1)
                cv2.fillPoly(mask, [np.round(pts * 16).astype(np.int32)], 255, cv2.LINE_AA, 4)
                if rng.uniform() < 0.6:
                    c = (round((cx + dx) * 16), round((cy + dy) * 16))
                    cv2.circle(core, c, round(0.3 * r * 16), 255, -1, cv2.LINE_AA, 4)
    m = cv2.GaussianBlur(mask, (0, 0), 0.8).astype(np.float32)[..., None] / 255.0
    c = cv2.GaussianBlur(core, (0, 0), 0.8).astype(np.float32)[..., None] / 255.0
    dark = _rgb_to_bgr((30, 46, 22))
    straw = _rgb_to_bgr((120, 112, 70))
    colour = colour * (1 - m) + dark[None, None, :] * m
    colour = colour * (1 - c) + straw[None, None, :] * c
    bgra = np.empty((n, n, 4), np.uint8)
    bgra[..., :3] = np.clip(colour + 0.5, 0, 255).astype(np.uint8)
    bgra[..., 3] = 255
    return detail, bgra


# ============================================================================ sprites


@dataclass
class _Body:
    """A drawable object on the plane through its top centre: flat convex polygons, an
    optional sprite (centred), and the planform whose prism makes its side and shadow."""

    kind: str  # "target" | "asv" | "buoy" | "debris"
    index: int | None  # decoy index
    polys: list  # [(polygon (N, 2) in the top's frame, BGR)], drawn in order
    sprite: _Mip | None
    extent_m: tuple[float, float]  # the sprite's metric size along the top's x and y
    outline: np.ndarray | None  # (N, 2) planform, for the side and shadow; None: flat
    side_bgr: tuple[float, float, float]
    bound_m: float  # radius that contains the object and its shadow

    def __post_init__(self):
        # All polygons' vertices in one array, projected together each frame.
        self.poly_pts = np.concatenate([p for p, _, _ in self.polys]) if self.polys else None
        self.poly_dirs = np.concatenate([d for _, d, _ in self.polys]) if self.polys else None
        ends = np.cumsum([len(p) for p, _, _ in self.polys])
        self.poly_slices = [
            slice(e - len(p), e) for e, (p, _, _) in zip(ends, self.polys, strict=True)
        ]


class _BodyPoints:
    """A body's points in its top's frame (metres), projected together each frame
    (:meth:`DownCameraRenderer._body_pixels`): its planform (``n_out`` points), its
    polygons' vertices (with their inset directions in ``dirs``, None without polygons),
    its sprite's corners and, for the target, the helipad's centre and corners."""

    __slots__ = ("corners", "dirs", "local", "n_out", "outline", "polys", "truth")

    def __init__(self, body: _Body, helipad_square: np.ndarray | None = None):
        outline = body.outline if body.outline is not None else np.zeros((0, 2))
        polys = body.poly_pts if body.poly_pts is not None else np.zeros((0, 2))
        ex, ey = body.extent_m
        corners = np.array([[-ex, ey], [ex, ey], [ex, -ey], [-ex, -ey]]) / 2
        parts = [outline, polys, corners]
        if helipad_square is not None:
            parts.append(np.vstack([np.zeros((1, 2)), helipad_square]))
        self.local = np.concatenate(parts).astype(np.float64)
        self.outline = outline
        n, m = len(outline), len(polys)
        self.n_out = n
        self.polys = slice(n, n + m)
        self.corners = slice(n + m, n + m + 4)
        self.truth = slice(n + m + 4, n + m + 9) if helipad_square is not None else None
        self.dirs = None
        if m:
            self.dirs = np.zeros_like(self.local)
            self.dirs[self.polys] = body.poly_dirs


def _sprite_frame(length_m: float, width_m: float, ppm: float, multiple: int = 32):
    cols = int(math.ceil(length_m * ppm / multiple) * multiple + multiple)
    rows = int(math.ceil(width_m * ppm / multiple) * multiple + multiple)
    return cols, rows


def _deck_to_texel(pts_m: np.ndarray, cols: int, rows: int, ppm: float) -> np.ndarray:
    """Deck metres (x bow, y port) -> sprite texel coordinates (col right = bow, row down = starboard)."""
    col = ppm * (pts_m[:, 0] + cols / (2 * ppm)) - 0.5
    row = ppm * (rows / (2 * ppm) - pts_m[:, 1]) - 0.5
    return np.stack([col, row], axis=1)


def _platform_design(
    rng: np.random.Generator,
    length_m: float,
    width_m: float,
    shape: str,
    hull_rgb,
    helipad_size_m: float | None,
) -> tuple[list, _Mip | None, float, np.ndarray]:
    """The deck of an ASV (or of a structure on grass) seen from above.

    Returns the flat parts as convex polygons in the deck frame with their BGR colours,
    in drawing order (the hull's edge, the deck inside its 5 cm gunwale, equipment fore
    and aft, a hatch), the helipad's pattern (a grey mip-map of the square drawn by
    :func:`helipad_pattern`, centred on the deck; drawn by
    :meth:`DownCameraRenderer._draw_helipad`) or None, the side in metres of the square
    with a 16-texel margin (the box of the target when its top is flat), and the hull's
    planform.
    """
    outline = hull_outline(length_m, width_m, shape)
    hull = _rgb_to_bgr(hull_rgb)
    deck = hull * 0.93
    polys = [_poly(outline, hull * 0.6), _poly(_inset_convex(outline, 0.05), deck)]
    # Equipment fore and aft of the centre (hatches, boxes, a solar panel).
    keep_clear = (helipad_size_m or 0.0) / 2 + 0.12
    zones = [(keep_clear, 0.5 * length_m - 0.3 * length_m * (shape == "boat") - 0.05)]
    zones.append((-(0.5 * length_m - 0.08), -keep_clear))
    palette = [(55, 55, 58), (95, 48, 25), (165, 165, 160), (40, 40, 40), (60, 90, 150)]
    for lo, hi in zones:
        if hi - lo < 0.15:
            continue
        for _ in range(int(rng.integers(0, 3))):
            w = rng.uniform(0.12, min(0.6, hi - lo))
            h = rng.uniform(0.12, 0.7 * width_m)
            x = rng.uniform(lo, hi - w)
            y = rng.uniform(-0.4 * width_m, 0.4 * width_m - h)
            box = np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]])
            polys.append(_poly(box, palette[int(rng.integers(len(palette)))]))
    if helipad_size_m is None and rng.uniform() < 0.6:  # a decoy's centre: a hatch
        side = rng.uniform(0.4, 0.8) * min(width_m, 0.4 * length_m)
        sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * side / 2
        polys.append(_poly(sq, deck * 0.8))
        polys.append(_poly(sq * 0.85, deck * 0.95))
    if helipad_size_m is None:
        return polys, None, 0.0, outline
    side_px = max(32, round(_SPRITE_PPM * helipad_size_m / 32) * 32)
    ppm = side_px / helipad_size_m
    margin = 16  # the extent: the square and 16 texels around it (the sprite's box)
    pad = helipad_pattern(side_px).astype(np.float32)
    grey = np.clip(18.0 + pad * ((238.0 - 18.0) / 255.0) + 0.5, 0, 255).astype(np.uint8)
    return polys, _Mip(grey, ppm, levels=6), (side_px + 2 * margin) / ppm, outline


def _buoy_sprite(radius_m: float, rgb, sun_enu: np.ndarray) -> tuple[_Mip, tuple[float, float]]:
    """The top of a buoy: a disc shaded as a shallow dome lit by the sun, with a dark rim."""
    ppm = _SPRITE_PPM
    cols, rows = _sprite_frame(2 * radius_m, 2 * radius_m, ppm)
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
    x = ((xx + 0.5) - cols / 2) / (radius_m * ppm)
    y = -((yy + 0.5) - rows / 2) / (radius_m * ppm)
    r2 = x**2 + y**2
    nz = np.sqrt(np.clip(1 - 0.35 * r2, 0.05, 1))
    lambert = np.clip((0.35 * x * sun_enu[0] + 0.35 * y * sun_enu[1] + nz * sun_enu[2]), 0, 1)
    shade = 0.45 + 0.55 * lambert / max(sun_enu[2], 0.2)
    bgr = _rgb_to_bgr(rgb)[None, None, :] * np.clip(shade, 0, 1.15)[..., None]
    rim = (r2 > 0.85**2) & (r2 <= 1.0)
    bgr[rim] *= 0.6
    alpha = np.zeros((rows, cols), np.uint8)
    cv2.circle(
        alpha,
        (round((cols / 2 - 0.5) * 16), round((rows / 2 - 0.5) * 16)),
        round(radius_m * ppm * 16),
        255,
        -1,
        cv2.LINE_AA,
        4,
    )
    return _Mip(_premultiply(bgr, alpha), ppm, levels=6), (cols / ppm, rows / ppm)


def _debris_sprite(rng: np.random.Generator, radius_m: float, rgb) -> tuple[_Mip, tuple]:
    """Floating debris: an irregular flat blob with some texture."""
    ppm = _SPRITE_PPM
    cols, rows = _sprite_frame(2 * radius_m, 2 * radius_m, ppm)
    k = int(rng.integers(7, 13))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    rad = radius_m * rng.uniform(0.55, 1.0, k)
    pts = np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
    alpha = np.zeros((rows, cols), np.uint8)
    tex = _deck_to_texel(pts, cols, rows, ppm)
    cv2.fillPoly(alpha, [np.round(tex * 16).astype(np.int32)], 255, cv2.LINE_AA, 4)
    grain = _spectral_field(
        rng, max(rows, cols), 1 / ppm, lambda kx, ky: np.exp(-((np.hypot(kx, ky) / 40.0) ** 2))
    )[:rows, :cols]
    bgr = _rgb_to_bgr(rgb)[None, None, :] * (1.0 + 0.12 * grain)[..., None]
    return _Mip(_premultiply(bgr, alpha), ppm, levels=6), (cols / ppm, rows / ppm)


class SceneAppearance:
    """The textures and sprites of one world, synthesised from ``world.appearance_seed``.

    Built once per world and shared by its renderers (:func:`scene_appearance`); it takes
    about half a second and ~30 MB.
    """

    def __init__(self, world: World):
        rng = np.random.default_rng([world.appearance_seed, 0])
        scenario = world.scenario
        self.is_sea = world.is_sea
        #: transient whitecap layers (coverage mips), or empty: see DownCameraRenderer._whitecaps
        self.whitecaps: list[_Mip] = []
        self.whitecap_blocks: list[np.ndarray] = []
        self._whitecap_seed = world.appearance_seed
        self._whitecap_offsets: dict[tuple[int, int], tuple[float, float]] = {}
        if world.is_sea:
            sea = world.sea
            assert sea is not None
            self.detail_tile, colour, caps = _sea_textures(rng, world, sea)
            if caps is not None:  # transient layers, each breaking anew every period
                layers = [caps]
                wd = world.wave_direction_rad
                wave_dir = np.array([math.cos(wd), math.sin(wd)])
                cover = sea.whitecap_fraction / (_WHITECAP_LAYERS * _WHITECAP_MEAN_LIFE)
                for k in range(1, _WHITECAP_LAYERS):
                    more = np.random.default_rng([world.appearance_seed, 3, k])
                    layers.append(_whitecap_layer(more, _TILE, wave_dir, cover))
                self.whitecaps = [_Mip(f, 1 / _COLOUR_TEXEL_M, levels=6) for f in layers]
                b = _WHITECAP_BLOCK
                #: per layer, which blocks of b x b texels hold foam (views without skip it)
                self.whitecap_blocks = [
                    f.reshape(_TILE // b, b, _TILE // b, b).max(axis=(1, 3)) > 0 for f in layers
                ]
            wd = world.wave_direction_rad
            lam = _detail_wavelength(sea)
            c = math.sqrt(9.81 * lam / (2 * math.pi)) if sea.state > 0 else 0.2
            self.detail_velocity = c * np.array([math.cos(wd), math.sin(wd)])
            self.colour_velocity = 0.03 * np.asarray(scenario.wind.mean_mps, dtype=np.float64)
        else:
            self.detail_tile, colour = _grass_textures(rng, world)
            self.detail_velocity = np.zeros(2)
            self.colour_velocity = np.zeros(2)
        self.detail = _Mip(self.detail_tile, 1 / _DETAIL_TEXEL_M, levels=7)
        self.colour = _Mip(colour, 1 / _COLOUR_TEXEL_M, levels=6)
        self.bodies: list[_Body] = []
        target = scenario.target
        sun = world.sun_direction_enu
        shadow_len = 1.0 / math.tan(math.asin(min(1.0, sun[2])))
        polys, sprite, side_m, outline = _platform_design(
            rng,
            target.length_m,
            target.width_m,
            world.hull_shape,
            target.hull_color,
            target.helipad_size_m,
        )
        side = tuple(float(v) for v in _rgb_to_bgr(target.hull_color) * 0.55)
        bound = math.hypot(target.length_m, target.width_m) / 2 + target.deck_height_m * (
            shadow_len + 1
        )
        self.bodies.append(
            _Body(
                "target",
                None,
                polys,
                sprite,
                (side_m, side_m),
                outline,
                side,
                bound + 3.0,
            )
        )
        for k, d in enumerate(scenario.decoys):
            height = d.deck_height_m or 0.0
            polys, sprite, extent = [], None, (0.0, 0.0)
            if d.kind == "asv":
                polys, _, _, outline = _platform_design(
                    rng, d.length_m, d.width_m, world.hull_shape, d.hull_color, None
                )
                side = tuple(float(v) for v in _rgb_to_bgr(d.hull_color) * 0.55)
                bound = math.hypot(d.length_m, d.width_m) / 2
            elif d.kind == "buoy":
                sprite, extent = _buoy_sprite(d.radius_m, d.color, sun)
                angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
                outline = d.radius_m * np.stack([np.cos(angles), np.sin(angles)], 1)
                side = tuple(float(v) for v in _rgb_to_bgr(d.color) * 0.5)
                bound = d.radius_m
            else:
                sprite, extent = _debris_sprite(rng, d.radius_m, d.color)
                outline, side, bound = None, (0.0, 0.0, 0.0), d.radius_m
            bound += height * (shadow_len + 1) + 3.0
            self.bodies.append(_Body(d.kind, k, polys, sprite, extent, outline, side, bound))
        # Sparkle of the glint: lognormal in the facet brightness, mean 1 (LUT value / 64).
        z = (np.arange(256) - float(self.detail_tile.mean())) / max(
            float(self.detail_tile.std()), 1e-6
        )
        sigma = (0.25, 0.7, 1.0, 1.0, 1.0, 1.0)[world.sea.state] if world.is_sea else 0.0
        self.sparkle_lut = np.clip(64.0 * np.exp(sigma * z - sigma**2 / 2), 0, 255).astype(np.uint8)


def _whitecap_offset(app: SceneAppearance, layer: int, cycle: int) -> tuple[float, float]:
    """Where whitecap ``layer`` breaks in its ``cycle``: a shift (m) of its tile, drawn from
    the world's appearance seed (the same for every renderer and run)."""
    key = (layer, cycle)
    hit = app._whitecap_offsets.get(key)
    if hit is None:
        if len(app._whitecap_offsets) > 256:
            app._whitecap_offsets.clear()
        rng = np.random.default_rng([app._whitecap_seed, 4, layer, cycle & 0xFFFFFFFF])
        period = _TILE * _COLOUR_TEXEL_M
        hit = app._whitecap_offsets[key] = tuple(rng.uniform(0.0, period, 2).tolist())
    return hit


def scene_appearance(world: World) -> SceneAppearance:
    """The world's :class:`SceneAppearance`, built on first use and kept with the world."""
    cache = world.__dict__.setdefault("_render_cache", {})
    if "appearance" not in cache:
        cache["appearance"] = SceneAppearance(world)
    return cache["appearance"]


# ============================================================================ downward


class DownCameraRenderer:
    """Frames of the UAV's gimbal-stabilised nadir camera (top of the image = UAV heading).

    ``shutter_s`` is the exposure time at ``exposure = 1`` (the blur length scales with
    it); ``noise`` adds the sensor's read noise (Gaussian, 2 DN); ``glint_gain`` scales the
    Cox-Munk glint (1 = physical: the sun's irradiance against a sea of ~65 DN). A camera
    with lens distortion (``camera.dist``) is rendered undistorted, then remapped.
    """

    def __init__(
        self,
        world: World,
        camera: PinholeCamera | None = None,
        *,
        shutter_s: float = 1 / 250,
        noise: bool = True,
        glint_gain: float = 1.0,
    ):
        if not isinstance(world, World):
            raise ValueError(f"world must be a World, got {type(world).__name__}")
        self.world = world
        self.camera = camera if camera is not None else downward_camera()
        if not isinstance(self.camera, PinholeCamera):
            raise ValueError(f"camera must be a PinholeCamera, got {type(self.camera).__name__}")
        if not (math.isfinite(shutter_s) and shutter_s >= 0):
            raise ValueError(f"shutter_s must be a finite number >= 0, got {shutter_s!r}")
        self.shutter_s = float(shutter_s)
        self.noise = bool(noise)
        self.glint_gain = float(glint_gain)
        self.appearance = scene_appearance(world)
        self._pad_cache: dict = {}
        self._sprite_levels: dict = {}
        self._scratch = _Scratch()
        self._glint_key, self._glint_last = None, None
        cam = self.camera
        self._noise = _noise_tile(
            np.random.default_rng([world.appearance_seed, 1]), 2.0, cam.width * cam.height * 3
        )
        self._size = (int(cam.width), int(cam.height))
        self._half = ((cam.width + 1) // 2, (cam.height + 1) // 2)
        self._up2 = np.array([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]])  # full pixel 2j = half pixel j
        self._focal = cam.focal_px
        self._has_dist = bool(np.any(cam.dist))
        self._intrinsics = tuple(float(v) for v in cam.K[[0, 1, 0, 1], [0, 1, 2, 2]])
        s = world.scenario.target.helipad_size_m
        self._helipad_square = (
            np.array([[-1, 1], [1, 1], [1, -1], [-1, -1]], dtype=np.float64) * s / 2
        ).T
        # Early rejection of far bodies (before their pose is computed): the horizontal
        # offset, per metre of depth, of the image's farthest corner.
        K = cam.K
        self._reach_per_m = math.hypot(
            max(K[0, 2], cam.width - K[0, 2]) / K[0, 0],
            max(K[1, 2], cam.height - K[1, 2]) / K[1, 1],
        )
        bound_gain = self._focal * math.hypot(1 / K[0, 0], 1 / K[1, 1])
        # Heave is a sum of three sinusoids of std / 2.45 each (world._DeckMotion): 4 std
        # bounds it. Decoys do not move horizontally (World.decoy_pose3d).
        heave = 4.0 * world.sea.heave_std_m + 0.1 if world.sea is not None else 0.1
        # (body, its fixed (x, y) or None, lowest top, bound in the image, its points)
        self._bodies = []
        for body in self.appearance.bodies:
            if body.kind == "target":
                points = _BodyPoints(body, self._helipad_square.T)
                self._bodies.append((body, None, 0.0, 0.0, points))
            else:
                d = world.scenario.decoys[body.index]
                z_min = min(0.0, d.deck_height_m or 0.0) - heave
                xy = (float(d.position[0]), float(d.position[1]))
                bound = body.bound_m * bound_gain + 1.0
                self._bodies.append((body, xy, z_min, bound, _BodyPoints(body)))
        sun = world.sun_direction_enu
        self._along = (sun / max(sun[2], 1e-6))[None, :]  # shadow offset per metre of height
        self._shadow_dn = round(255 * (0.3 if world.is_sea else 0.5))  # shade in shadows
        # Rays of a coarse grid (about every 16th pixel), at the pixel centres that
        # cv2.resize aligns with the grid's samples when it upsamples to the full frame.
        gw, gh = (cam.width + 15) // 16, (cam.height + 15) // 16
        sx, sy = cam.width / gw, cam.height / gh
        gx, gy = np.meshgrid((np.arange(gw) + 0.5) * sx - 0.5, (np.arange(gh) + 0.5) * sy - 0.5)
        nrm = cam.undistort_points(np.stack([gx.ravel(), gy.ravel()], 1))
        rays = np.concatenate([nrm, np.ones((len(nrm), 1))], 1)
        self._rays = (rays / np.linalg.norm(rays, axis=1, keepdims=True)).T  # (3, N), camera
        self._grid = (gw, gh)
        self._distortion_map = None
        if np.any(cam.dist):
            # Render undistorted, then remap: each output pixel reads its undistorted position.
            xs, ys = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
            n = cam.undistort_points(np.stack([xs.ravel(), ys.ravel()], 1))
            u = cam.K[0, 0] * n[:, 0] + cam.K[0, 2]
            v = cam.K[1, 1] * n[:, 1] + cam.K[1, 2]
            m = np.stack([u, v], 1).reshape(cam.height, cam.width, 2).astype(np.float32)
            self._distortion_map = cv2.convertMaps(m, None, cv2.CV_16SC2)

    # --------------------------------------------------------------- geometry

    def _pixel_to_ground(self, cx: float, cy: float, a: float, s: float, c: float):
        """The affine pixel (u, v, 1) -> ENU (x, y) on the plane ``a`` metres below the
        camera at (cx, cy), image top along the yaw of sine ``s`` and cosine ``c``: its two
        rows."""
        fx, fy, u0, v0 = self._intrinsics
        return (
            (s * a / fx, -c * a / fy, cx - s * a * u0 / fx + c * a * v0 / fy),
            (-c * a / fx, -s * a / fy, cy + c * a * u0 / fx + s * a * v0 / fy),
        )

    def _project(self, R_cam: np.ndarray, C: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) of ENU points (N, 3), undistorted (distortion is applied last)."""
        p = (pts - C) @ R_cam.T
        fx, fy, cx, cy = self._intrinsics
        z = p[:, 2]
        out = np.empty((len(p), 2))
        out[:, 0] = fx * p[:, 0] / z + cx
        out[:, 1] = fy * p[:, 1] / z + cy
        return out

    def _texture(self, mip: _Mip, px_m: float, ground, sx: float, sy: float, dsize, dst):
        """Warp the periodic layer ``mip`` into ``dst`` (``dsize``) by ``ground`` (the
        pixel -> ENU affine's rows), the layer shifted by (sx, sy) metres."""
        k = mip.level(1.0 / px_m)
        tpm = mip.texels_per_m[k]
        img, n, pad = self._padded(mip, k, dsize)
        # ENU -> texel: col = (x - sx) tpm - 0.5, row = -(y - sy) tpm - 0.5 (periodic).
        (g00, g01, g02), (g10, g11, g12) = ground
        a00, a01, a02 = tpm * g00, tpm * g01, tpm * g02 + (-sx * tpm - 0.5)
        a10, a11, a12 = -tpm * g10, -tpm * g11, -tpm * g12 + (sy * tpm - 0.5)
        # Move the view's centre into the central period of the padded tile: the whole view
        # then reads inside the image (OpenCV's border handling is ~4x slower). (A shift
        # by whole periods: the tile is periodic.)
        cw, ch = dsize[0] / 2, dsize[1] / 2
        a02 += pad - math.floor((a00 * cw + a01 * ch + a02) / n) * n
        a12 += pad - math.floor((a10 * cw + a11 * ch + a12) / n) * n
        return cv2.warpAffine(
            img,
            np.array([[a00, a01, a02], [a10, a11, a12]]),
            dsize,
            dst=dst,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,  # never reached; twice as fast as BORDER_WRAP
        )

    def _padded(self, mip: _Mip, k: int, dsize) -> tuple[np.ndarray, int, int]:
        """Mip level ``k`` of a periodic tile, wrapped out by half the view's diagonal; the
        tile's period and the padding, in texels."""
        key = (id(mip), k, dsize)
        hit = self._pad_cache.get(key)
        if hit is None:
            pad = math.ceil(_MAX_TEXELS_PER_PX * math.hypot(*dsize) / 2) + 2
            img = mip.levels[k]
            n = img.shape[0]
            reps = 1 + 2 * math.ceil(pad / n)
            tiled = np.tile(img, (reps, reps) + (1,) * (img.ndim - 2))
            start = (reps // 2) * n - pad
            stop = start + n + 2 * pad
            hit = self._pad_cache[key] = (
                np.ascontiguousarray(tiled[start:stop, start:stop]),
                n,
                pad,
            )
        return hit

    def _whitecaps(self, colour: np.ndarray, t: float, px_m: float, ground_h, exposure: float):
        """Blend the transient whitecaps into the half-resolution ``colour`` (in place): each
        layer breaks every _WHITECAP_PERIOD_S at a new place (its tile shifted), out of step
        with the others, and drifts with the surface. Only the region of the view under the
        layers' foam blocks is warped and blended."""
        app, buf = self.appearance, self._scratch
        cvx, cvy = app.colour_velocity.tolist()
        live, box = [], None
        for k, mip in enumerate(app.whitecaps):
            life = t / _WHITECAP_PERIOD_S + k / len(app.whitecaps)
            cycle = math.floor(life)
            level = _whitecap_life(life - cycle)
            if level < 0.01:
                continue
            ox, oy = _whitecap_offset(app, k, cycle)
            shift = (cvx * t + ox, cvy * t + oy)
            region = self._foam_region(app.whitecap_blocks[k], ground_h, *shift)
            if region is None:
                continue
            live.append((mip, level, shift))
            box = region if box is None else (
                min(box[0], region[0]), min(box[1], region[1]),
                max(box[2], region[2]), max(box[3], region[3]),
            )  # fmt: skip
        if box is None:
            return
        # The layers at quarter resolution (foam patches are metres across), over the box
        # rounded out to even half pixels; quarter pixel j sits at half pixel 2 j + 0.5,
        # where cv2.resize by 2 puts it.
        x0, y0 = box[0] // 2 * 2, box[1] // 2 * 2
        wq, hq = (box[2] - x0 + 1) // 2, (box[3] - y0 + 1) // 2
        (g00, g01, g02), (g10, g11, g12) = ground_h
        ox, oy = x0 + 0.5, y0 + 0.5
        ground_q = (
            (2 * g00, 2 * g01, g00 * ox + g01 * oy + g02),
            (2 * g10, 2 * g11, g10 * ox + g11 * oy + g12),
        )
        cover = None
        for k, (mip, level, (sx, sy)) in enumerate(live):
            layer = self._texture(
                mip, 4 * px_m, ground_q, sx, sy, (wq, hq), buf.get(f"w{k}", (hq, wq))
            )
            if cover is None:
                cover = cv2.convertScaleAbs(layer, dst=buf.get("wq", (hq, wq)), alpha=level)
            else:
                cv2.addWeighted(cover, 1.0, layer, level, 0.0, dst=cover)
        if not cv2.countNonZero(cover):
            return
        hw, hh = self._half
        w, h = min(2 * wq, hw - x0), min(2 * hq, hh - y0)
        cover = cv2.resize(cover, (2 * wq, 2 * hq), dst=buf.get("wc", (2 * hq, 2 * wq)),
                           interpolation=cv2.INTER_LINEAR)[:h, :w]  # fmt: skip
        x, y, w, h = cv2.boundingRect(cover)  # tighter still: where the foam is
        if w == 0:
            return
        cover = cover[y : y + h, x : x + w]
        roi = colour[y0 + y : y0 + y + h, x0 + x : x0 + x + w]
        # colour = colour (1 - cover) + foam cover
        foam = cv2.cvtColor(cover, cv2.COLOR_GRAY2BGR, dst=buf.get("w3", (h, w, 3)))
        lit = cv2.multiply(foam, tuple((_FOAM_BGR * exposure).tolist()), scale=1 / 255)
        cv2.bitwise_not(foam, dst=foam)
        cv2.multiply(roi, foam, dst=roi, scale=1 / 255)
        cv2.add(roi, lit, dst=roi)

    def _foam_region(self, blocks: np.ndarray, ground_h, sx: float, sy: float):
        """The half-resolution region (x0, y0, x1, y1) under the foam blocks of a whitecap
        layer (its tile shifted by (sx, sy) metres) in the view whose pixel -> ENU affine is
        ``ground_h``, or None when no foam block meets the view."""
        (g00, g01, g02), (g10, g11, g12) = ground_h
        hw, hh = self._half
        tpm = 1.0 / _COLOUR_TEXEL_M
        # pixel (u, v) -> texel (col, row) = A (u, v) + c, as _texture maps it
        a00, a01, a10, a11 = tpm * g00, tpm * g01, -tpm * g10, -tpm * g11
        c0, r0 = (g02 - sx) * tpm - 0.5, -(g12 - sy) * tpm - 0.5
        corners = ((0, 0), (hw, 0), (0, hh), (hw, hh))
        cols = [a00 * u + a01 * v + c0 for u, v in corners]
        rows = [a10 * u + a11 * v + r0 for u, v in corners]
        b, n = _WHITECAP_BLOCK, blocks.shape[0]
        # blocks touched, one more each side (the bilinear footprint), unwrapped
        bc0, bc1 = math.floor(min(cols) / b) - 1, math.floor(max(cols) / b) + 1
        br0, br1 = math.floor(min(rows) / b) - 1, math.floor(max(rows) / b) + 1
        if bc1 - bc0 + 1 >= n or br1 - br0 + 1 >= n:
            return (0, 0, hw, hh)
        ci = np.arange(bc0, bc1 + 1)
        ri = np.arange(br0, br1 + 1)
        rr, cc = np.nonzero(blocks[np.ix_(ri % n, ci % n)])
        if not len(rr):
            return None
        # the occupied blocks' texel box, back to pixels (its corners, inverse affine)
        tc0, tc1 = ci[cc.min()] * b - 1.0, (ci[cc.max()] + 1) * b + 1.0
        tr0, tr1 = ri[rr.min()] * b - 1.0, (ri[rr.max()] + 1) * b + 1.0
        det = a00 * a11 - a01 * a10
        us, vs = [], []
        for col, row in ((tc0, tr0), (tc1, tr0), (tc0, tr1), (tc1, tr1)):
            dc, dr = col - c0, row - r0
            us.append((a11 * dc - a01 * dr) / det)
            vs.append((-a10 * dc + a00 * dr) / det)
        x0, x1 = max(0, math.floor(min(us)) - 1), min(hw, math.ceil(max(us)) + 2)
        y0, y1 = max(0, math.floor(min(vs)) - 1), min(hh, math.ceil(max(vs)) + 2)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1, y1)

    def _glint(self, yaw_rad: float, exposure: float):
        """The mean glint at half resolution (uint8, DN / 2) and the region where it shows,
        or None. It depends only on the yaw (the camera is nadir): computed per 0.25 deg of
        yaw, at most 0.6 px off at the image's edge, and kept for the next frame."""
        sea = self.world.sea
        if sea is None or self.glint_gain <= 0:
            return None
        step = math.radians(0.25)
        key = (round((yaw_rad % (2 * math.pi)) / step), exposure)
        if key == self._glint_key:
            return self._glint_last
        coarse = self._glint_coarse(nadir_rotation(key[0] * step), exposure, sea)
        result = None
        if coarse is not None:
            # At half resolution, where half pixel j is full pixel 2j: the
            # coarse sample k sits at full pixel (k + 0.5) W / gw - 0.5.
            hw, hh = self._half
            gw, gh = self._grid
            W, H = self._size
            sx, sy = W / gw, H / gh
            A = np.array([[2 / sx, 0.0, 0.5 / sx - 0.5], [0.0, 2 / sy, 0.5 / sy - 0.5]])
            g = cv2.warpAffine(
                coarse, A, (hw, hh), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                borderMode=cv2.BORDER_REPLICATE,
            )  # fmt: skip
            rows = np.flatnonzero(coarse.max(axis=1))
            cols = np.flatnonzero(coarse.max(axis=0))
            x0, x1 = max(0, int((cols[0] - 1) * sx / 2)), min(hw, int((cols[-1] + 2) * sx / 2) + 1)
            y0, y1 = max(0, int((rows[0] - 1) * sy / 2)), min(hh, int((rows[-1] + 2) * sy / 2) + 1)
            result = (np.ascontiguousarray(g[y0:y1, x0:x1]), (x0, y0, x1, y1))
        self._glint_key, self._glint_last = key, result
        return result

    def _glint_coarse(self, R_cam: np.ndarray, exposure: float, sea: SeaState):
        """Cox-Munk mean sun glint on the coarse ray grid (uint8, DN / 2), or None if negligible."""
        s = R_cam @ self.world.sun_direction_enu
        v = -self._rays  # towards the camera
        h = v + s[:, None]
        h /= np.linalg.norm(h, axis=0, keepdims=True)
        cos_b = np.clip(-h[2], 1e-3, 1.0)  # facet normal vs up (camera -z)
        cos_v = np.clip(-v[2], 1e-3, 1.0)
        cos_w = np.clip(np.sum(v * h, axis=0), 0.0, 1.0)
        sig2 = sea.slope_variance
        tan2 = 1.0 / cos_b**2 - 1.0
        cos4 = cos_b**4
        p = np.exp(-tan2 / sig2) / (math.pi * sig2 * cos4)
        rho = 0.0209 + 0.9791 * (1.0 - cos_w) ** 5
        # L_glint / L_sea = E_sun rho p / (4 cos_v cos^4 b) / L_sea, E_sun / L_sea ~ 143 sr.
        dn = 65.0 * 35.7 * rho * p / (cos_v * cos4) * exposure * self.glint_gain
        if float(dn.max()) < 4.0:
            return None
        gw, gh = self._grid
        return np.clip(dn.reshape(gh, gw) / 2, 0, 255).astype(np.uint8)  # half scale: to 510 DN

    # --------------------------------------------------------------- render

    def render(
        self,
        t: float,
        position_enu,
        yaw_rad: float,
        velocity_enu,
        rng: np.random.Generator,
        *,
        exposure: float = 1.0,
    ) -> tuple[np.ndarray, DownTruth]:
        """The frame ``(H, W, 3) uint8 BGR`` seen at time ``t`` from ``position_enu`` (3,)
        ENU m (z above the datum), image top along ``yaw_rad``, moving at ``velocity_enu``
        (2,) or (3,) m/s; and its :class:`DownTruth`. ``rng`` draws the sensor noise;
        ``exposure`` scales gain and shutter time (1 = nominal)."""
        C = _as_vector(position_enu, 3, "position_enu")
        vel = np.asarray(velocity_enu, dtype=np.float64).ravel()
        if vel.shape not in ((2,), (3,)) or not all(map(math.isfinite, vel.tolist())):
            raise ValueError(f"velocity_enu must be 2 or 3 finite numbers, got {velocity_enu!r}")
        if not (math.isfinite(yaw_rad)):
            raise ValueError(f"yaw_rad must be finite, got {yaw_rad!r}")
        if not (math.isfinite(exposure) and exposure > 0):
            raise ValueError(f"exposure must be a finite number > 0, got {exposure!r}")
        world, app = self.world, self.appearance
        cx, cy, cz = C.tolist()
        if cz <= 0.05:  # in the water (after a crash) or in the grass: nothing to see
            frame = np.full((self._size[1], self._size[0], 3), 12, np.uint8)
            if self.noise:
                _add_noise(frame, self._noise, rng)
            decoys = (None,) * len(world.scenario.decoys)
            return frame, DownTruth(None, 0.0, False, False, None, decoys)
        t = float(t)
        W, H = self._size
        hw, hh = self._half
        f = self._focal
        R_cam = nadir_rotation(yaw_rad)
        sin_yaw, cos_yaw = math.sin(yaw_rad), math.cos(yaw_rad)
        px_m = cz / f  # ground sampling distance at the datum

        # Surface: fine layer at full resolution times colour layer at half resolution.
        buf = self._scratch
        ground = self._pixel_to_ground(cx, cy, cz, sin_yaw, cos_yaw)
        (dvx, dvy), (cvx, cvy) = app.detail_velocity.tolist(), app.colour_velocity.tolist()
        detail = self._texture(
            app.detail, px_m, ground, dvx * t, dvy * t, (W, H), buf.get("d", (H, W))
        )
        # Half-resolution pixel j is full-resolution pixel 2j.
        (g00, g01, g02), (g10, g11, g12) = ground
        ground_h = ((2 * g00, 2 * g01, g02), (2 * g10, 2 * g11, g12))
        colour = self._texture(
            app.colour, 2 * px_m, ground_h, cvx * t, cvy * t, self._half, buf.get("h4", (hh, hw, 4))
        )
        colour = cv2.cvtColor(colour, cv2.COLOR_BGRA2BGR, dst=buf.get("h3", (hh, hw, 3)))
        if exposure != 1.0:
            cv2.convertScaleAbs(colour, dst=colour, alpha=exposure)
        if app.whitecaps:
            self._whitecaps(colour, t, px_m, ground_h, exposure)
        # The bodies in view, and their shadows on the surface (at half resolution: soft).
        helipad = world.helipad_pose(t)
        visible = []
        reach = self._reach_per_m
        for body, xy, z_min, bound, points in self._bodies:
            if xy is None:
                pose = helipad
            elif math.hypot(xy[0] - cx, xy[1] - cy) > (cz - z_min) * reach + bound:
                continue  # far outside the view whatever its deck motion
            else:
                pose = world.decoy_pose3d(body.index, t)
            if self._in_view(body, pose[0], cx, cy, cz, sin_yaw, cos_yaw):
                px = self._body_pixels(points, *pose, C, R_cam)
                visible.append((body, pose, points, px))
        glint = self._glint(yaw_rad, exposure)
        if glint is not None:  # glitter (at half resolution), then the shadows dim it too
            g, (x0, y0, x1, y1) = glint
            h, w = y1 - y0, x1 - x0
            # The wave facets at half resolution: the fine layer's Gaussian pyramid level
            # (half pixel j is full pixel 2j).
            facets = cv2.pyrDown(
                detail[2 * y0 : 2 * y1, 2 * x0 : 2 * x1], dst=buf.get("hd", (h, w)), dstsize=(w, h)
            )
            sparkle = cv2.LUT(facets, app.sparkle_lut, dst=facets)
            cv2.multiply(g, sparkle, dst=sparkle, scale=2 / 64)
            roi = colour[y0:y1, x0:x1]
            cv2.add(roi, cv2.cvtColor(sparkle, cv2.COLOR_GRAY2BGR, dst=buf.get("g3", (h, w, 3))),
                    dst=roi)  # fmt: skip
        self._shadows(colour, visible)
        # Motion blur over the shutter time, along the image velocity of the ground (None
        # below half a pixel).
        streak = self._streak(vel, sin_yaw, cos_yaw, cz, exposure)
        kernel = region = None
        by_layers = False
        if streak is not None:
            kernel = _line_kernel(streak)
            region = self._body_region(visible, kernel.shape[0] // 2)
            # Bodies over more than a quarter of the frame (low over a deck): the whole frame
            # is blurred at once, cheaper then than the layers and the bodies' region.
            rx0, ry0, rx1, ry1 = region[1] if region is not None else (0, 0, 0, 0)
            by_layers = (rx1 - rx0) * (ry1 - ry0) <= W * H // 4
        sharp = None
        if by_layers:
            # The surface is blurred layer by layer, before the layers are multiplied: the
            # fine layer at full resolution, the colour layer at half resolution by half the
            # streak (together a third of the values of the BGR frame). blur(colour detail)
            # = blur(colour) blur(detail) where the colour is even along the streak, as the
            # smooth half-resolution layer is. The bodies are drawn on the sharp surface and
            # blurred with it, around them only (_blur_bodies).
            sharp = (colour, detail)
            detail = cv2.filter2D(detail, -1, kernel, dst=buf.get("db", (H, W)))
            colour = cv2.filter2D(
                colour, -1, _line_kernel(streak / 2), dst=buf.get("hb", (hh, hw, 3))
            )
        colour = cv2.warpAffine(
            colour, self._up2, (W, H), dst=buf.get("c3", (H, W, 3)),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        detail3 = cv2.cvtColor(detail, cv2.COLOR_GRAY2BGR, dst=buf.get("d3", (H, W, 3)))
        frame = np.empty((H, W, 3), np.uint8)
        cv2.multiply(colour, detail3, dst=frame, scale=1 / 128)

        # Bodies: hull side, then the top (blurred by layers: drawn on the sharp surface around
        # them, then blurred into the frame).
        canvas = frame
        if by_layers and region is not None:
            canvas = self._sharp_canvas(sharp, region)
        target_box = None
        truth_px = None
        decoy_boxes: list = [None] * len(world.scenario.decoys)
        for body, pose, points, px in visible:
            box = self._draw_body(canvas, body, *pose, points, px, C, R_cam, exposure)
            if body.kind == "target":
                target_box = box
                truth_px = px[points.truth]
            else:
                decoy_boxes[body.index] = box
        if by_layers:
            if region is not None:
                self._blur_bodies(frame, canvas, region, kernel)
        elif kernel is not None:  # the whole frame at once
            frame = cv2.filter2D(frame, -1, kernel)
        if self._distortion_map is not None:
            frame = cv2.remap(frame, *self._distortion_map, cv2.INTER_LINEAR)
        if self.noise:
            _add_noise(frame, self._noise, rng)
        return frame, self._truth(helipad, C, R_cam, target_box, decoy_boxes, truth_px)

    def _streak(self, vel: np.ndarray, s: float, c: float, cz: float, exposure: float):
        """The motion blur's streak in the image (x, y pixels) over the shutter time, moving
        at ``vel`` (ENU m/s) ``cz`` metres above the datum with the yaw's sine and cosine
        ``s``, ``c``; None when it is shorter than half a pixel (or the UAV is still)."""
        vx, vy = vel[:2].tolist()
        if not (vx or vy):
            return None
        # -(R_cam[:2, :2] @ v) f / z: the ground's image velocity.
        shutter = self.shutter_s * exposure
        v_img = np.array([-(s * vx - c * vy), c * vx + s * vy]) * (self._focal / cz)
        if math.hypot(*v_img.tolist()) * shutter < 0.5:
            return None
        return v_img * shutter

    def _body_region(self, visible, half: int):
        """With motion blur by a kernel of ``half`` pixels a side: the regions (x0, y0, x1, y1)
        that the blur of the visible bodies writes (their box grown by ``half``) and reads
        (grown by ``half`` again), clipped to the image; None if no body is drawn in it."""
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

    def _sharp_canvas(self, sharp, region) -> np.ndarray:
        """A full-frame buffer holding the sharp surface (``sharp``: the half-resolution
        colour and the fine layer, unblurred) over the read region of ``region``
        (:meth:`_body_region`), the same as the unblurred frame's there. Elsewhere it is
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

    def _blur_bodies(self, frame, canvas, region, kernel) -> None:
        """Blur the bodies drawn on the sharp ``canvas`` into ``frame``: ``region``, the
        regions that the blur writes and reads (:meth:`_body_region`). The read region's
        edges are reflected (as the image's are for the whole frame): inside the image,
        that reaches only pixels beyond the written region, within the kernel's half."""
        (ox0, oy0, ox1, oy1), (x0, y0, x1, y1) = region
        h, w = y1 - y0, x1 - x0
        blurred = cv2.filter2D(
            canvas[y0:y1, x0:x1], -1, kernel, dst=self._scratch.get("sb", (h, w, 3)),
            borderType=cv2.BORDER_REFLECT_101 | cv2.BORDER_ISOLATED,
        )  # fmt: skip
        frame[oy0:oy1, ox0:ox1] = blurred[oy0 - y0 : oy1 - y0, ox0 - x0 : ox1 - x0]

    def _in_view(self, body: _Body, centre, cx, cy, cz, s, c) -> bool:
        """Whether the body, below the camera at (cx, cy, cz) (yaw's sine and cosine
        ``s``, ``c``), has its bounding circle touching the image."""
        x, y, z = centre.tolist()
        depth = cz - z
        if depth <= 0.05:  # at or above the camera: cannot be seen
            return False
        W, H = self._size
        fx, fy, u0, v0 = self._intrinsics
        dx, dy = x - cx, y - cy
        u = u0 + fx * (s * dx - c * dy) / depth  # nadir_rotation's rows: (s, -c, 0), (-c, -s, 0)
        v = v0 + fy * (-c * dx - s * dy) / depth
        r = body.bound_m * self._focal / depth
        return -r <= u <= W + r and -r <= v <= H + r

    def _body_pixels(self, points: _BodyPoints, centre, R, C, R_cam) -> np.ndarray:
        """Pixels of a body's points at this pose (:class:`_BodyPoints`' order): its top's
        outline, polygons (moved in on the deck by OpenCV's anti-aliasing spill, ~0.65 px),
        sprite corners and truth points, then its waterline and its shadow's outline."""
        local = points.local
        if points.dirs is not None:
            local = local + (_AA_SPILL_PX * (C[2] - centre[2]) / self._focal) * points.dirs
        P = local @ R[:, :2].T + centre
        n = points.n_out
        if n:
            heading = math.atan2(R[1, 0], R[0, 0])
            c, s = math.cos(heading), math.sin(heading)
            cx, cy = centre[:2].tolist()
            base = points.outline @ np.array([[c, s, 0.0], [-s, c, 0.0]]) + (cx, cy, 0.0)
            top = P[:n]
            P = np.concatenate((P, base, top - top[:, 2:3] * self._along))
        return self._project(R_cam, C, P)

    def _shadows(self, colour: np.ndarray, visible) -> None:
        """Darken the half-resolution surface colour (BGR) in the bodies' shadows, cast along
        the sun."""
        hh, hw = colour.shape[:2]
        hulls = []
        for _, _, points, px in visible:
            n = points.n_out
            if n:  # the waterline and the shadow's outline; pixel 2j -> half pixel j
                k = len(points.local)
                hulls.append(_hull_xy((px[k : k + 2 * n] * 0.5).tolist()))
        if not hulls:
            return
        xs = [x for hull in hulls for x, _ in hull]
        ys = [y for hull in hulls for _, y in hull]
        x0, y0 = max(0, math.floor(min(xs)) - 1), max(0, math.floor(min(ys)) - 1)
        x1, y1 = min(hw, math.ceil(max(xs)) + 2), min(hh, math.ceil(max(ys)) + 2)
        if x1 <= x0 or y1 <= y0:
            return
        h, w = y1 - y0, x1 - x0
        mask = self._scratch.get("sh", (h, w))
        mask[:] = 0
        for hull in hulls:
            q = _fixed([(x - x0, y - y0) for x, y in hull])
            cv2.fillConvexPoly(mask, q, self._shadow_dn, lineType=cv2.LINE_AA, shift=4)
        keep = cv2.bitwise_not(mask, dst=mask)
        keep3 = cv2.cvtColor(keep, cv2.COLOR_GRAY2BGR, dst=self._scratch.get("sh3", (h, w, 3)))
        roi = colour[y0:y1, x0:x1]
        cv2.multiply(roi, keep3, dst=roi, scale=1 / 255)

    def _draw_body(self, frame, body: _Body, centre, R, points, px, C, R_cam, exposure):
        """Draw one object in view (hull side, then its top); return its clipped box or None.
        ``px``: :meth:`_body_pixels` at this pose."""
        W, H = self._size
        sun = self.world.sun_direction_enu
        # Lambert lighting of the (tilted) top: sun plus a fifth of it as skylight.
        light = (0.2 + max(0.0, float(R[:, 2] @ sun))) / (0.2 + sun[2]) * exposure
        n = points.n_out
        silhouette = None
        if n and centre[2] > 0.01:  # a flat top has no side
            k = len(points.local)
            silhouette = np.concatenate((px[:n], px[k : k + n]))  # the top and the waterline
            _fill_convex(frame, silhouette, tuple(v * exposure for v in body.side_bgr))
        if body.polys:
            q = np.round(px[points.polys] * 16).astype(np.int32)
            for sl, (_, _, bgr) in zip(body.poly_slices, body.polys, strict=True):
                colour = tuple(min(255.0, v * light) for v in bgr)
                cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)
        corners = px[points.corners]
        if body.kind == "target" and body.sprite is not None:
            self._draw_helipad(frame, body.sprite, centre, R, px[points.truth][1:], C, R_cam, light)
        elif body.sprite is not None:
            self._draw_sprite(frame, body, centre, R, corners, C, R_cam, light)
        return _clip_box(corners if silhouette is None else silhouette, W, H)

    def _draw_sprite(self, frame, body: _Body, centre, R, corners, C, R_cam, gain) -> None:
        """Warp a body's sprite by the homography of its plane into its image region
        (``corners``: the sprite's corners' pixels)."""
        W, H = self._size
        depth = C[2] - centre[2]
        k = body.sprite.level(self._focal / depth)
        key = (id(body), k)
        level = self._sprite_levels.get(key)
        if level is None:  # texel -> sprite metres
            img, tpm = body.sprite.levels[k], body.sprite.texels_per_m[k]
            ex, ey = body.extent_m
            T = np.array(
                [
                    [1 / tpm, 0.0, 0.5 / tpm - ex / 2],
                    [0.0, -1 / tpm, ey / 2 - 0.5 / tpm],
                    [0, 0, 1.0],
                ]
            )
            level = self._sprite_levels[key] = (img, T)
        img, T = level
        xs, ys = corners[:, 0].tolist(), corners[:, 1].tolist()
        x0, y0 = max(0, math.floor(min(xs))), max(0, math.floor(min(ys)))
        x1, y1 = min(W, math.ceil(max(xs)) + 1), min(H, math.ceil(max(ys)) + 1)
        if x1 <= x0 or y1 <= y0:
            return
        Hm = _plane_homography(self.camera.K, R_cam, R, (centre - C).tolist(), T, x0, y0)
        warped = cv2.warpPerspective(
            img,
            Hm,
            (x1 - x0, y1 - y0),
            dst=self._scratch.get("w4", (y1 - y0, x1 - x0, 4)),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0, 0),
        )
        _blend_premultiplied(frame[y0:y1, x0:x1], warped, self._scratch, gain)

    def _draw_helipad(self, frame, mip: _Mip, centre, R, corners, C, R_cam, gain) -> None:
        """Draw the helipad: its pattern warped by the homography of the deck's plane, over
        the square's exact coverage (an anti-aliased polygon moved in by OpenCV's spill:
        ``frame (1 - coverage) + gain pattern coverage``). ``corners``: its pixels."""
        W, H = self._size
        k = mip.level(self._focal / (C[2] - centre[2]))
        level = self._sprite_levels.get((id(mip), k))
        if level is None:  # texel -> metres on the deck
            img, tpm = mip.levels[k], mip.texels_per_m[k]
            s = self.world.scenario.target.helipad_size_m / 2
            T = np.array(
                [[1 / tpm, 0.0, 0.5 / tpm - s], [0.0, -1 / tpm, s - 0.5 / tpm], [0, 0, 1.0]]
            )
            level = self._sprite_levels[(id(mip), k)] = (img, T, int(img[0, 0]))
        img, T, edge_dn = level
        poly = corners.tolist()
        poly = _inset_xy(poly, min(_AA_SPILL_PX, 0.3 * _min_edge(poly)))
        xs, ys = [x for x, _ in poly], [y for _, y in poly]
        x0, y0 = max(0, math.floor(min(xs)) - 1), max(0, math.floor(min(ys)) - 1)
        x1, y1 = min(W, math.ceil(max(xs)) + 2), min(H, math.ceil(max(ys)) + 2)
        if x1 <= x0 or y1 <= y0:
            return
        h, w = y1 - y0, x1 - x0
        q = _fixed(poly)
        cv2.fillConvexPoly(frame, q, (0, 0, 0), cv2.LINE_AA, 4)  # frame (1 - coverage)
        buf = self._scratch
        cover = buf.get("pc", (h, w))
        cover[:] = 0
        q -= np.array([16 * x0, 16 * y0], np.int32)
        cv2.fillConvexPoly(cover, q, 255, cv2.LINE_AA, 4)
        Hm = _plane_homography(self.camera.K, R_cam, R, (centre - C).tolist(), T, x0, y0)
        pattern = cv2.warpPerspective(
            img, Hm, (w, h), dst=buf.get("pw", (h, w)), flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT, borderValue=edge_dn,
        )  # fmt: skip
        cv2.multiply(pattern, cover, dst=pattern, scale=gain / 255)
        roi = frame[y0:y1, x0:x1]
        cv2.add(
            roi, cv2.cvtColor(pattern, cv2.COLOR_GRAY2BGR, dst=buf.get("p3", (h, w, 3))), dst=roi
        )

    def _truth(self, helipad, C, R_cam, target_box, decoy_boxes, px=None) -> DownTruth:
        """The frame's :class:`DownTruth`; ``px``: the helipad's centre and corners' pixels
        (undistorted), if the target's were projected already."""
        world = self.world
        W, H = self._size
        centre, R = helipad
        s = world.scenario.target.helipad_size_m
        depth = C[2] - centre[2]
        if depth <= 0:
            return DownTruth(None, 0.0, False, False, target_box, tuple(decoy_boxes))
        if self._has_dist or px is None:
            pts = np.vstack([centre[None, :], centre + (R[:, :2] @ self._helipad_square).T])
            if self._has_dist:
                px = self.camera.project((pts - C) @ R_cam.T)
            else:
                px = self._project(R_cam, C, pts)
        corners = px[1:]
        inside = all(-0.5 <= u <= W - 0.5 and -0.5 <= v <= H - 0.5 for u, v in corners.tolist())
        in_view = _clip_box(corners, W, H) is not None
        return DownTruth(
            helipad_center_px=(float(px[0, 0]), float(px[0, 1])),
            helipad_radius_px=float(self._focal * RING_OUTER * s / depth),
            helipad_in_view=bool(in_view),
            helipad_fully_in_view=inside,
            target_box_px=target_box,
            decoy_boxes_px=tuple(decoy_boxes),
            helipad_corners_px=corners,
            helipad_distance_m=float(depth),
        )


def _plane_homography(K: np.ndarray, R_cam: np.ndarray, R: np.ndarray, d, T, x0: int, y0: int):
    """Texel -> pixel homography of a sprite on the plane through ``d`` (camera to its centre,
    ENU) spanned by ``R[:, 0]``, ``R[:, 1]``: ``K R_cam [R0 R1 d] T`` (``T``: texel -> metres,
    as ``[[a, 0, b], [0, -a, c], [0, 0, 1]]``), to the pixels of the region at (x0, y0).
    (In plain floats: a few products, cheaper than numpy's.)"""
    a, b, c = float(T[0, 0]), float(T[0, 2]), float(T[1, 2])
    (r00, r01, _), (r10, r11, _), (r20, r21, _) = R.tolist()
    cols = (  # [R0 R1 d] T, by columns
        (a * r00, a * r10, a * r20),
        (-a * r01, -a * r11, -a * r21),
        tuple(
            b * u + c * v + w for u, v, w in zip((r00, r10, r20), (r01, r11, r21), d, strict=True)
        ),
    )
    KR = (K @ R_cam).tolist()
    h0, h1, h2 = ([sum(r[k] * col[k] for k in range(3)) for col in cols] for r in KR)
    return np.array(
        [
            [u - x0 * w for u, w in zip(h0, h2, strict=True)],
            [v - y0 * w for v, w in zip(h1, h2, strict=True)],
            h2,
        ]
    )


def _line_kernel(extent_px: np.ndarray) -> np.ndarray:
    """A normalised, anti-aliased line kernel spanning the vector ``extent_px`` (motion blur):
    the mean of bilinear splats at evenly spaced points along it, at least four a pixel.
    (In plain floats: a few dozen splats, every blurred frame; numpy's per-element
    overhead would cost more than the blur's own arithmetic.)"""
    ex, ey = (float(v) for v in extent_px)
    length = math.hypot(ex, ey)
    half = math.ceil(length / 2) + 1
    size = 2 * half + 1
    n = max(2, math.ceil(length * 4))
    k = [0.0] * (size * size)  # row-major
    step = 1.0 / (n - 1)
    for i in range(n):
        a = i * step - 0.5 if i < n - 1 else 0.5  # np.linspace(-0.5, 0.5, n)
        x, y = half + a * ex, half + a * ey
        x0, y0 = math.floor(x), math.floor(y)
        fx, fy = x - x0, y - y0
        j = y0 * size + x0
        k[j] += (1 - fx) * (1 - fy)
        k[j + 1] += fx * (1 - fy)
        k[j + size] += (1 - fx) * fy
        k[j + size + 1] += fx * fy
    total = sum(k)
    return np.array([v / total for v in k], np.float32).reshape(size, size)


# ============================================================================ upward


def _cie_clear_sky(
    cos_z: np.ndarray, gamma: np.ndarray, sun_zenith: float, *, norm: float | None = None
) -> np.ndarray:
    """Relative luminance L / L_zenith of the CIE standard clear sky (ISO 15469, type 12).
    ``norm``: :func:`_cie_zenith` of ``sun_zenith``, if the caller keeps it."""
    if norm is None:
        norm = _cie_zenith(sun_zenith)
    return (_cie_indicatrix(gamma) * _cie_gradation(cos_z)) / norm


_CIE12 = (-1.0, -0.32, 10.0, -3.0, 0.45)  # a, b, c, d, e of the CIE clear sky, type 12


def _cie_indicatrix(g):
    """Scattering indicatrix of the angle ``g`` (rad) from the sun."""
    _, _, c, d, e = _CIE12
    return 1 + c * (np.exp(d * g) - math.exp(d * math.pi / 2)) + e * np.cos(g) ** 2


def _cie_gradation(cz):
    """Luminance gradation with the cosine of the zenith angle."""
    a, b = _CIE12[:2]
    return 1 + a * np.exp(b / np.clip(cz, 1e-3, None))


def _cie_zenith(sun_zenith: float) -> float:
    """The clear sky's zenith luminance term, the normaliser of :func:`_cie_clear_sky`."""
    return _cie_indicatrix(np.float64(sun_zenith)) * _cie_gradation(np.float64(1.0))


@dataclass(frozen=True)
class _Airframe:
    """The UAV's underside in the marker's plane (metres; x forward, y right): a dark plate
    carrying the marker on a white quiet zone two cells wide (a sprite), six arms and six
    motors."""

    sprite: _Mip
    extent_m: float  # side of the sprite (the plate plus a transparent margin)
    plate_m: float  # half side of the plate
    arms: np.ndarray  # (6, 4, 2) quads
    motors: np.ndarray  # (6, 12, 2) polygons
    inset: np.ndarray  # (6 * 4 + 6 * 12, 2) inset directions of the arms' and motors' vertices
    arm_length_m: float
    arm_width_m: float
    motor_radius_m: float


def _airframe(marker_size_m: float, marker_id: int, dictionary: str) -> _Airframe:
    """The underside of the paper's hexacopter (Fig. 1) around a marker of this size."""
    aruco_dict = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    cells = aruco_dict.markerSize + 2
    cell_px = 32
    marker_px = cells * cell_px
    ppm = marker_px / marker_size_m
    quiet = 2 * marker_size_m / cells  # two cells of white around the marker
    plate = marker_size_m / 2 + quiet + 0.04
    size = int(math.ceil(2 * plate * ppm / 32) * 32) + 32  # 16 transparent texels each side
    if (size - marker_px) % 2:
        size += 32
    c = (size - 1) / 2  # texel coordinate of the centre
    alpha = np.zeros((size, size), np.uint8)
    half = plate * ppm
    cv2.rectangle(
        alpha, (round((c - half + 0.5) * 16), round((c - half + 0.5) * 16)),
        (round((c + half - 0.5) * 16), round((c + half - 0.5) * 16)), 255, -1, cv2.LINE_AA, 4,
    )  # fmt: skip
    bgr = np.full((size, size, 3), 22.0, np.float32)  # dark airframe
    q0 = (size - marker_px) // 2 - 2 * cell_px
    q1 = q0 + marker_px + 4 * cell_px
    bgr[q0:q1, q0:q1] = 235.0  # white quiet zone
    marker = cv2.aruco.generateImageMarker(aruco_dict, int(marker_id), cells)
    marker = cv2.resize(marker, (marker_px, marker_px), interpolation=cv2.INTER_NEAREST)
    m0 = (size - marker_px) // 2
    bgr[m0 : m0 + marker_px, m0 : m0 + marker_px] = np.where(marker > 127, 235.0, 14.0)[..., None]
    arm_len, arm_w, motor_r = max(0.45, plate + 0.2), 0.035, 0.045
    arms, motors = [], []
    ring = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    for k in range(6):
        a = math.pi / 6 + k * math.pi / 3
        d, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        end = arm_len * d
        arms.append([n * arm_w / 2, end + n * arm_w / 2, end - n * arm_w / 2, -n * arm_w / 2])
        motors.append(end + motor_r * np.stack([np.cos(ring), np.sin(ring)], 1))
    return _Airframe(
        sprite=_Mip(_premultiply(bgr, alpha), ppm, levels=5),
        extent_m=size / ppm,
        plate_m=plate,
        arms=np.array(arms),
        motors=np.array(motors),
        inset=np.concatenate([_inset_directions(np.asarray(p)) for p in arms + motors]),
        arm_length_m=arm_len,
        arm_width_m=arm_w,
        motor_radius_m=motor_r,
    )


class UpCameraRenderer:
    """Frames of the deck's upward fisheye camera at the helipad's centre, looking at the
    ArUco marker under the UAV (the marker's x axis along the UAV's heading, printed face
    down, at the UAV's position; it tilts with the UAV).

    ``underside_dn`` is the brightness of the marker's white in shade (lit from below by
    the sea and the deck), ``zenith_dn`` the clear sky at the zenith, both at
    ``exposure = 1``; ``glare_dn`` the lens's veiling glare next to the sun.
    """

    def __init__(
        self,
        world: World,
        camera: FisheyeCamera | None = None,
        *,
        marker_size_m: float,
        marker_id: int = 0,
        dictionary: str = "DICT_4X4_50",
        noise: bool = True,
        zenith_dn: float = 95.0,
        underside_dn: float = 110.0,
        glare_dn: float = 160.0,
    ):
        if not isinstance(world, World):
            raise ValueError(f"world must be a World, got {type(world).__name__}")
        self.world = world
        self.camera = camera if camera is not None else upward_camera()
        if not isinstance(self.camera, FisheyeCamera):
            raise ValueError(f"camera must be a FisheyeCamera, got {type(self.camera).__name__}")
        if not (math.isfinite(marker_size_m) and marker_size_m > 0):
            raise ValueError(f"marker_size_m must be a finite number > 0, got {marker_size_m!r}")
        if not isinstance(getattr(cv2.aruco, str(dictionary), None), int):
            raise ValueError(f"dictionary must name a cv2.aruco dictionary, got {dictionary!r}")
        n_ids = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)).bytesList
        if not (0 <= int(marker_id) < n_ids.shape[0]):
            raise ValueError(f"marker_id must be in 0..{n_ids.shape[0] - 1}, got {marker_id!r}")
        self.marker_size_m = float(marker_size_m)
        self.marker_id = int(marker_id)
        self.dictionary = str(dictionary)
        self.noise = bool(noise)
        self.zenith_dn = float(zenith_dn)
        self.underside_gain = float(underside_dn) / 235.0
        self.glare_dn = float(glare_dn)
        cam = self.camera
        W, H = int(cam.width), int(cam.height)
        self._size = (W, H)
        self._focal = cam.focal_px
        # Coarse grid of rays (about every 16th pixel) at cv2.resize's sample positions.
        gw, gh = (W + 15) // 16, (H + 15) // 16
        sx, sy = W / gw, H / gh
        gx, gy = np.meshgrid((np.arange(gw) + 0.5) * sx - 0.5, (np.arange(gh) + 0.5) * sy - 0.5)
        nrm = cam.undistort_points(np.stack([gx.ravel(), gy.ravel()], 1))
        rays = np.concatenate([nrm, np.ones((len(nrm), 1))], 1)
        self._rays = (rays / np.linalg.norm(rays, axis=1, keepdims=True)).T
        self._grid = (gw, gh)
        self._sky_up = np.array(
            [[gw / W, 0.0, 0.5 * gw / W - 0.5], [0.0, gh / H, 0.5 * gh / H - 0.5]]
        )
        xs, ys = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
        norm = cam.undistort_points(np.stack([xs.ravel(), ys.ravel()], 1))
        self._norm = norm.reshape(H, W, 2).astype(np.float32)  # x/z, y/z of each pixel's ray
        # The same on lattices of every 5th and every 3rd pixel, reaching beyond the image:
        # the nodes of the underside's texel maps (_roi_maps).
        self._lattice = {}
        for step in _MAP_STEPS:
            lx, ly = np.meshgrid(
                step * np.arange((W - 1) // step + 3, dtype=np.float64),
                step * np.arange((H - 1) // step + 3, dtype=np.float64),
            )
            n = cam.undistort_points(np.stack([lx.ravel(), ly.ravel()], 1))
            self._lattice[step] = n.reshape(*lx.shape, 2).astype(np.float32)
        self.airframe = _airframe(self.marker_size_m, self.marker_id, self.dictionary)
        self.sprite, self._extent = self.airframe.sprite, self.airframe.extent_m
        self._noise = _noise_tile(np.random.default_rng([world.appearance_seed, 2]), 2.0, W * H * 3)
        self._scratch = _Scratch()
        self._inside_hi: dict = {}  # per sprite shape: _roi_maps' bounds of its texels
        sun = world.sun_direction_enu
        self._sun = sun
        self._sun_zenith = math.acos(min(1.0, sun[2]))
        self._sky_norm = _cie_zenith(self._sun_zenith)
        self._sky_lut = self._sky_table()
        self._rays32 = self._rays.astype(np.float32)
        self._glare_roi = np.array([[gw / W, 0.0, 0.0], [0.0, gh / H, 0.0]])
        # Points of the underside in its plane (u, v), projected together each frame: the
        # outline of a unit square (9 points a side; scaled to the plate's), then the arms
        # and motors.
        edge = np.linspace(-1.0, 1.0, 9)
        border = np.concatenate(
            [
                np.stack([edge, np.ones(9)], 1),
                np.stack([np.ones(9), edge], 1),
                np.stack([edge, -np.ones(9)], 1),
                np.stack([-np.ones(9), edge], 1),
            ]
        )
        a = self.airframe
        self._n_border = len(border)
        # Per mip level: the arms start where the plate, opaque there at that level (4 cm
        # inside its edge: beyond the anti-aliasing and the mip-map's blur of the finer
        # levels), hides them; at the coarser levels, at the centre.
        self._plane_uv = []
        for k in range(len(self.sprite.levels)):
            arms = a.arms.copy()
            if k <= 2:
                inner = a.plate_m - 0.04
                for quad in arms:  # vertices 0 and 3 sit at the centre, +- half the width
                    side = quad[0] - quad[3]
                    axis = (quad[1] + quad[2]) / 2
                    axis /= np.linalg.norm(axis)
                    r = min(
                        (inner - abs(c)) / abs(d)
                        for c, d in zip(side / 2, axis, strict=True)
                        if abs(d) > 1e-9
                    )
                    quad[0], quad[3] = r * axis + side / 2, r * axis - side / 2
            uv = np.concatenate([border, arms.reshape(-1, 2), a.motors.reshape(-1, 2)])
            self._plane_uv.append(uv)
        self._plane_dirs = np.concatenate([np.zeros_like(border), a.inset])  # inset directions
        self._border_scale = np.ones((len(self._plane_uv[0]), 1))
        # The farthest any part reaches from the centre (and a hair more: rounding).
        self._reach_m = 1.001 * max(
            a.arm_length_m + a.motor_radius_m,
            math.hypot(a.arm_length_m, a.arm_width_m / 2),
            math.sqrt(2) * a.plate_m,
        )
        self._arm_trig = [
            (math.cos(math.pi / 6 + k * math.pi / 3), math.sin(math.pi / 6 + k * math.pi / 3))
            for k in range(6)
        ]
        n_arm, n_mot = a.arms.shape[1], a.motors.shape[1]
        self._arm_slices = [slice(k * n_arm, (k + 1) * n_arm) for k in range(6)] + [
            slice(6 * n_arm + k * n_mot, 6 * n_arm + (k + 1) * n_mot) for k in range(6)
        ]

    def _project(self, pts: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) of camera-frame points (N, 3) with z > 0: what ``camera.project``
        computes (cv2.fisheye.projectPoints), without its argument checks. With no rotation
        and no translation projectPoints distorts (x/z, y/z), as cv2.fisheye.distortPoints
        does with the same arithmetic (the same pixels, to the bit), without the Jacobian
        that projectPoints always computes from Python (half the time)."""
        cam = self.camera
        xy = pts[:, :2] / pts[:, 2:3]
        return cv2.fisheye.distortPoints(xy.reshape(-1, 1, 2), cam.K, cam.D).reshape(-1, 2)

    def _sky_table(self) -> np.ndarray:
        """The sky and the glare's angular profiles over (cos z, sqrt(gamma / pi)): rows of
        cos z from _SKY_Z0 in steps of _SKY_DZ, columns of u = sqrt(gamma / pi) in steps of
        1 / _SKY_NU (fine near the sun). Channels: BGR sky DN (the CIE clear sky, ISO 15469
        type 12, tinted; the sea below the horizon), the glare's halo ``100 / (100 +
        gamma_deg^2)`` and its core ``exp(-gamma_deg / 1.2)``, at exposure 1 (float32)."""
        rows = round((1.0 - _SKY_Z0) / _SKY_DZ) + 1
        cos_z = (_SKY_Z0 + _SKY_DZ * np.arange(rows))[:, None]
        gamma = np.pi * (np.arange(_SKY_NU + 1) / _SKY_NU)[None, :] ** 2
        cos_z, gamma = np.broadcast_arrays(cos_z, gamma)
        lum = _cie_clear_sky(np.clip(cos_z, 0.0, 1.0), gamma, self._sun_zenith, norm=self._sky_norm)
        # Deep blue at the zenith, whiter towards the horizon and the sun (BGR, unit luma).
        whiten = (np.clip(1.0 - cos_z, 0, 1) ** 2 * 0.6 + np.clip(lum / 6.0, 0, 1) * 0.4)[..., None]
        blue = np.array([1.0, 0.66, 0.42]) / 0.63
        sky = (self.zenith_dn * lum)[..., None] * (blue * (1 - whiten) + whiten)
        sky[cos_z <= 0] = (70.0, 60.0, 45.0)  # the sea and the horizon, under a tilted deck
        gdeg = np.degrees(gamma)
        halo = 100.0 / (100.0 + gdeg**2)  # ~1/angle^2 beyond 10 deg
        core = np.exp(-gdeg / 1.2)
        return np.dstack([sky, halo, core]).astype(np.float32)

    def _sky(self, R_cw: np.ndarray, sun_cam: np.ndarray) -> np.ndarray:
        """The sky table (:meth:`_sky_table`) at the coarse grid's rays: (gh, gw, 5) float32."""
        f32 = np.float32
        rays = self._rays32  # camera frame (3, N)
        cos_z = R_cw[:, 2].astype(f32) @ rays  # the rays' world z
        u = sun_cam.astype(f32) @ rays  # cosine of the angle to the sun
        np.minimum(u, f32(1.0), out=u)
        np.maximum(u, f32(-1.0), out=u)
        np.arccos(u, out=u)
        u *= f32(_SKY_NU**2 / math.pi)
        np.sqrt(u, out=u)
        cos_z -= f32(_SKY_Z0)
        cos_z *= f32(1 / _SKY_DZ)
        gw, gh = self._grid
        return cv2.remap(
            self._sky_lut, u.reshape(gh, gw), cos_z.reshape(gh, gw), cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip

    def render(
        self,
        t: float,
        uav_position_enu,
        uav_attitude_rpy,
        rng: np.random.Generator,
        *,
        occluded: bool = False,
        exposure: float = 1.0,
    ) -> tuple[np.ndarray, UpTruth]:
        """The upward frame ``(H, W, 3) uint8 BGR`` at time ``t`` with the UAV's underside
        (marker) at ``uav_position_enu`` (3,) and attitude ``(roll, pitch, yaw)`` rad
        (:func:`~.world.rotation_rpy`); and its :class:`UpTruth`. ``occluded`` hides the
        marker behind something (a fault); ``rng`` draws the sensor noise (and the
        occluder's angle); ``exposure`` scales the gain (1 = nominal)."""
        p = _as_vector(uav_position_enu, 3, "uav_position_enu")
        rpy = _as_vector(uav_attitude_rpy, 3, "uav_attitude_rpy")
        if not (math.isfinite(exposure) and exposure > 0):
            raise ValueError(f"exposure must be a finite number > 0, got {exposure!r}")
        W, H = self._size
        cam_pos, R_deck = self.world.helipad_pose(float(t))
        R_cw = CAM_FROM_DECK @ R_deck.T  # world -> camera
        R_bw = rotation_rpy(*rpy)  # body -> world
        ax = R_cw @ R_bw[:, 0]  # marker x: the UAV's heading
        ay = R_cw @ -R_bw[:, 1]  # marker y: the UAV's right (printed face down)
        p0 = R_cw @ (p - cam_pos)
        # The marker's corners (TL, TR, BR, BL) and the sun, projected together (where in
        # front of the lens).
        # (In plain floats: p0 -+ s ax +- s ay, the same sums as numpy's for a few points.)
        s = self.marker_size_m / 2
        (c0, c1, c2), (x0, x1, x2), (y0, y1, y2) = p0.tolist(), (s * ax).tolist(), (s * ay).tolist()
        left, right = (c0 - x0, c1 - x1, c2 - x2), (c0 + x0, c1 + x1, c2 + x2)
        pts = [
            (left[0] + y0, left[1] + y1, left[2] + y2),
            (right[0] + y0, right[1] + y1, right[2] + y2),
            (right[0] - y0, right[1] - y1, right[2] - y2),
            (left[0] - y0, left[1] - y1, left[2] - y2),
        ]
        sun_cam = R_cw @ self._sun
        front = min(p[2] for p in pts) > 1e-3
        sun_up = sun_cam[2] > 0.05
        if not front:
            pts = [(0.0, 0.0, 1.0)] * 4
        pts.append(tuple(sun_cam.tolist()) if sun_up else (0.0, 0.0, 1.0))
        px = self._project(np.array(pts))
        corners_px = px[:4] if front else None

        table = self._sky(R_cw, sun_cam)
        covered = p0[2] < 0.08  # sitting on the camera
        under = None if covered else self._underside_map(p0, ax, ay, corners_px)
        # Veiling glare, a lens's point-spread tail: from the bright sky around the sun
        # (which a UAV in front of the sun does not hide) and, when its light enters the
        # lens, from the sun's disc (a core, a wide halo and a uniform veil).
        f32 = np.float32
        k = self.glare_dn * exposure
        glare = table[..., 3] * f32(0.35 * k)
        if not (covered or (under is not None and self._hides_sun(ax, ay, p0, sun_cam))):
            glare += table[..., 3] * f32(k)
            glare += table[..., 4] * f32(6.0 * k)
            glare += f32(0.08 * k * max(0.0, float(sun_cam[2])))
        sky = table[..., :3] * f32(exposure)
        sky += glare[..., None]
        np.minimum(sky, f32(255.0), out=sky)
        np.minimum(glare, f32(255.0), out=glare)
        sky = sky.astype(np.uint8)
        glare = glare.astype(np.uint8)
        # Bilinear from the coarse grid (cv2.resize's sample positions): warpAffine's
        # axis-aligned path is ~3x faster than cv2.resize's.
        frame = cv2.warpAffine(
            sky, self._sky_up, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        if sun_up:  # the sun's disc, saturated
            sx, sy = px[4].tolist()
            cv2.circle(frame, (round(sx * 16), round(sy * 16)), 5 * 16, (255, 255, 255),
                       -1, cv2.LINE_AA, 4)  # fmt: skip
        if covered:
            frame[:] = 10
        elif under is not None:
            self._draw_underside(frame, under, glare, exposure)
        if occluded and corners_px is not None and not covered:
            self._draw_occluder(frame, corners_px, rng)
        if self.noise:
            _add_noise(frame, self._noise, rng)
        visible = corners_px is not None and not occluded and not covered
        if visible:
            xs, ys = corners_px[:, 0].tolist(), corners_px[:, 1].tolist()
            visible = min(xs) >= 0 and max(xs) <= W - 1 and min(ys) >= 0 and max(ys) <= H - 1
        return frame, UpTruth(corners_px, bool(visible), p0)

    def _underside_map(self, p0, ax, ay, corners_px):
        """Where the underside lands: (its sprite remapped over the image region (premultiplied
        BGRA), the region (x0, y0, x1, y1), the arms' and motors' pixels (N, 2) and which
        are in front of the lens), or None if out of view."""
        W, H = self._size
        E = self._extent
        # Sprite plane: P(u, v) = p0 + u ax + v ay, (u, v) metres, x right / y up on the print.
        # Mip level from the marker's projected size.
        if corners_px is not None:
            (x0, y0), (x1, y1), (x2, y2), (x3, y3) = corners_px.tolist()
            sides = (
                math.hypot(x0 - x3, y0 - y3) + math.hypot(x1 - x0, y1 - y0)
                + math.hypot(x2 - x1, y2 - y1) + math.hypot(x3 - x2, y3 - y2)
            )  # fmt: skip
            px_per_m = sides / 4 / self.marker_size_m
        else:
            px_per_m = self._focal / max(float(p0[2]), 1e-3)
        level = self.sprite.level(px_per_m)
        img, tpm = self.sprite.levels[level], self.sprite.texels_per_m[level]
        # The plate's outline (where its edge's anti-aliasing and the bilinear sampling end,
        # two texels out), and the arms and motors moved in by OpenCV's anti-aliasing spill
        # at the plate's scale.
        a = self.airframe
        nb = self._n_border
        scale = self._border_scale
        scale[:nb] = a.plate_m + 2.0 / tpm
        dist = math.sqrt(float(p0 @ p0))
        spill = min(_AA_SPILL_PX * max(dist, 1e-3) / self._focal, 0.3 * a.arm_width_m)
        cam = self._plane_uv[level] * scale
        cam += spill * self._plane_dirs
        cam = cam @ np.array((ax, ay))
        cam += p0
        ok = cam[:, 2] > 1e-3
        if ok.all():
            px = self._project(cam)
            border_ok = True
        else:
            border_ok = bool(ok[:nb].all())
            px = np.zeros((len(cam), 2))
            if ok.any():
                px[ok] = self._project(cam[ok])
        arms = (px[nb:], ok[nb:])
        if border_ok:
            xs, ys = px[:nb, 0].tolist(), px[:nb, 1].tolist()
            x0, y0 = max(0, math.floor(min(xs)) - 2), max(0, math.floor(min(ys)) - 2)
            x1, y1 = min(W, math.ceil(max(xs)) + 3), min(H, math.ceil(max(ys)) + 3)
            if x1 <= x0 or y1 <= y0:
                return None
            # Camera ray (x/z, y/z) -> texel: (u, v, 1) = M^-1 ray for M = [ax ay p0] (the
            # rows of M^-1: cross products of its columns over its determinant), then
            # metres -> texels.
            r0, r1, r2 = _cross(ay, p0), _cross(p0, ax), _cross(ax, ay)
            det = float(ax @ r0)
            r0 /= det
            r1 /= det
            r2 /= det
            c = tpm * E / 2 - 0.5
            Hn = np.array((tpm * r0 + c * r2, c * r2 - tpm * r1, r2))
            maps = self._roi_maps(Hn, x0, y0, x1 - x0, y1 - y0, img.shape[:2])
        else:
            # Part of the airframe is level with the camera: intersect each ray with the
            # plane and drop the rays that meet it behind the camera.
            x0, y0, x1, y1 = 0, 0, W, H
            n = self._norm.reshape(-1, 2)
            rays = np.column_stack([n, np.ones(len(n))])
            normal = _cross(ax, ay)
            lam = (normal @ p0) / (rays @ normal)
            q = rays * lam[:, None]
            u = (q - p0) @ ax
            v = (q - p0) @ ay
            col = tpm * (u + E / 2) - 0.5
            row = tpm * (E / 2 - v) - 0.5
            bad = ~(lam > 0)
            col[bad] = row[bad] = -10.0
            maps = np.stack([col, row], 1).reshape(H, W, 2).astype(np.float32)
        # The sprite over the region (now, while the maps are in the cache).
        sprite = cv2.remap(
            img, maps, None, cv2.INTER_LINEAR, dst=self._scratch.get("sp", (*maps.shape[:2], 4)),
            borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0),
        )  # fmt: skip
        return sprite, (x0, y0, x1, y1), arms

    def _roi_maps(self, Hn: np.ndarray, x0: int, y0: int, w: int, h: int, shape) -> np.ndarray:
        """Texel coordinates (h, w, 2) of the pixels of the region at (x0, y0): the ray ->
        texel homography ``Hn`` applied exactly on the nodes of a lattice of every 5th (or
        3rd) pixel and bilinear between, where that is within _MAP_TOL texels of the exact
        map on the sprite (its ``shape``, rows and columns); else at every pixel."""
        err = 0.0
        for step in _MAP_STEPS:
            if err * (step / _MAP_STEPS[0]) ** 2 > 0.9 * _MAP_TOL:
                continue  # the error scales with the square of the step
            i0, j0 = x0 // step, y0 // step
            nx = (x0 + w - 1) // step - i0 + 2  # nodes up to (at least) the last pixel
            ny = (y0 + h - 1) // step - j0 + 2
            coarse = cv2.perspectiveTransform(self._lattice[step][j0 : j0 + ny, i0 : i0 + nx], Hn)
            if step == _MAP_STEPS[0] and nx > 2 and ny > 2:
                # Bilinear interpolation's error within a cell: at most an eighth of the
                # largest of |d2x|, |d2y| and |d2x + d2y| (second differences at a node),
                # where the map reads the sprite (beyond it, remap reads zeros anyway).
                # Where it reads the sprite: -2 < col < columns + 1, -2 < row < rows + 1
                # (cv2.inRange's bounds are inclusive: the nearest float32 values inside).
                mid = coarse[1:-1, 1:-1]
                hi = self._inside_hi.get(shape)
                if hi is None:
                    hi = self._inside_hi[shape] = (
                        _below_f32(shape[1] + 1),
                        _below_f32(shape[0] + 1),
                    )
                inside = cv2.inRange(mid, _ABOVE_MINUS_2, hi)
                mid = mid * 2
                d2x = coarse[1:-1, 2:] + coarse[1:-1, :-2]
                d2x -= mid
                d2y = coarse[2:, 1:-1] + coarse[:-2, 1:-1]
                d2y -= mid
                mid = d2x + d2y
                np.abs(mid, out=mid)
                np.abs(d2x, out=d2x)
                np.abs(d2y, out=d2y)
                np.maximum(mid, d2x, out=mid)
                np.maximum(mid, d2y, out=mid)
                mid = np.maximum(mid[..., 0], mid[..., 1])  # (max over axis 2: 5x slower)
                err = cv2.minMaxLoc(mid, mask=inside)[1] / 8  # 0 if nothing is inside
                if err > _MAP_TOL:
                    continue
            # cv2.resize by an odd factor puts node i at pixel step i + (step - 1) / 2.
            fine = cv2.resize(
                coarse,
                (step * nx, step * ny),
                dst=self._scratch.get("map", (step * ny, step * nx, 2), np.float32),
                interpolation=cv2.INTER_LINEAR,
            )
            o = (step - 1) // 2
            ox, oy = o + x0 - step * i0, o + y0 - step * j0
            return fine[oy : oy + h, ox : ox + w]
        return cv2.perspectiveTransform(self._norm[y0 : y0 + h, x0 : x0 + w], Hn)

    def _hides_sun(self, ax, ay, p0, sun_cam) -> bool:
        """Whether the opaque airframe (plate, arms, motors) on the plane through ``p0``
        spanned by the unit vectors ``ax``, ``ay`` covers the sun's disc."""
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = ax.tolist(), ay.tolist(), p0.tolist()
        s0, s1, s2 = sun_cam.tolist()
        if s2 <= 0:
            return False
        n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        lam = (n0 * c0 + n1 * c1 + n2 * c2) / (n0 * s0 + n1 * s1 + n2 * s2)
        if lam <= 0:  # the sun's ray does not meet the underside's plane
            return False
        q0, q1, q2 = lam * s0 - c0, lam * s1 - c1, lam * s2 - c2
        u, v = q0 * a0 + q1 * a1 + q2 * a2, q0 * b0 + q1 * b1 + q2 * b2
        if math.hypot(u, v) > self._reach_m:
            return False  # beyond every part (the usual case: a quick answer)
        a = self.airframe
        if max(abs(u), abs(v)) <= a.plate_m:
            return True
        for c, s in self._arm_trig:
            along = u * c + v * s
            across = -u * s + v * c
            if 0 <= along <= a.arm_length_m and abs(across) <= a.arm_width_m / 2:
                return True
            if math.hypot(along - a.arm_length_m, across) <= a.motor_radius_m:
                return True
        return False

    def _draw_underside(self, frame, under, glare: np.ndarray, exposure) -> None:
        """Composite the arms and the plate, plus the lens glare over them (``glare``: coarse)."""
        sprite, (x0, y0, x1, y1), arms = under
        h, w = y1 - y0, x1 - x0
        buf = self._scratch
        self._draw_arms(frame, arms, exposure)
        alpha = cv2.extractChannel(sprite, 3, dst=buf.get("a", (h, w)))
        if not cv2.countNonZero(alpha):
            return
        # The sprite is grey (premultiplied); its light plus the glare on it, one channel:
        # gain * sprite + glare * alpha. The glare: bilinear from the coarse grid, as the sky.
        A = self._glare_roi
        A[0, 2] = (x0 + 0.5) * A[0, 0] - 0.5
        A[1, 2] = (y0 + 0.5) * A[1, 1] - 0.5
        light = cv2.warpAffine(
            glare, A, (w, h), dst=buf.get("gl", (h, w)),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        cv2.multiply(light, alpha, dst=light, scale=1 / 255)
        grey = cv2.extractChannel(sprite, 0, dst=buf.get("g", (h, w)))
        cv2.addWeighted(grey, self.underside_gain * exposure, light, 1.0, 0.0, dst=light)
        # frame = frame (1 - alpha) + light
        roi = frame[y0:y1, x0:x1]
        inv = cv2.bitwise_not(alpha, dst=alpha)
        cv2.multiply(roi, cv2.cvtColor(inv, cv2.COLOR_GRAY2BGR, dst=buf.get("i3", (h, w, 3))),
                     dst=roi, scale=1 / 255)  # fmt: skip
        cv2.add(roi, cv2.cvtColor(light, cv2.COLOR_GRAY2BGR, dst=buf.get("l3", (h, w, 3))), dst=roi)

    def _draw_arms(self, frame, arms, exposure) -> None:
        """The arms and motors, dark, as polygons projected through the fisheye (``arms``:
        their vertices' pixels, moved in by the anti-aliasing spill, and which are valid)."""
        px, ok = arms
        px *= 16
        q = px.round().astype(np.int32)  # as _fill_convex(..., hull=False) rounds
        colour = (22.0 * self.underside_gain * exposure,) * 3
        if ok.all():
            for sl in self._arm_slices:
                cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)
        else:
            ok = ok.tolist()
            for sl in self._arm_slices:
                if all(ok[sl]):
                    cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)

    def _draw_occluder(self, frame, corners_px, rng) -> None:
        """Something between the camera and the marker (a leg, spray on the lens)."""
        centre = corners_px.mean(axis=0)
        span = float(np.max(np.linalg.norm(corners_px - centre, axis=1)))
        ang = float(rng.uniform(0, math.pi))
        d = np.array([math.cos(ang), math.sin(ang)]) * span * 1.6
        a, b = centre - d, centre + d
        cv2.line(frame, (round(a[0] * 16), round(a[1] * 16)), (round(b[0] * 16), round(b[1] * 16)),
                 (48, 48, 52), max(2, round(span * 0.9)), cv2.LINE_AA, 4)  # fmt: skip


# ============================================================================ previews


def save_preview(
    scenario: Scenario | str,
    out_dir: str | Path,
    *,
    seed: int = 0,
    time_s: float = 0.0,
    altitudes_m: tuple[float, ...] = (30.0, 15.0, 4.0),
    up_heights_m: tuple[float, ...] = (3.0, 2.0, 1.0),
) -> list[Path]:
    """Write PNG frames of a scenario for a look: the downward camera above the helipad at
    each of ``altitudes_m`` (and at 30 m above each decoy), the upward camera with the UAV
    at each of ``up_heights_m`` above it. Returns the files written."""
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world = World(sc, np.random.default_rng(seed))
    down = DownCameraRenderer(world)
    up = UpCameraRenderer(
        world,
        marker_size_m=sc.uav.marker_size_m,
        marker_id=sc.uav.marker_id,
        dictionary=sc.uav.marker_dictionary,
    )
    rng = np.random.default_rng(seed + 1)
    centre, _ = world.helipad_pose(time_s)
    heading = world.target_pose(time_s).heading_rad
    written = []
    for a in altitudes_m:
        pos = [centre[0] + 0.1 * a, centre[1] - 0.05 * a, centre[2] + a]
        img, _ = down.render(time_s, pos, heading + 0.4, [0.0, 0.0, 0.0], rng)
        written.append(out / f"down_{a:g}m.png")
        cv2.imwrite(str(written[-1]), img)
    for k, pose in enumerate(world.decoy_poses(time_s)):
        img, _ = down.render(time_s, [pose.x + 3, pose.y + 2, 30.0], 0.3, [0.0, 0.0, 0.0], rng)
        written.append(out / f"down_decoy{k}_30m.png")
        cv2.imwrite(str(written[-1]), img)
    for h in up_heights_m:
        pos = [centre[0] + 0.2, centre[1] - 0.1, centre[2] + h]
        img, _ = up.render(time_s, pos, [0.03, -0.05, heading + 0.5], rng)
        written.append(out / f"up_{h:g}m.png")
        cv2.imwrite(str(written[-1]), img)
    return written


def main(argv: list[str] | None = None) -> int:
    """``python -m saliency_landing.sim.render --scenario quick --out DIR``: preview frames."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--scenario", default="quick", help="built-in name or TOML path")
    parser.add_argument("--out", required=True, help="directory for the PNG files")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time", type=float, default=0.0, help="mission time, seconds")
    args = parser.parse_args(argv)
    for path in save_preview(args.scenario, args.out, seed=args.seed, time_s=args.time):
        print(path)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
