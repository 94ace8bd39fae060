"""Bottom-up saliency with top-down weights (Sec. V-A; Itti, Koch & Niebur 1998; VOCUS).

Pipeline of :meth:`SaliencyModel.compute` for an ``HxWx3 uint8`` BGR image:

1. The ``uint8`` image is reduced with ``cv2.pyrDown`` to the finest scale that is ever
   used (``min(center_scales + (common_scale,))``, 2 by default). Levels 0 and 1 are
   never centres, so the float channels are computed at scale 2 only; this is the main
   speed-up and changes the maps only by the rounding of two ``uint8`` reductions. The
   pyramids continue from there in float32.
2. Channels: ``I = (r + g + b) / 3``; r, g, b divided by I where ``I > max(I) / 10``
   (0 elsewhere); ``R = r - (g+b)/2``, ``G = g - (r+b)/2``, ``B = b - (r+g)/2``,
   ``Y = (r+g)/2 - |r-g|/2 - b``; signed opponents ``RG = R - G`` and ``BY = B - Y``.
3. One dyadic Gaussian pyramid of the three channels (scales ``0..levels-1``).
4. For every centre ``c`` and surround ``s = c + delta`` that exist: on-off
   ``max(0, centre - up(surround))`` and off-on ``max(0, up(surround) - centre)``.
5. Each map is scaled in magnitude (``itti``, ``uniqueness`` or ``minmax``, always after a
   min-max to [0, 1]), moved to the common scale, and averaged per channel and kind; the
   on-off and off-on aggregates are scaled and averaged into the channel's conspicuity.
6. ``S = sum_k w_k C_k / sum_k w_k`` (or VOCUS excitation/inhibition), min-max to [0, 1].

Scales move with ``cv2.pyrUp``/``pyrDown``, whose pixel grids nest exactly (pixel ``u`` of
scale ``l`` sits at full-image pixel ``2**l * u``), so positions carry no half-pixel shifts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from ..config import SaliencyParams

#: Channel order inside the feature stacks.
CHANNELS = ("I", "RG", "BY")
_KERNEL_3x3 = np.ones((3, 3), np.uint8)
#: Local maxima below these fractions of the map's maximum are ignored by the scalers.
_ITTI_PEAK_FLOOR = 0.1
_UNIQUENESS_PEAK_FLOOR = 0.5
_FLAT = 1e-9


# --------------------------------------------------------------------------- validation


def check_bgr_image(image, name: str = "image") -> np.ndarray:
    """Return ``image`` if it is an ``HxWx3 uint8`` array, else raise ``ValueError`` naming it."""
    if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
        shape = getattr(image, "shape", None)
        raise ValueError(f"{name} must be an HxWx3 uint8 BGR array, got shape {shape}")
    if image.dtype != np.uint8:
        raise ValueError(f"{name} must be an HxWx3 uint8 BGR array, got dtype {image.dtype}")
    if image.shape[0] < 1 or image.shape[1] < 1:
        raise ValueError(f"{name} must not be empty, got shape {image.shape}")
    return image


def check_box(box, name: str = "box_px") -> tuple[int, int, int, int]:
    """``(x, y, w, h)`` pixels as ints with ``w, h > 0``, else ``ValueError`` naming ``name``."""
    try:
        vals = [float(v) for v in box]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (x, y, w, h) in pixels, got {box!r}") from None
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{name} must be (x, y, w, h) in pixels, got {box!r}")
    x, y, w, h = (round(v) for v in vals)
    if w < 1 or h < 1:
        raise ValueError(f"{name} must have positive width and height, got {box!r}")
    return x, y, w, h


def box_to_map(box_px, scale: int, map_shape: tuple[int, int]) -> tuple[int, int, int, int]:
    """The map pixels ``(u, v, w, h)`` whose centres ``scale * u`` fall inside a full-image box.

    The result is clipped to the map and never empty (the nearest pixel at worst).
    """
    x, y, w, h = box_px
    mh, mw = map_shape
    u0 = min(max(math.ceil(x / scale), 0), mw - 1)
    v0 = min(max(math.ceil(y / scale), 0), mh - 1)
    u1 = min(max(math.ceil((x + w) / scale), u0 + 1), mw)
    v1 = min(max(math.ceil((y + h) / scale), v0 + 1), mh)
    return u0, v0, u1 - u0, v1 - v0


def box_from_map(box_map, scale: int) -> tuple[int, int, int, int]:
    """Full-image box covering map pixels ``(u, v, w, h)``; pixel u spans ``scale*u +- scale/2``."""
    u, v, w, h = (int(b) for b in box_map)
    half = scale // 2
    return scale * u - half, scale * v - half, scale * w, scale * h


# --------------------------------------------------------------------------- maps


@dataclass(frozen=True, eq=False)
class SaliencyMaps:
    """The output of :meth:`SaliencyModel.compute`.

    ``saliency`` and every conspicuity map are float32 arrays of the common scale's size
    (160x120 for a 640x480 input by default). Map pixel ``(u, v)`` is centred on full-image
    pixel ``(scale * u, scale * v)``.
    """

    saliency: np.ndarray  #: float32 in [0, 1]
    conspicuity: dict[str, np.ndarray]  #: keys in ``SaliencyModel.map_names`` order
    scale: int  #: full-image pixels per map pixel (``2**common_scale``)
    image_shape: tuple[int, int]  #: (H, W) of the input image

    def to_image_px(self, point_map) -> tuple[float, float]:
        """Full-image coordinates of a map point ``(u, v)``."""
        return float(point_map[0]) * self.scale, float(point_map[1]) * self.scale


def minmax(x: np.ndarray) -> np.ndarray:
    """``x`` rescaled to [0, 1] (float32); a flat map becomes zeros."""
    lo, hi = float(x.min()), float(x.max())
    if hi - lo <= _FLAT:
        return np.zeros(x.shape, np.float32)
    out = ((x - lo) * (1.0 / (hi - lo))).astype(np.float32, copy=False)
    return np.clip(out, 0.0, 1.0, out=out)


def scale_maps(stack: np.ndarray, method: str) -> np.ndarray:
    """Magnitude scaling of each map of a ``(k, h, w)`` float32 stack ([14] in the paper).

    Every map is min-max normalised to [0, 1], then multiplied by a gain:

    * ``"itti"``: Itti's N(.), ``(1 - mbar)**2`` with ``mbar`` the mean of the local maxima
      (3x3, at least 10 % of the max) other than the global one;
    * ``"uniqueness"``: VOCUS's ``1 / sqrt(m)``, m = number of local maxima above half the max;
    * ``"minmax"``: 1.

    A flat map becomes zeros. A 2-D ``(h, w)`` map is accepted too. Returns a new float32
    array of the input's shape.
    """
    if stack.ndim == 2:
        return scale_maps(stack[None], method)[0]
    k, h, w = stack.shape
    flat = stack.reshape(k, -1)
    lo = flat.min(axis=1)
    span = flat.max(axis=1) - lo
    live = span > _FLAT
    inv = np.where(live, 1.0 / np.where(live, span, 1.0), 0.0).astype(np.float32)
    if method == "minmax":
        return (stack - lo[:, None, None]) * inv[:, None, None]
    # The maps stacked into one tall image, each followed by a row of -1: one OpenCV call
    # per step for all maps, and no 3x3 neighbourhood reaches across two maps.
    tall = np.empty((k, h + 1, w), np.float32)
    np.multiply(stack - lo[:, None, None], inv[:, None, None], out=tall[:, :h])
    tall[:, h] = -1.0
    tall2d = tall.reshape(k * (h + 1), w)
    floor = _ITTI_PEAK_FLOOR if method == "itti" else _UNIQUENESS_PEAK_FLOOR
    # Local maxima (3x3, plateaus included) at least `floor` of the way up.
    peaks = cv2.bitwise_and(
        cv2.compare(tall2d, cv2.dilate(tall2d, _KERNEL_3x3), cv2.CMP_GE),
        cv2.compare(tall2d, floor, cv2.CMP_GE),
    )
    per_map = peaks.reshape(k, -1)
    count = cv2.reduce(per_map, 1, cv2.REDUCE_SUM, dtype=cv2.CV_32S).ravel() / 255.0
    if method == "itti":
        total = cv2.reduce(cv2.copyTo(tall2d, peaks).reshape(k, -1), 1, cv2.REDUCE_SUM).ravel()
        # Mean of the normalised peak values other than the global one (value 1).
        others = np.where(count > 1, (total - 1.0) / np.maximum(count - 1, 1), 0.0)
        gain = (1.0 - np.clip(others, 0.0, 1.0)) ** 2
    else:  # uniqueness
        gain = 1.0 / np.sqrt(np.maximum(count, 1))
    gain = np.where(live, gain, 0.0).astype(np.float32)
    return tall[:, :h] * gain[:, None, None]


def pyramid_sizes(height: int, width: int, levels: int) -> list[tuple[int, int]]:
    """(w, h) of every pyramid level, as ``cv2.pyrDown`` produces them."""
    sizes = [(width, height)]
    for _ in range(1, levels):
        w, h = sizes[-1]
        sizes.append(((w + 1) // 2, (h + 1) // 2))
    return sizes


def _move(img: np.ndarray, src: int, dst: int, sizes: list[tuple[int, int]]) -> np.ndarray:
    """Resample a map from pyramid level ``src`` to level ``dst`` along the pyramid."""
    out = img
    for lev in range(src - 1, dst - 1, -1):
        out = cv2.pyrUp(out, dstsize=sizes[lev])
    for _lev in range(src + 1, dst + 1):
        out = cv2.pyrDown(out)
    return out


def opponent_channels(bgr: np.ndarray) -> np.ndarray:
    """``(h, w, 3)`` float32 stack of I, RG, BY (module docstring, step 2) from uint8 BGR(A).

    I is in [0, 1]; RG and BY are signed, unclamped opponents of the I-normalised colours.
    """
    b = bgr[:, :, 0].astype(np.float32)
    g = bgr[:, :, 1].astype(np.float32)
    r = bgr[:, :, 2].astype(np.float32)
    total = b + g + r  # 3 I, in grey levels
    valid = total > float(total.max()) / 10.0
    inv = np.zeros_like(total)
    np.divide(3.0, total, out=inv, where=valid)  # 1 / I
    # With r' = r / I etc.: R - G = 1.5 (r' - g') and, since Y = min(r', g') - b',
    # B - Y = 2 b' - (r' + g') + |r' - g'| / 2. Same values, fewer passes.
    d = r - g
    out = np.empty((*total.shape, 3), np.float32)
    out[:, :, 0] = total * np.float32(1.0 / (3.0 * 255.0))
    out[:, :, 1] = (1.5 * d) * inv
    out[:, :, 2] = (2.0 * b - r - g + 0.5 * np.abs(d)) * inv
    return out


class SaliencyModel:
    """Itti-style saliency with VOCUS-style learned weights (Sec. V-A).

    ``map_names`` are the maps the weight vector indexes: ``("I", "RG", "BY")`` by
    default (``weight_maps="channels"``), ``("I", "C")`` for ``"intensity-colour"``, or the
    six aggregates ``("I_on", "I_off", "RG_on", "RG_off", "BY_on", "BY_off")`` for ``"on-off"``.
    """

    def __init__(self, params: SaliencyParams | None = None):
        if params is None:
            params = SaliencyParams()
        if not isinstance(params, SaliencyParams):
            raise ValueError(f"params must be a SaliencyParams, got {params!r}")
        self.params = params
        self.pairs: tuple[tuple[int, int], ...] = tuple(
            (c, c + d)
            for c in sorted(set(params.center_scales))
            for d in sorted(set(params.surround_deltas))
            if c + d < params.levels
        )
        self._start = min(min(c for c, _ in self.pairs), params.common_scale)
        if params.weight_maps == "channels":
            self.map_names: tuple[str, ...] = CHANNELS
        elif params.weight_maps == "intensity-colour":
            self.map_names = ("I", "C")
        else:
            self.map_names = tuple(f"{ch}_{kind}" for ch in CHANNELS for kind in ("on", "off"))

    # ------------------------------------------------------------------ weights

    def check_weights(self, weights) -> np.ndarray:
        """``weights`` as a float64 vector of ``len(map_names)`` finite values >= 0, not all 0.

        ``None`` gives uniform weights. Raises ``ValueError`` naming the value otherwise.
        """
        n = len(self.map_names)
        if weights is None:
            return np.ones(n)
        try:
            w = np.asarray(weights, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"weights must be {n} numbers for {self.map_names}, got {weights!r}"
            ) from None
        if w.shape != (n,):
            raise ValueError(
                f"weights must have {n} elements, one per map {self.map_names}, "
                f"got {np.asarray(weights).tolist()!r}"
            )
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError(f"weights must be finite and >= 0, got {w.tolist()!r}")
        if not np.any(w > 0):
            raise ValueError(f"weights must not all be zero, got {w.tolist()!r}")
        return w

    # ------------------------------------------------------------------ maps

    def compute(self, image, weights=None) -> SaliencyMaps:
        """Saliency of an ``HxWx3 uint8`` BGR image, fused with ``weights`` (Sec. V-A).

        ``weights``: one non-negative number per entry of :attr:`map_names` (``None`` =
        uniform), the top-down weight vector w* of eq. (7). Returns :class:`SaliencyMaps`
        whose maps have the size of pyramid level ``common_scale``.
        """
        img = check_bgr_image(image)
        wvec = self.check_weights(weights)
        p = self.params
        height, width = img.shape[:2]
        sizes = pyramid_sizes(height, width, p.levels)
        small = img
        if self._start > 0:
            # OpenCV's 4-channel uint8 pyrDown is vectorised, its 3-channel one is not:
            # going through BGRA gives identical pixels in ~2/3 of the time.
            small = cv2.cvtColor(img, cv2.COLOR_BGR2BGRA)
            for _ in range(self._start):
                small = cv2.pyrDown(small)
        pyramid = {self._start: opponent_channels(small)}
        top = max(s for _, s in self.pairs)
        for lev in range(self._start + 1, top + 1):
            pyramid[lev] = cv2.pyrDown(pyramid[lev - 1])

        # Upsampled surrounds, shared between centres: up[(s, l)] is level s at level l.
        up: dict[tuple[int, int], np.ndarray] = {}

        def surround_at(s: int, c: int) -> np.ndarray:
            if c == s:
                return pyramid[s]
            key = (s, c)
            if key not in up:
                up[key] = cv2.pyrUp(surround_at(s, c + 1), dstsize=sizes[c])
            return up[key]

        cs = p.common_scale
        ch, cw = sizes[cs][1], sizes[cs][0]
        # Channel-first (k, h, w) stacks from here: numpy is fast on contiguous planes.
        aggregate = np.zeros((6, ch, cw), np.float32)  # on I, RG, BY; off I, RG, BY
        for c in sorted({c for c, _ in self.pairs}):
            centre = pyramid[c]
            summed = np.zeros((6, *centre.shape[:2]), np.float32)
            onoff = np.empty_like(summed)
            # One pair at a time: a 6-map stack stays in cache, a 12-map one does not.
            for cc, s in self.pairs:
                if cc != c:
                    continue
                diff = np.ascontiguousarray((centre - surround_at(s, c)).transpose(2, 0, 1))
                np.maximum(diff, 0.0, out=onoff[:3])  # on-off
                np.subtract(onoff[:3], diff, out=onoff[3:])  # off-on = max(0, surround - centre)
                summed += scale_maps(onoff, p.scaling)
            if c == cs:
                aggregate += summed
            else:
                for k in range(6):
                    aggregate[k] += _move(summed[k], c, cs, sizes)
        aggregate *= np.float32(1.0 / len(self.pairs))

        agg = scale_maps(aggregate, p.scaling)
        channels = scale_maps((agg[:3] + agg[3:]) * np.float32(0.5), p.scaling)
        if p.weight_maps == "channels":
            maps = {name: channels[k] for k, name in enumerate(CHANNELS)}
        elif p.weight_maps == "intensity-colour":
            colour = scale_maps((channels[1] + channels[2]) * np.float32(0.5), p.scaling)
            maps = {"I": channels[0], "C": colour}
        else:
            maps = {}
            for k, ch_name in enumerate(CHANNELS):
                maps[f"{ch_name}_on"] = agg[k]
                maps[f"{ch_name}_off"] = agg[3 + k]
        maps = {name: np.ascontiguousarray(maps[name]) for name in self.map_names}
        saliency = self._fuse(maps, wvec)
        return SaliencyMaps(
            saliency=saliency,
            conspicuity=maps,
            scale=2**cs,
            image_shape=(height, width),
        )

    def fuse(self, maps: SaliencyMaps, weights) -> SaliencyMaps:
        """Re-weight the conspicuity maps of ``maps`` without recomputing the pyramids.

        Returns new :class:`SaliencyMaps` sharing the conspicuity maps, with
        ``S = sum_k w_k C_k / sum_k w_k`` (or excitation/inhibition) min-maxed to [0, 1].
        """
        if not isinstance(maps, SaliencyMaps):
            raise ValueError(f"maps must be SaliencyMaps, got {type(maps).__name__}")
        if tuple(maps.conspicuity) != self.map_names:
            raise ValueError(
                f"maps.conspicuity has maps {tuple(maps.conspicuity)}, expected {self.map_names}"
            )
        w = self.check_weights(weights)
        return SaliencyMaps(
            saliency=self._fuse(maps.conspicuity, w),
            conspicuity=maps.conspicuity,
            scale=maps.scale,
            image_shape=maps.image_shape,
        )

    def _fuse(self, maps: dict[str, np.ndarray], w: np.ndarray) -> np.ndarray:
        arrays: Sequence[np.ndarray] = [maps[name] for name in self.map_names]
        if self.params.fusion == "excitation-inhibition" and np.any(w < 1):
            # VOCUS: maps with w >= 1 excite, maps with w < 1 inhibit with weight 1/w.
            excite = [(wk, m) for wk, m in zip(w, arrays, strict=True) if wk >= 1]
            inhibit = [(1.0 / wk, m) for wk, m in zip(w, arrays, strict=True) if 0 < wk < 1]
            out = np.zeros(arrays[0].shape, np.float32)
            norm = sum(wk for wk, _ in excite) or 1.0
            for wk, m in excite:
                out += np.float32(wk / norm) * m
            for wk, m in inhibit:
                out -= np.float32(wk / norm) * m
            np.maximum(out, 0.0, out=out)
            return minmax(out)
        out = np.zeros(arrays[0].shape, np.float32)
        total = float(w.sum())
        for wk, m in zip(w, arrays, strict=True):
            if wk > 0:
                out += np.float32(wk / total) * m
        return minmax(out)
