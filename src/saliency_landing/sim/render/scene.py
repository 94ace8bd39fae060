"""What is drawn where: the surface layers, the hulls and decks, buoys and debris of a world.

:class:`SceneAppearance` synthesises once per world (from ``World.appearance_seed``) the
surface's tileable layers and each platform's parts: a deck is the convex polygons of its
outline, gunwale and equipment (deck frame: x bow, y port, metres), the target's helipad a
mip-map of its template's pattern (the scenario's ``target.helipad_image``, grey or BGR as
the image is, or the built-in pad) printed 18..238 DN; a buoy is a shaded disc sprite,
debris a flat irregular sprite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ...perception.helipad import HelipadTemplate
from ..world import World, hull_outline
from .raster import Mip, flat_part, inset_convex, premultiply, rgb_to_bgr
from .textures import (
    COLOUR_TEXEL_M,
    DETAIL_TEXEL_M,
    TILE,
    WHITECAP_BLOCK,
    WHITECAP_LAYERS,
    WHITECAP_MEAN_LIFE,
    detail_wavelength,
    grass_textures,
    sea_textures,
    spectral_field,
    whitecap_layer,
)

SPRITE_PPM = 256.0  #: deck sprites: texels per metre at the finest level


@dataclass
class Body:
    """A drawable object on the plane through its top centre: flat convex polygons, an
    optional sprite (centred), and the planform whose prism makes its side and shadow."""

    kind: str  # "target" | "asv" | "buoy" | "debris"
    index: int | None  # decoy index
    polys: list  # [(polygon (N, 2) in the top's frame, inset directions, BGR)], in order
    sprite: Mip | None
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


class BodyPoints:
    """A body's points in its top's frame (metres), projected together each frame: its
    planform (``n_out`` points), its polygons' vertices (with their inset directions in
    ``dirs``, None without polygons), its sprite's corners and, for the target, the
    helipad's centre and corners (``truth``)."""

    __slots__ = ("corners", "dirs", "local", "n_out", "outline", "polys", "truth")

    def __init__(self, body: Body, helipad_square: np.ndarray | None = None):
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
    """Columns and rows of a sprite holding ``length_m`` x ``width_m`` at ``ppm`` texels/m,
    rounded up to ``multiple`` texels plus a ``multiple`` margin."""
    cols = int(math.ceil(length_m * ppm / multiple) * multiple + multiple)
    rows = int(math.ceil(width_m * ppm / multiple) * multiple + multiple)
    return cols, rows


def _deck_to_texel(pts_m: np.ndarray, cols: int, rows: int, ppm: float) -> np.ndarray:
    """Deck metres (x bow, y port) -> sprite texels (col right = bow, row down = starboard)."""
    col = ppm * (pts_m[:, 0] + cols / (2 * ppm)) - 0.5
    row = ppm * (rows / (2 * ppm) - pts_m[:, 1]) - 0.5
    return np.stack([col, row], axis=1)


def platform_design(
    rng: np.random.Generator,
    length_m: float,
    width_m: float,
    shape: str,
    hull_rgb,
    helipad_size_m: float | None,
    template: HelipadTemplate | None = None,
) -> tuple[list, Mip | None, float, np.ndarray]:
    """The deck of an ASV (or of a structure on grass) seen from above.

    Returns the flat parts as convex polygons in the deck frame with their BGR colours,
    in drawing order (the hull's edge, the deck inside its 5 cm gunwale, equipment fore
    and aft, a hatch), the helipad's pattern (a mip-map of ``template``'s square, BGR when
    its image has colour, else grey; default the built-in pad; centred on the deck) or
    None, the side in metres of the square with a 16-texel margin (the box of the target
    when its top is flat), and the hull's planform (N, 2).
    """
    outline = hull_outline(length_m, width_m, shape)
    hull = rgb_to_bgr(hull_rgb)
    deck = hull * 0.93
    polys = [flat_part(outline, hull * 0.6), flat_part(inset_convex(outline, 0.05), deck)]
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
            polys.append(flat_part(box, palette[int(rng.integers(len(palette)))]))
    if helipad_size_m is None and rng.uniform() < 0.6:  # a decoy's centre: a hatch
        side = rng.uniform(0.4, 0.8) * min(width_m, 0.4 * length_m)
        sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * side / 2
        polys.append(flat_part(sq, deck * 0.8))
        polys.append(flat_part(sq * 0.85, deck * 0.95))
    if helipad_size_m is None:
        return polys, None, 0.0, outline
    side_px = max(32, round(SPRITE_PPM * helipad_size_m / 32) * 32)
    ppm = side_px / helipad_size_m
    margin = 16  # the extent: the square and 16 texels around it (the sprite's box)
    template = template or HelipadTemplate.default(helipad_size_m)
    pad = template.pattern(side_px, colour=template.coloured).astype(np.float32)
    printed = np.clip(18.0 + pad * ((238.0 - 18.0) / 255.0) + 0.5, 0, 255).astype(np.uint8)
    return polys, Mip(printed, ppm, levels=6), (side_px + 2 * margin) / ppm, outline


def buoy_sprite(radius_m: float, rgb, sun_enu: np.ndarray) -> tuple[Mip, tuple[float, float]]:
    """The top of a buoy: a disc shaded as a shallow dome lit by the sun (Lambert), with a
    dark rim; premultiplied BGRA and its metric extent."""
    ppm = SPRITE_PPM
    cols, rows = _sprite_frame(2 * radius_m, 2 * radius_m, ppm)
    yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
    x = ((xx + 0.5) - cols / 2) / (radius_m * ppm)
    y = -((yy + 0.5) - rows / 2) / (radius_m * ppm)
    r2 = x**2 + y**2
    nz = np.sqrt(np.clip(1 - 0.35 * r2, 0.05, 1))
    lambert = np.clip((0.35 * x * sun_enu[0] + 0.35 * y * sun_enu[1] + nz * sun_enu[2]), 0, 1)
    shade = 0.45 + 0.55 * lambert / max(sun_enu[2], 0.2)
    bgr = rgb_to_bgr(rgb)[None, None, :] * np.clip(shade, 0, 1.15)[..., None]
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
    return Mip(premultiply(bgr, alpha), ppm, levels=6), (cols / ppm, rows / ppm)


def debris_sprite(rng: np.random.Generator, radius_m: float, rgb) -> tuple[Mip, tuple]:
    """Floating debris: an irregular flat blob with some texture (premultiplied BGRA)."""
    ppm = SPRITE_PPM
    cols, rows = _sprite_frame(2 * radius_m, 2 * radius_m, ppm)
    k = int(rng.integers(7, 13))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    rad = radius_m * rng.uniform(0.55, 1.0, k)
    pts = np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
    alpha = np.zeros((rows, cols), np.uint8)
    tex = _deck_to_texel(pts, cols, rows, ppm)
    cv2.fillPoly(alpha, [np.round(tex * 16).astype(np.int32)], 255, cv2.LINE_AA, 4)
    grain = spectral_field(
        rng, max(rows, cols), 1 / ppm, lambda kx, ky: np.exp(-((np.hypot(kx, ky) / 40.0) ** 2))
    )[:rows, :cols]
    bgr = rgb_to_bgr(rgb)[None, None, :] * (1.0 + 0.12 * grain)[..., None]
    return Mip(premultiply(bgr, alpha), ppm, levels=6), (cols / ppm, rows / ppm)


def _side_bgr(rgb, shade: float) -> tuple[float, float, float]:
    return tuple(float(v) for v in rgb_to_bgr(rgb) * shade)


class SceneAppearance:
    """The textures and sprites of one world, synthesised from ``world.appearance_seed``.

    Built once per world and shared by its renderers (:func:`scene_appearance`); it takes
    about half a second and ~30 MB. ``whitecaps``: the transient whitecap layers (coverage
    mip-maps), empty without whitecaps.
    """

    def __init__(self, world: World):
        rng = np.random.default_rng([world.appearance_seed, 0])
        self.is_sea = world.is_sea
        self.whitecaps: list[Mip] = []
        self.whitecap_blocks: list[np.ndarray] = []
        self._whitecap_seed = world.appearance_seed
        self._whitecap_offsets: dict[tuple[int, int], tuple[float, float]] = {}
        colour = self._surface(rng, world)
        self.detail = Mip(self.detail_tile, 1 / DETAIL_TEXEL_M, levels=7)
        self.colour = Mip(colour, 1 / COLOUR_TEXEL_M, levels=6)
        self.bodies: list[Body] = []
        self._add_target(rng, world)
        self._add_decoys(rng, world)
        # Sparkle of the glint: lognormal in the facet brightness, mean 1 (LUT value / 64).
        z = (np.arange(256) - float(self.detail_tile.mean())) / max(
            float(self.detail_tile.std()), 1e-6
        )
        sigma = (0.25, 0.7, 1.0, 1.0, 1.0, 1.0)[world.sea.state] if world.is_sea else 0.0
        self.sparkle_lut = np.clip(64.0 * np.exp(sigma * z - sigma**2 / 2), 0, 255).astype(np.uint8)

    def _surface(self, rng: np.random.Generator, world: World) -> np.ndarray:
        """Build the fine layer, the whitecaps and the layers' velocities (m/s); return the
        colour layer (BGRA)."""
        if not world.is_sea:
            self.detail_tile, colour = grass_textures(rng, world)
            self.detail_velocity = np.zeros(2)
            self.colour_velocity = np.zeros(2)
            return colour
        sea = world.sea
        assert sea is not None
        self.detail_tile, colour, caps = sea_textures(rng, world, sea)
        wd = world.wave_direction_rad
        if caps is not None:  # transient layers, each breaking anew every period
            layers = [caps]
            wave_dir = np.array([math.cos(wd), math.sin(wd)])
            cover = sea.whitecap_fraction / (WHITECAP_LAYERS * WHITECAP_MEAN_LIFE)
            for k in range(1, WHITECAP_LAYERS):
                more = np.random.default_rng([world.appearance_seed, 3, k])
                layers.append(whitecap_layer(more, TILE, wave_dir, cover))
            self.whitecaps = [Mip(f, 1 / COLOUR_TEXEL_M, levels=6) for f in layers]
            b = WHITECAP_BLOCK
            #: per layer, which blocks of b x b texels hold foam (views without skip it)
            self.whitecap_blocks = [
                f.reshape(TILE // b, b, TILE // b, b).max(axis=(1, 3)) > 0 for f in layers
            ]
        lam = detail_wavelength(sea)
        # The short waves travel at their deep-water phase speed sqrt(g lambda / 2 pi).
        c = math.sqrt(9.81 * lam / (2 * math.pi)) if sea.state > 0 else 0.2
        self.detail_velocity = c * np.array([math.cos(wd), math.sin(wd)])
        self.colour_velocity = 0.03 * np.asarray(world.scenario.wind.mean_mps, dtype=np.float64)
        return colour

    def _add_target(self, rng: np.random.Generator, world: World) -> None:
        """The target ASV (or structure) with its helipad."""
        target = world.scenario.target
        sun = world.sun_direction_enu
        shadow_len = 1.0 / math.tan(math.asin(min(1.0, sun[2])))
        polys, sprite, side_m, outline = platform_design(
            rng,
            target.length_m,
            target.width_m,
            world.hull_shape,
            target.hull_color,
            target.helipad_size_m,
            helipad_template(world),
        )
        side = _side_bgr(target.hull_color, 0.55)
        bound = math.hypot(target.length_m, target.width_m) / 2 + target.deck_height_m * (
            shadow_len + 1
        )
        self.bodies.append(
            Body("target", None, polys, sprite, (side_m, side_m), outline, side, bound + 3.0)
        )

    def _add_decoys(self, rng: np.random.Generator, world: World) -> None:
        """The decoys in ``scenario.decoys`` order: ASVs, buoys and debris."""
        sun = world.sun_direction_enu
        shadow_len = 1.0 / math.tan(math.asin(min(1.0, sun[2])))
        for k, d in enumerate(world.scenario.decoys):
            height = d.deck_height_m or 0.0
            polys, sprite, extent = [], None, (0.0, 0.0)
            if d.kind == "asv":
                polys, _, _, outline = platform_design(
                    rng, d.length_m, d.width_m, world.hull_shape, d.hull_color, None
                )
                side = _side_bgr(d.hull_color, 0.55)
                bound = math.hypot(d.length_m, d.width_m) / 2
            elif d.kind == "buoy":
                sprite, extent = buoy_sprite(d.radius_m, d.color, sun)
                angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
                outline = d.radius_m * np.stack([np.cos(angles), np.sin(angles)], 1)
                side = _side_bgr(d.color, 0.5)
                bound = d.radius_m
            else:
                sprite, extent = debris_sprite(rng, d.radius_m, d.color)
                outline, side, bound = None, (0.0, 0.0, 0.0), d.radius_m
            bound += height * (shadow_len + 1) + 3.0
            self.bodies.append(Body(d.kind, k, polys, sprite, extent, outline, side, bound))

    def whitecap_offset(self, layer: int, cycle: int) -> tuple[float, float]:
        """Where whitecap ``layer`` breaks in its ``cycle``: a shift (m) of its tile, drawn from
        the world's appearance seed (the same for every renderer and run)."""
        key = (layer, cycle)
        hit = self._whitecap_offsets.get(key)
        if hit is None:
            if len(self._whitecap_offsets) > 256:
                self._whitecap_offsets.clear()
            rng = np.random.default_rng([self._whitecap_seed, 4, layer, cycle & 0xFFFFFFFF])
            period = TILE * COLOUR_TEXEL_M
            hit = self._whitecap_offsets[key] = tuple(rng.uniform(0.0, period, 2).tolist())
        return hit


def scene_appearance(world: World) -> SceneAppearance:
    """The world's :class:`SceneAppearance`, built on first use and kept with the world."""
    cache = world.__dict__.setdefault("_render_cache", {})
    if "appearance" not in cache:
        cache["appearance"] = SceneAppearance(world)
    return cache["appearance"]


def helipad_template(world: World) -> HelipadTemplate:
    """The target's helipad: ``target.helipad_image`` at its size, or the built-in pad;
    built on first use and kept with the world."""
    cache = world.__dict__.setdefault("_render_cache", {})
    if "helipad" not in cache:
        target = world.scenario.target
        if target.helipad_image is None:
            cache["helipad"] = HelipadTemplate.default(target.helipad_size_m)
        else:
            cache["helipad"] = HelipadTemplate.load(target.helipad_image, target.helipad_size_m)
    return cache["helipad"]
