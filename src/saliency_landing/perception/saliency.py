"""Bottom-up saliency with top-down weights (Sec. V-A; Itti, Koch & Niebur 1998; VOCUS).

Pipeline of :meth:`SaliencyModel.compute` for an ``HxWx3 uint8`` BGR image:

1. The ``uint8`` image is reduced with ``cv2.pyrDown`` to level
   ``min(min(center_scales), common_scale)`` (2 by default); the float channels are formed
   there and the pyramid continues in float32.
2. Channels, r, g, b in [0, 1]: ``I = log((r + g + b) / 3 + intensity_floor)``;
   ``R = r - (g+b)/2``, ``G = g - (r+b)/2``, ``B = b - (r+g)/2``,
   ``Y = (r+g)/2 - |r-g|/2 - b``; signed opponents ``RG = R - G`` and ``BY = B - Y``.
   Beyond the paper: in log I a contrast is a ratio of light, so a whitecap or glint several
   times brighter than the sea does not outweigh a hull's moderate contrast over a larger
   area; and the opponents are of r, g, b themselves, so white foam over the sea,
   ``(1 - a) sea + a white``, scales the sea's opponents by ``1 - a`` instead of turning a
   dark, saturated sea's chromaticity into a large colour contrast. Itti et al.'s channels
   (linear I; r, g, b divided by I where ``I > max(I) / 10``, 0 elsewhere) are
   ``intensity = "linear"``, ``chroma = "itti"``.
3. One dyadic Gaussian pyramid of the three channels (scales ``0..levels-1``).
4. For every centre ``c`` and surround ``s = c + delta`` that exist: on-off
   ``max(0, centre - up(surround))`` and off-on ``max(0, up(surround) - centre)``.
5. Each map is scaled in magnitude (``itti``, ``uniqueness`` or ``minmax``, always after a
   min-max to [0, 1]), moved to the aggregation level ``max(min(center_scales),
   common_scale)`` (4 by default: 40x30 for 640x480) and averaged per channel and kind; the
   on-off and off-on aggregates are scaled and averaged into the channel's conspicuity,
   which is then moved up to the common scale (``cv2.pyrUp``).
   Beyond the paper, a channel's on-off and off-on maps share one min-max range (that of
   Itti's unsplit ``|c - s|``) and Itti's gain is ``(M - mbar)**2`` with ``M`` the map's
   height in it (:func:`scale_maps`): a polarity with little contrast, such as the halo
   around a bright hull or the ripples of a calm sea, is not stretched to full range.
6. ``S = sum_k w_k C_k / sum_k w_k`` (or VOCUS excitation/inhibition), min-max to [0, 1].

Scales move with ``cv2.pyrUp``/``pyrDown``, whose pixel grids nest exactly (pixel ``u`` of
scale ``l`` sits at full-image pixel ``2**l * u``), so positions carry no half-pixel shifts.
The feature pyramid and the upsampled surrounds continue the frame point-symmetrically
(``f(-j) = 2 f(0) - f(j)``, :func:`pyr_down`, :func:`pyr_up`) rather than mirrored: a
mirrored border bends a smooth gradient of the sea's light, and doubles a hull beside the
edge, into a surround unlike the centre: false contrast along the frame's edges;
the point-symmetric one reproduces any affine trend, so ``c - s`` of a ramp is 0 up to the edge
(in log I, a ramp of the light's logarithm, such as an exponential fall-off).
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
#: Values of one stack of centre-surround maps scaled at once (float32: 256 KiB).
_BATCH_VALUES = 1 << 16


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
    out = x - lo
    out *= 1.0 / (hi - lo)
    out = out.astype(np.float32, copy=False)
    return np.clip(out, 0.0, 1.0, out=out)


def scale_maps(stack: np.ndarray, method: str, *, polarities: bool = False) -> np.ndarray:
    """Magnitude scaling of each map of a ``(k, h, w)`` float32 stack ([14] in the paper).

    Every map is min-max normalised to [0, 1], then multiplied by a gain:

    * ``"itti"``: Itti's N(.), ``(M - mbar)**2`` with ``M`` the map's maximum and ``mbar``
      the mean of its other local maxima (3x3, at least 10 % of ``M``);
    * ``"uniqueness"``: VOCUS's ``1 / sqrt(m)``, m = number of local maxima above half the max;
    * ``"minmax"``: 1.

    ``polarities=True`` takes a ``(6 n, h, w)`` stack of n groups, each of on-off maps (0-2)
    and the off-on maps (3-5) of the same channels: maps ``k`` and ``k + 3`` of a group share
    one range, the one of Itti's ``|c - s|``, so a polarity with little contrast keeps
    ``M < 1`` and is not stretched to the other's height. Every map is scaled on its own
    (the groups of one stack are the calls on each group, in one pass).
    Plain min-max makes every map's ``M`` 1. A flat map becomes zeros.
    A 2-D ``(h, w)`` map is accepted too. Returns a new float32 array (or a view of one) of
    the input's shape.
    """
    if stack.ndim == 2:
        return scale_maps(stack[None], method)[0]
    k, h, w = stack.shape
    if polarities and (k == 0 or k % 6):
        raise ValueError(f"polarities=True needs 6 maps (on, off per channel) per group, got {k}")
    flat = stack.reshape(k, -1)
    lo = flat.min(axis=1)
    hi = flat.max(axis=1)
    span = hi - lo
    live = span > _FLAT
    inv = np.where(live, 1.0 / np.where(live, span, 1.0), 0.0).astype(np.float32)
    height = None  # M: each map's maximum in its shared range (1 without polarities)
    if polarities:
        # The range of |c - s| over both polarities (both rectified, so both minima are 0);
        # it is >= each map's own span, and the gain of a flat map is zeroed below.
        hg, lg = hi.reshape(-1, 2, 3), lo.reshape(-1, 2, 3)
        shared = np.maximum(hg[:, 0], hg[:, 1]) - np.minimum(lg[:, 0], lg[:, 1])
        height = span / np.maximum(np.repeat(shared, 2, axis=0).ravel(), _FLAT)
    if method == "minmax":
        if height is not None:
            inv = (inv * height).astype(np.float32)
        return (stack - lo[:, None, None]) * inv[:, None, None]
    # The maps stacked into one tall image, each followed by a row of -1: one OpenCV call
    # per step for all maps, and no 3x3 neighbourhood reaches across two maps.
    tall = np.empty((k, h + 1, w), np.float32)
    body = tall[:, :h]
    np.subtract(stack, lo[:, None, None], out=body)
    body *= inv[:, None, None]
    tall[:, h] = -1.0
    tall2d = tall.reshape(k * (h + 1), w)
    floor = _ITTI_PEAK_FLOOR if method == "itti" else _UNIQUENESS_PEAK_FLOOR
    # Local maxima (3x3, plateaus included) at least `floor` of the way up: x >= max(the
    # 3x3 maximum, floor) is both tests in one comparison.
    ceiling = cv2.dilate(tall2d, _KERNEL_3x3)
    cv2.max(ceiling, floor, dst=ceiling)
    peaks = cv2.compare(tall2d, ceiling, cv2.CMP_GE)
    per_map = peaks.reshape(k, -1)
    count = cv2.reduce(per_map, 1, cv2.REDUCE_SUM, dtype=cv2.CV_32S).ravel() / 255.0
    if method == "itti":
        total = cv2.reduce(cv2.copyTo(tall2d, peaks).reshape(k, -1), 1, cv2.REDUCE_SUM).ravel()
        # Mean of the peak values other than the global one, as a fraction of M.
        others = np.where(count > 1, (total - 1.0) / np.maximum(count - 1, 1), 0.0)
        # The map in its shared range (min-max times M), times (M - mbar)^2 = M^2 (1 - mbar/M)^2.
        gain = (1.0 - np.clip(others, 0.0, 1.0)) ** 2
        if height is not None:
            gain *= height**3
    else:  # uniqueness, on the map in its shared range
        gain = 1.0 / np.sqrt(np.maximum(count, 1))
        if height is not None:
            gain *= height
    gain = np.where(live, gain, 0.0).astype(np.float32)
    body *= gain[:, None, None]
    return body


def pyramid_sizes(height: int, width: int, levels: int) -> list[tuple[int, int]]:
    """(w, h) of every pyramid level, as ``cv2.pyrDown`` produces them."""
    sizes = [(width, height)]
    for _ in range(1, levels):
        w, h = sizes[-1]
        sizes.append(((w + 1) // 2, (h + 1) // 2))
    return sizes


def pyr_down(x: np.ndarray) -> np.ndarray:
    """``cv2.pyrDown`` of a float32 ``(h, w, k)`` level, the frame continued point-symmetrically.

    Beyond the edge ``f(-j) = 2 f(0) - f(j)``, so an affine ``f`` is reduced exactly up to the
    edge. The reduction is linear in the border's pixels: twice the one with a replicated
    border minus the one with a mirrored border (OpenCV's default).
    """
    rep = cv2.pyrDown(x, borderType=cv2.BORDER_REPLICATE)
    return cv2.addWeighted(rep, 2.0, cv2.pyrDown(x), -1.0, 0.0, dst=rep)


def pyr_up(x: np.ndarray, dstsize: tuple[int, int]) -> np.ndarray:
    """``cv2.pyrUp`` of a float32 level to ``dstsize`` (w, h), the frame continued as in
    :func:`pyr_down` (one pixel, twice replicated minus mirrored), then cropped."""
    w, h = dstsize
    rep = cv2.copyMakeBorder(x, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    mirror = cv2.copyMakeBorder(x, 1, 1, 1, 1, cv2.BORDER_REFLECT_101)
    return cv2.pyrUp(cv2.addWeighted(rep, 2.0, mirror, -1.0, 0.0, dst=rep))[2 : 2 + h, 2 : 2 + w]


def _move(img: np.ndarray, src: int, dst: int, sizes: list[tuple[int, int]]) -> np.ndarray:
    """Resample a map from pyramid level ``src`` to level ``dst`` along the pyramid."""
    out = img
    for lev in range(src - 1, dst - 1, -1):
        out = cv2.pyrUp(out, dstsize=sizes[lev])
    for _lev in range(src + 1, dst + 1):
        out = cv2.pyrDown(out)
    return out


def opponent_channels(
    bgr: np.ndarray, *, intensity: str = "log", floor: float = 0.02, chroma: str = "absolute"
) -> np.ndarray:
    """``(h, w, 3)`` float32 stack of I, RG, BY (module docstring, step 2) from uint8 BGR(A).

    ``intensity="linear"``: I in [0, 1]; ``"log"``: ``log(I + floor)``. ``chroma="absolute"``:
    RG and BY of r, g, b in [0, 1]; ``"itti"``: of r/I, g/I, b/I, 0 where I <= max(I) / 10.
    Both are signed and unclamped.
    """
    planes = (bgr[:, :, 0], bgr[:, :, 1], bgr[:, :, 2])
    return _opponents(planes, intensity=intensity, floor=floor, chroma=chroma)


def _opponents(planes, *, intensity: str, floor: float, chroma: str) -> np.ndarray:
    """:func:`opponent_channels` of the uint8 (h, w) planes ``(b, g, r)``."""
    b, g, r = (x.astype(np.float32) for x in planes)
    total = b + g
    total += r  # 3 I, in grey levels: (b + g) + r
    if chroma == "itti":
        valid = total > float(total.max()) / 10.0
        inv = np.zeros_like(total)
        np.divide(3.0, total, out=inv, where=valid)  # 1 / I
    else:
        inv = np.float32(1.0 / 255.0)
    # With r' = r / I (or r / 255) etc.: R - G = 1.5 (r' - g') and, since Y = min(r', g') - b',
    # B - Y = 2 b' - (r' + g') + |r' - g'| / 2. Same values, fewer passes.
    d = r - g
    level = total * np.float32(1.0 / (3.0 * 255.0))
    if intensity == "log":
        level += np.float32(floor)
        level = cv2.log(level)  # not in place: OpenCV's in-place log treats a tail apart
    by = np.multiply(b, 2.0, out=b)  # ((2 b - r) - g + |d| / 2) / I, in this order
    by -= r
    by -= g
    half = np.abs(d, out=g)
    half *= 0.5
    by += half
    by *= inv
    rg = np.multiply(d, 1.5, out=r)
    rg *= inv
    return cv2.merge((level, rg, by))


class SaliencyModel:
    """Itti-style saliency with VOCUS-style learned weights (Sec. V-A).

    ``map_names`` are the maps the weight vector indexes: ``("I", "RG", "BY")`` by
    default (``weight_maps="channels"``), ``("I", "C")`` for ``"intensity-colour"``, or the
    six aggregates ``("I_on", "I_off", "RG_on", "RG_off", "BY_on", "BY_off")`` for ``"on-off"``.
    A model reuses its image buffers from frame to frame: one model per thread.
    """

    def __init__(self, params: SaliencyParams | None = None):
        if params is None:
            params = SaliencyParams()
        if not isinstance(params, SaliencyParams):
            raise ValueError(f"params must be a SaliencyParams, got {params!r}")
        self.params = params
        self._buffers: dict[int, np.ndarray] = {}  # uint8 planes by pyramid level
        self.pairs: tuple[tuple[int, int], ...] = tuple(
            (c, c + d)
            for c in sorted(set(params.center_scales))
            for d in sorted(set(params.surround_deltas))
            if c + d < params.levels
        )
        finest = min(c for c, _ in self.pairs)
        #: First level of the float feature pyramid (the channels are formed there).
        self._start = min(finest, params.common_scale)
        #: Level at which the maps are aggregated and scaled: the common scale, or the finest
        #: centre if that is coarser (the conspicuity maps are then moved up to the common scale).
        self._agg_scale = max(finest, params.common_scale)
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
        agg = scale_maps(self._aggregates(img, sizes), p.scaling, polarities=True)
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
        cs = p.common_scale
        maps = {
            name: np.ascontiguousarray(_move(maps[name], self._agg_scale, cs, sizes))
            for name in self.map_names
        }
        saliency = self._fuse(maps, wvec)
        return SaliencyMaps(
            saliency=saliency,
            conspicuity=maps,
            scale=2**cs,
            image_shape=(height, width),
        )

    def _aggregates(self, img: np.ndarray, sizes: list[tuple[int, int]]) -> np.ndarray:
        """``(6, h, w)`` float32 mean over pairs of the scaled on-off (I, RG, BY) and off-on
        maps (steps 1-5 of the module docstring) at pyramid level ``agg_scale``."""
        p = self.params
        pyramid = {
            self._start: _opponents(
                self._planes(img), intensity=p.intensity, floor=p.intensity_floor, chroma=p.chroma
            )
        }
        top = max(s for _, s in self.pairs)
        for lev in range(self._start + 1, top + 1):
            pyramid[lev] = pyr_down(pyramid[lev - 1])

        # Upsampled surrounds, shared between centres: up[(s, l)] is level s at level l.
        up: dict[tuple[int, int], np.ndarray] = {}

        def surround_at(s: int, c: int) -> np.ndarray:
            if c == s:
                return pyramid[s]
            key = (s, c)
            if key not in up:
                up[key] = pyr_up(surround_at(s, c + 1), sizes[c])
            return up[key]

        a = self._agg_scale
        aggregate = np.zeros((6, sizes[a][1], sizes[a][0]), np.float32)  # on I, RG, BY; off
        for c in sorted({c for c, _ in self.pairs}):
            centre = pyramid[c]
            summed = np.zeros((6, *centre.shape[:2]), np.float32)
            centre_cf = centre.transpose(2, 0, 1)
            surrounds = [s for cc, s in self.pairs if cc == c]
            # Pairs in batches of one stack (each map is scaled on its own): a stack that
            # stays in cache, one OpenCV call per step for the batch.
            batch = max(1, _BATCH_VALUES // summed.size)
            for i in range(0, len(surrounds), batch):
                group = surrounds[i : i + batch]
                onoff = np.empty((6 * len(group), *centre.shape[:2]), np.float32)
                for j, s in enumerate(group):
                    on, off = onoff[6 * j : 6 * j + 3], onoff[6 * j + 3 : 6 * j + 6]
                    diff = np.subtract(centre_cf, surround_at(s, c).transpose(2, 0, 1), out=off)
                    np.maximum(diff, 0.0, out=on)  # on-off
                    np.subtract(on, diff, out=off)  # off-on = max(0, surround - centre)
                scaled = scale_maps(onoff, p.scaling, polarities=True)
                for j in range(len(group)):
                    summed += scaled[6 * j : 6 * j + 6]  # in the pairs' order
            if c == a:
                aggregate += summed
            else:
                for k in range(6):
                    aggregate[k] += _move(summed[k], c, a, sizes)
        aggregate *= np.float32(1.0 / len(self.pairs))
        return aggregate

    def _planes(self, img: np.ndarray) -> tuple[np.ndarray, ...]:
        """The B, G, R planes (h, w) uint8 of ``img`` at pyramid level ``_start``.

        ``cv2.pyrDown`` of uint8 is integer arithmetic, channel by channel: the planes are
        the channels of the colour image's pyramid. They are written into the model's
        buffers (OpenCV returns the arrays it wrote).
        """
        h, w = img.shape[:2]
        planes = cv2.split(img, list(self._buffer(0, (3, h, w))))
        for lev in range(1, self._start + 1):
            h, w = (h + 1) // 2, (w + 1) // 2
            small = self._buffer(lev, (3, h, w))
            planes = tuple(cv2.pyrDown(x, dst=small[k]) for k, x in enumerate(planes))
        return planes

    def _buffer(self, key: int, shape: tuple[int, int, int]) -> np.ndarray:
        """The model's uint8 buffer ``key`` of ``shape``, allocated when the shape changes."""
        buf = self._buffers.get(key)
        if buf is None or buf.shape != shape:
            buf = self._buffers[key] = np.empty(shape, np.uint8)
        return buf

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
        term = np.empty_like(out)
        total = float(w.sum())
        for wk, m in zip(w, arrays, strict=True):
            if wk > 0:
                out += np.multiply(m, np.float32(wk / total), out=term)
        return minmax(out)
