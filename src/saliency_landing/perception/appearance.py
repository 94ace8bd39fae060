"""Learning the helipad's appearance during takeoff (Sec. V-A, eq. 7-8).

At each frame the helipad's box b(t) is a learning mask: each conspicuity map's weight
is the VOCUS ratio of its mean inside the box to its mean outside it, clamped
(:func:`instantaneous_weights`). :class:`AppearanceMemory` smooths these with eq. (7)
and stores ``(w*, b, a)`` tuples, eq. (8); :meth:`AppearanceMemory.recall` returns the
tuple whose altitude is nearest the current one. The memory saves to and loads from JSON.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..camera import check_altitude
from ..config import AppearanceParams, from_mapping, to_dict
from ..errors import ConfigError
from .saliency import CHANNELS, SaliencyMaps, box_to_map, check_box

FORMAT = "saliency-landing/appearance-memory"
VERSION = 1


def _inside_outside(m: np.ndarray, box_map: tuple[int, int, int, int]) -> tuple[float, float]:
    """Mean of ``m`` inside a map box and over the rest of the map (nan when that is empty)."""
    u, v, w, h = box_map
    inside = m[v : v + h, u : u + w]
    total = float(m.sum(dtype=np.float64))
    n_in = inside.size
    n_out = m.size - n_in
    s_in = float(inside.sum(dtype=np.float64))
    mean_in = s_in / n_in
    mean_out = (total - s_in) / n_out if n_out > 0 else math.nan
    return mean_in, mean_out


def _map_box(maps: SaliencyMaps, box_px) -> tuple[int, int, int, int]:
    if not isinstance(maps, SaliencyMaps):
        raise ValueError(f"maps must be SaliencyMaps, got {type(maps).__name__}")
    box = check_box(box_px)
    H, W = maps.image_shape
    x, y, w, h = box
    if x >= W or y >= H or x + w <= 0 or y + h <= 0:
        raise ValueError(f"box_px = {box_px!r} lies outside the {W}x{H} image")
    return box_to_map(box, maps.scale, maps.saliency.shape)


def instantaneous_weights(
    maps: SaliencyMaps, box_px, params: AppearanceParams | None = None
) -> np.ndarray:
    """w(t): one weight per conspicuity map, the VOCUS ratio for the learning mask ``box_px``.

    ``w_k = (mean_inside(C_k) + eps) / (mean_outside(C_k) + eps)``, clamped to
    ``[weight_min, weight_max]``, in the order of ``maps.conspicuity``. ``box_px`` is
    ``(x, y, w, h)`` in full-image pixels. Returns float64 ``(K,)``. This is the input of
    eq. (7).
    """
    p = params or AppearanceParams()
    box_map = _map_box(maps, box_px)
    out = []
    for m in maps.conspicuity.values():
        mean_in, mean_out = _inside_outside(m, box_map)
        if math.isnan(mean_out):
            mean_out = mean_in  # the box covers the whole map: no information
        out.append((mean_in + p.eps) / (mean_out + p.eps))
    return np.clip(np.asarray(out, np.float64), p.weight_min, p.weight_max)


@dataclass(frozen=True, eq=False)
class AppearanceEntry:
    """One tuple of W (eq. 8): smoothed weights w*, the helipad's box b and the altitude a."""

    weights: np.ndarray  #: w*, float64 (K,)
    box_px: tuple[int, int, int, int]  #: b, (x, y, w, h) full-image pixels
    altitude_m: float  #: a

    def to_dict(self) -> dict[str, Any]:
        return {
            "weights": [float(v) for v in self.weights],
            "box_px": [int(v) for v in self.box_px],
            "altitude_m": float(self.altitude_m),
        }


class AppearanceMemory:
    """W of eq. (8): the learned, altitude-indexed appearance of the helipad.

    ``current_weights`` is w*(t) of eq. (7); it starts uniform (all ones, the same as
    ``SaliencyModel.compute(image, weights=None)``).
    """

    def __init__(self, params: AppearanceParams | None = None, map_names: Sequence[str] = CHANNELS):
        if params is None:
            params = AppearanceParams()
        if not isinstance(params, AppearanceParams):
            raise ValueError(f"params must be an AppearanceParams, got {params!r}")
        names = tuple(map_names)
        if not names or not all(isinstance(n, str) for n in names) or len(set(names)) != len(names):
            raise ValueError(f"map_names must be distinct strings, got {map_names!r}")
        self.params = params
        self.map_names: tuple[str, ...] = names
        self._weights = np.ones(len(names))
        self.entries: list[AppearanceEntry] = []
        self._altitudes: np.ndarray = np.empty(0)

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def current_weights(self) -> np.ndarray:
        """w*(t), a copy (float64, one per map name)."""
        return self._weights.copy()

    def box_ratio(self, maps: SaliencyMaps, box_px) -> float:
        """Mean of ``maps.saliency`` inside ``box_px`` over its mean outside: the drift guard."""
        mean_in, mean_out = _inside_outside(maps.saliency, _map_box(maps, box_px))
        if math.isnan(mean_out):
            return 1.0
        eps = self.params.eps
        return (mean_in + eps) / (mean_out + eps)

    def observe(
        self, maps: SaliencyMaps, box_px, altitude_m: float, *, tracker_lost: bool = False
    ) -> bool:
        """Learn from one frame: eq. (7) smoothing, then eq. (8) appends ``(w*, b, a)``.

        ``maps`` should be computed with :attr:`current_weights` (the map the tracker
        follows). Learning is frozen for this frame, and ``False`` returned, when the
        tracker reports a loss or when the box's saliency ratio (:meth:`box_ratio`) falls
        below ``freeze_ratio``: the box has drifted off anything salient.
        """
        box = check_box(box_px)
        alt = check_altitude(altitude_m)
        if tuple(maps.conspicuity) != self.map_names:
            raise ValueError(
                f"maps.conspicuity has maps {tuple(maps.conspicuity)}, expected {self.map_names}"
            )
        if tracker_lost or self.box_ratio(maps, box) < self.params.freeze_ratio:
            return False
        w = instantaneous_weights(maps, box, self.params)
        beta = self.params.beta
        self._weights = (1.0 - beta) * self._weights + beta * w
        self._append(AppearanceEntry(self._weights.copy(), box, alt))
        return True

    def _append(self, entry: AppearanceEntry) -> None:
        self.entries.append(entry)
        self._altitudes = np.append(self._altitudes, entry.altitude_m)

    def recall(self, altitude_m: float) -> AppearanceEntry | None:
        """The entry whose altitude is nearest ``altitude_m`` m (latest on ties); None if empty."""
        alt = check_altitude(altitude_m)
        if not self.entries:
            return None
        gap = np.abs(self._altitudes - alt)
        # Latest among the nearest: it has been smoothed over the most frames.
        k = len(gap) - 1 - int(np.argmin(gap[::-1]))
        return self.entries[k]

    # ------------------------------------------------------------------ persistence

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: format, version, params, map names, w* and the entries."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "params": to_dict(self.params),
            "map_names": list(self.map_names),
            "current_weights": [float(v) for v in self._weights],
            "entries": [e.to_dict() for e in self.entries],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> AppearanceMemory:
        """Rebuild a memory from :meth:`to_dict` output; ``ValueError`` names any bad key."""
        if not isinstance(d, Mapping):
            raise ValueError(f"appearance memory must be a mapping, got {type(d).__name__}")
        if d.get("format") != FORMAT:
            raise ValueError(f"format = {d.get('format')!r}: expected {FORMAT!r}")
        if d.get("version") != VERSION:
            raise ValueError(f"version = {d.get('version')!r}: expected {VERSION}")
        try:
            params = from_mapping(AppearanceParams, d.get("params", {}), path="params")
        except ConfigError as exc:
            raise ValueError(str(exc)) from None
        names = d.get("map_names")
        if not isinstance(names, list) or not names:
            raise ValueError(f"map_names = {names!r}: must be a non-empty list of names")
        memory = cls(params, names)
        k = len(names)
        memory._weights = _weights_from(d.get("current_weights"), k, "current_weights")
        entries = d.get("entries", [])
        if not isinstance(entries, list):
            raise ValueError(f"entries = {entries!r}: must be a list")
        for i, e in enumerate(entries):
            key = f"entries[{i}]"
            if not isinstance(e, Mapping):
                raise ValueError(f"{key} = {e!r}: must be a mapping")
            weights = _weights_from(e.get("weights"), k, f"{key}.weights")
            box = check_box(e.get("box_px"), f"{key}.box_px")
            alt = e.get("altitude_m")
            if not isinstance(alt, int | float) or not math.isfinite(alt) or alt <= 0:
                raise ValueError(f"{key}.altitude_m = {alt!r}: must be a finite number > 0")
            memory._append(AppearanceEntry(weights, box, float(alt)))
        return memory

    def save(self, path: str | Path) -> None:
        """Write the memory as JSON to ``path``."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> AppearanceMemory:
        """Read a memory written by :meth:`save`; ``ValueError`` names the file or the bad key."""
        p = Path(path)
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ValueError(f"{p}: no such file") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"{p}: not valid JSON ({exc})") from None
        return cls.from_dict(data)


def _weights_from(value, k: int, key: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != k:
        raise ValueError(f"{key} = {value!r}: must be a list of {k} numbers")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise ValueError(f"{key} = {value!r}: must be a list of {k} numbers")
    w = np.asarray(value, np.float64)
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"{key} = {value!r}: must be finite and >= 0")
    return w
