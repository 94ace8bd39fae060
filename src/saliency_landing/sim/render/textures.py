"""Tileable surface textures (sea, grass) and their warp into a nadir view.

Each surface is two periodic layers: a fine single-channel layer (wave facets or grass
blades, uint8 mean 128, :data:`DETAIL_TILE` texels of :data:`DETAIL_TEXEL_M`) and a colour
layer (BGRA, :data:`TILE` texels of :data:`COLOUR_TEXEL_M`). Random fields are white noise
shaped in the spectrum (:func:`spectral_field`); wavenumbers are in rad/m on ENU axes.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ..world import SeaState, World
from .raster import MAX_TEXELS_PER_PX, Mip, rgb_to_bgr

DETAIL_TEXEL_M = 0.01  #: fine layer: 2048 texels = 20.48 m period
DETAIL_TILE = 2048
COLOUR_TEXEL_M = 0.10  #: colour layer: 1024 texels = 102.4 m period
TILE = 1024
WHITECAP_PERIOD_S = 10.0  #: whitecaps: each layer breaks anew, elsewhere, this often
WHITECAP_LAYERS = 2  #: ... in this many layers, their lives evenly out of step
WHITECAP_MEAN_LIFE = 0.25  #: mean of :func:`whitecap_life` over a period
WHITECAP_BLOCK = 32  #: texels a side of the blocks whose foam is looked up before a warp
FOAM_BGR = np.array([240.0, 240.0, 235.0])  #: RGB (235, 240, 240)


def spectral_field(rng: np.random.Generator, n: int, texel_m: float, amplitude) -> np.ndarray:
    """A periodic ``(n, n)`` float32 random field of unit std; ``amplitude(kx, ky)`` shapes its
    spectrum (rad/m, ENU axes: columns run east, rows run south)."""
    # White noise drawn directly in the half-plane spectrum (irfft2 keeps it real): the real
    # parts, then the imaginary ones; the products and quotients in place (no temporaries).
    m = n // 2 + 1
    spec = np.empty((n, m), np.complex128)
    spec.real = rng.standard_normal((n, m))
    spec.imag = rng.standard_normal((n, m))
    kx = 2 * np.pi * np.fft.rfftfreq(n, texel_m)[None, :]
    ky = -2 * np.pi * np.fft.fftfreq(n, texel_m)[:, None]
    kx = np.where((kx == 0) & (ky == 0), 1e-6, kx)  # the mean: zeroed below
    amp = amplitude(kx, ky)
    amp[0, 0] = 0.0
    spec *= amp
    field = np.fft.irfft2(spec, s=(n, n))
    std = field.std()
    if std > 0:
        field /= std
    return field.astype(np.float32)


def detail_wavelength(sea: SeaState) -> float:
    """Wavelength (m) of the short waves in the fine layer: 15 % of the peak's, 0.3-2.5 m."""
    return float(np.clip(0.15 * sea.peak_wavelength_m, 0.3, 2.5)) if sea.state else 2.0


def _facet_band(wave_dir, sun_h, wavelength_m: float, spread_exp: float, width: float):
    """Spectrum of facet slopes towards the sun (``sun_h``, unit (2,)) in a log-normal band
    around ``wavelength_m`` with a cos^(2s) spread of exponent ``spread_exp`` about
    ``wave_dir``."""
    kp = 2 * math.pi / wavelength_m

    def amplitude(kx, ky):
        kx, ky = kx.astype(np.float32), ky.astype(np.float32)
        k = np.hypot(kx, ky)
        k += np.float32(1e-9)
        # cos^2s of half the angle to the wind, (1 + cos)/2 to the s; its square root
        # (float64, as the float64 directions promote it; each step in place).
        spread = np.multiply(kx, wave_dir[0])
        spread += ky * wave_dir[1]
        spread *= 0.5
        spread /= k
        spread += 0.5
        np.clip(spread, 0, 1, out=spread)
        np.power(spread, np.float32(spread_exp / 2), out=spread)
        shape = np.divide(k, np.float32(kp))
        np.log(shape, out=shape)
        shape /= np.float32(width)
        np.square(shape, out=shape)
        np.negative(shape, out=shape)
        np.exp(shape, out=shape)
        out = np.multiply(shape, spread, out=spread)
        towards = np.multiply(kx, sun_h[0])
        towards += ky * sun_h[1]
        np.abs(towards, out=towards)
        out *= towards
        out /= k
        return out

    return amplitude


def _sea_detail(rng, sea: SeaState, wave_dir, sun_h) -> np.ndarray:
    """The fine layer (uint8, mean 128): facet slopes towards the sun of the short wind
    waves (the tile holds up to ~5 m) and of the ripples on them; facets that face the
    bright part of the sky make ribbons."""
    lam = detail_wavelength(sea)
    waves = spectral_field(
        rng, DETAIL_TILE, DETAIL_TEXEL_M, _facet_band(wave_dir, sun_h, lam, 10.0, 0.45)
    )
    ripples = spectral_field(
        rng, DETAIL_TILE, DETAIL_TEXEL_M, _facet_band(wave_dir, sun_h, lam / 5, 3.0, 0.6)
    )
    ripples *= 0.6
    z = np.add(waves, ripples, out=waves)
    z /= z.std()
    # ribbons = 1 / (1 + exp(-(z - 0.8) / 0.35)), standardised; float32, in place
    z -= 0.8
    ribbons = np.negative(z, out=z)
    ribbons /= 0.35
    np.exp(ribbons, out=ribbons)
    ribbons += 1.0
    np.divide(1.0, ribbons, out=ribbons)
    mean, std = ribbons.mean(), ribbons.std()
    ribbons -= mean
    ribbons /= std
    contrast = (0.025, 0.08, 0.12, 0.15, 0.18, 0.20)[sea.state]
    ribbons *= contrast
    ribbons += 1.0
    ribbons *= 128.0
    ribbons += 0.5
    return np.clip(ribbons, 0, 255, out=ribbons).astype(np.uint8)


def _sea_colour(rng, sea: SeaState, wave_dir, sun_h) -> np.ndarray:
    """The sea's colour (float BGR, TILE x TILE): deep and greener patches, brightness, and
    from sea state 2 the swell's shading (long waves tilt the facets towards the sun)."""
    n = TILE
    patches = spectral_field(
        rng,
        n,
        COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.5 * np.exp(-((np.hypot(kx, ky) / 1.2) ** 2)),
    )
    bright = spectral_field(
        rng,
        n,
        COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.0 * np.exp(-((np.hypot(kx, ky) / 3.0) ** 2)),
    )
    deep = rgb_to_bgr((26, 58, 86))
    green = rgb_to_bgr((38, 78, 84))
    mix = 0.5 + 0.2 * np.tanh(patches)
    colour = deep[None, None, :] * (1 - mix[..., None]) + green[None, None, :] * mix[..., None]
    colour *= (1.0 + (0.03 + 0.01 * sea.state) * bright)[..., None]
    if sea.state >= 2:
        k_p = (2 * math.pi / sea.peak_period_s) ** 2 / 9.81

        def swell(kx, ky):
            k = np.hypot(kx, ky) + 1e-9
            cos_t = (kx * wave_dir[0] + ky * wave_dir[1]) / k
            return (
                np.exp(-(((k - k_p) / (0.3 * k_p)) ** 2))
                * np.clip(cos_t, 0, None) ** 4
                * np.abs(kx * sun_h[0] + ky * sun_h[1])
            )

        colour *= (1.0 + 0.02 * sea.state * spectral_field(rng, n, COLOUR_TEXEL_M, swell))[
            ..., None
        ]
    return colour


def sea_textures(rng: np.random.Generator, world: World, sea: SeaState):
    """Fine wave-facet layer (uint8, mean 128), colour layer (BGRA) and the first transient
    whitecap layer (:func:`whitecap_layer`, or None) of the sea."""
    sun = world.sun_direction_enu
    sun_h = sun[:2] / max(np.linalg.norm(sun[:2]), 1e-9)
    wd = world.wave_direction_rad
    wave_dir = np.array([math.cos(wd), math.sin(wd)])
    detail = _sea_detail(rng, sea, wave_dir, sun_h)
    colour = _sea_colour(rng, sea, wave_dir, sun_h)
    n = TILE
    foam = None  # lasting foam, in the colour layer
    caps = None
    cover = sea.whitecap_fraction
    if cover > 0:
        # Whitecaps live seconds (Callaghan et al. 2012: foam decays in ~2-10 s): the first
        # transient layer is drawn here, from ``rng``, before the streaks.
        caps = whitecap_layer(rng, n, wave_dir, cover / (WHITECAP_LAYERS * WHITECAP_MEAN_LIFE))
        if sea.state >= 4:  # streaks of residual foam along the wind
            streaks = wind_aligned(wave_dir, 3.0, 0.25)
            s = spectral_field(rng, n, COLOUR_TEXEL_M, streaks)
            foam = np.maximum(np.zeros((n, n), np.float32), 0.35 * np.clip((s - 1.6) / 0.8, 0, 1))
    if foam is not None:
        colour = colour * (1 - foam[..., None]) + FOAM_BGR[None, None, :] * foam[..., None]
    else:  # no foam: colour * 1 + 0, the same values in the blend's float64
        colour = colour.astype(np.result_type(colour, FOAM_BGR, np.float32))
    colour += 0.5
    bgra = np.empty((n, n, 4), np.uint8)
    bgra[..., :3] = np.clip(colour, 0, 255, out=colour).astype(np.uint8)
    bgra[..., 3] = 255
    return detail, bgra, caps


def wind_aligned(wave_dir: np.ndarray, along_m: float, across_m: float):
    """A Gaussian spectrum exp(-(k_along a)^2 - (k_across c)^2) in the wind's axes: patches
    about 1/a long along the wind (``wave_dir``) and 1/c across it."""
    along = wave_dir
    across = np.array([-wave_dir[1], wave_dir[0]])

    def amplitude(kx, ky):
        ka = kx * along[0] + ky * along[1]
        kc = kx * across[0] + ky * across[1]
        return np.exp(-((ka * along_m) ** 2) - (kc * across_m) ** 2)

    return amplitude


def whitecap_layer(rng: np.random.Generator, n: int, wave_dir: np.ndarray, cover: float):
    """Whitecaps as coverage (uint8, 255 = foam) over a fraction ``cover`` of the tile:
    compact patches, longer across the wind than along it."""
    field = spectral_field(rng, n, COLOUR_TEXEL_M, wind_aligned(wave_dir, 0.45, 0.9))
    thr = np.quantile(field, 1 - min(cover, 0.5))
    return np.clip((field - thr) / 0.25 * 255 + 0.5, 0, 255).astype(np.uint8)


def whitecap_life(phase: float) -> float:
    """A whitecap's brightness over its life (``phase`` in [0, 1) of WHITECAP_PERIOD_S): it
    breaks in a tenth of the period, then its foam fades out over the next 0.6."""
    if phase < 0.1:
        return phase / 0.1
    if phase < 0.7:
        return (1.0 - (phase - 0.1) / 0.6) ** 2
    return 0.0


def _grass_clumps(rng, count: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Coverage (float32 (n, n, 1) in [0, 1]) of ``count`` dark clumps and of their straw
    cores, wrapped around the tile's edges."""
    mask = np.zeros((n, n), np.uint8)
    core = np.zeros((n, n), np.uint8)
    ppm = 1.0 / COLOUR_TEXEL_M
    for _ in range(count):
        cx, cy = rng.uniform(0, n, size=2)
        r = rng.uniform(0.45, 0.8) * ppm
        k = int(rng.integers(6, 11))
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        rad = r * rng.uniform(0.75, 1.1, k)
        for dx in (-n, 0, n):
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
    return m, c


def grass_textures(rng: np.random.Generator, world: World):
    """Fine grass-blade layer (uint8, mean 128) and colour layer (BGRA) with dark clumps
    about the helipad's size (from high above they look like it)."""
    blades = spectral_field(
        rng,
        DETAIL_TILE,
        DETAIL_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -0.5 * np.exp(-((np.hypot(kx, ky) / 120.0) ** 2)),
    )
    tufts = spectral_field(
        rng,
        DETAIL_TILE,
        DETAIL_TEXEL_M,
        lambda kx, ky: np.exp(-(((np.hypot(kx, ky) - 15.0) / 8.0) ** 2)),
    )
    detail = np.clip(128.0 * (1.0 + 0.16 * blades + 0.10 * tufts), 0, 255).astype(np.uint8)
    n = TILE
    lush = rgb_to_bgr((72, 110, 44))
    dry = rgb_to_bgr((140, 134, 78))
    dryness = spectral_field(
        rng,
        n,
        COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.8 * np.exp(-((np.hypot(kx, ky) / 2.0) ** 2)),
    )
    shade = spectral_field(
        rng,
        n,
        COLOUR_TEXEL_M,
        lambda kx, ky: np.hypot(kx, ky) ** -1.0 * np.exp(-((np.hypot(kx, ky) / 6.0) ** 2)),
    )
    mix = np.clip(0.25 + 0.22 * dryness, 0, 1)
    colour = lush[None, None, :] * (1 - mix[..., None]) + dry[None, None, :] * mix[..., None]
    colour *= (1.0 + 0.08 * shade)[..., None]
    area = (n * COLOUR_TEXEL_M) ** 2
    count = int(rng.poisson(world.scenario.surface.patches_per_100m2 * area / 100.0))
    m, c = _grass_clumps(rng, count, n)
    dark = rgb_to_bgr((30, 46, 22))
    straw = rgb_to_bgr((120, 112, 70))
    colour = colour * (1 - m) + dark[None, None, :] * m
    colour = colour * (1 - c) + straw[None, None, :] * c
    bgra = np.empty((n, n, 4), np.uint8)
    bgra[..., :3] = np.clip(colour + 0.5, 0, 255).astype(np.uint8)
    bgra[..., 3] = 255
    return detail, bgra


class TileWarper:
    """Warps periodic mip-mapped layers into views by the pixel -> ENU affine of a nadir
    camera; keeps each level wrapped out by half the view's diagonal (padded tiles)."""

    def __init__(self):
        self._pad_cache: dict = {}

    def warp(self, mip: Mip, px_m: float, ground, sx: float, sy: float, dsize, dst):
        """Warp the periodic layer ``mip`` into ``dst`` (``dsize`` (w, h)) by ``ground`` (the
        pixel -> ENU affine's two rows, ``px_m`` metres a pixel), the layer shifted by
        (sx, sy) metres."""
        k = mip.level(1.0 / px_m)
        tpm = mip.texels_per_m[k]
        img, n, pad = self._padded(mip, k, dsize)
        # ENU -> texel: col = (x - sx) tpm - 0.5, row = -(y - sy) tpm - 0.5 (periodic).
        (g00, g01, g02), (g10, g11, g12) = ground
        a00, a01, a02 = tpm * g00, tpm * g01, tpm * g02 + (-sx * tpm - 0.5)
        a10, a11, a12 = -tpm * g10, -tpm * g11, -tpm * g12 + (sy * tpm - 0.5)
        # Move the view's centre into the central period of the padded tile (a shift by
        # whole periods): the whole view then reads inside the image (OpenCV's border
        # handling is ~4x slower).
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

    def _padded(self, mip: Mip, k: int, dsize) -> tuple[np.ndarray, int, int]:
        """Mip level ``k`` of a periodic tile, wrapped out by half the view's diagonal; the
        tile's period and the padding, in texels. One tile per level, padded for the largest
        view so far: a smaller view's tile is its centred sub-array (the same texels)."""
        pad = math.ceil(MAX_TEXELS_PER_PX * math.hypot(*dsize) / 2) + 2
        key = (id(mip), k)
        hit = self._pad_cache.get(key)
        if hit is None or hit[2] < pad:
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
        tile, n, big = hit
        if big == pad:
            return hit
        d = big - pad
        return tile[d : d + n + 2 * pad, d : d + n + 2 * pad], n, pad
