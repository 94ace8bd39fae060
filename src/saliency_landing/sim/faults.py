"""Scripted and random faults from a scenario's ``[faults]`` table.

* GPS glitches: at each ``gps_glitch_at_s`` the position estimate jumps by ``gps_glitch_m``
  in a random horizontal direction and stays off for ``gps_glitch_duration_s``.
* Comm blackouts: ``blackout = [[start_s, end_s], ...]``, no packet gets through.
* Frames: each rendered frame is dropped (``None``) with probability ``frame_drop_rate``
  or corrupted with probability ``frame_corrupt_rate`` (exclusive events), as one of
  ``black``, ``saturated`` (over-exposed) or ``torn`` (the rows below a random line
  shifted sideways, as a torn read-out), each a third of the time.
* Gust spikes: at each ``gust_spike_at_s`` a "1 - cos" gust of peak ``gust_spike_mps`` in a
  random direction, lasting ``gust_spike_duration_s``.
* Marker occlusion: ``marker_occlusion = [[start_s, end_s], ...]``, the upward camera
  cannot see the marker (pass ``occluded=True`` to its renderer).

Directions are drawn once, at construction, from the injector's Generator; frame faults
are drawn per frame from a second Generator (one per camera), so rendering an extra frame
changes neither the scripted faults nor the other camera's draws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FRAME_FAULTS = ("black", "saturated", "torn")


@dataclass(frozen=True)
class FrameFault:
    """What happened to one frame.

    ``kind`` is one of ``"dropped"``, ``"black"``, ``"saturated"``, ``"torn"``.
    """

    kind: str
    tear_row: int | None = None  #: first shifted row of a torn frame
    tear_shift_px: int | None = None  #: sideways shift of the torn part


def _windows(name: str, windows) -> tuple[tuple[float, float], ...]:
    out = []
    for k, w in enumerate(windows):
        try:
            a, b = (float(x) for x in w)
        except (TypeError, ValueError):
            raise ValueError(f"{name}[{k}] must be [start_s, end_s], got {w!r}") from None
        if not (math.isfinite(a) and math.isfinite(b) and b >= a):
            raise ValueError(f"{name}[{k}] = {w!r}: must be finite with end_s >= start_s")
        out.append((a, b))
    return tuple(out)


def _in_windows(t: float, windows: tuple[tuple[float, float], ...]) -> bool:
    return any(a <= t < b for a, b in windows)


class FaultInjector:
    """The scenario's faults as functions of time, plus per-frame corruption.

    ``faults`` is a scenario ``Faults`` table (any object with its attributes).
    ``rng`` draws the glitch and spike directions; ``frame_rngs`` maps a camera name
    (``"down"``, ``"up"``) to the Generator for that camera's frame faults.
    """

    def __init__(
        self,
        faults,
        rng: np.random.Generator,
        *,
        frame_rngs: dict[str, np.random.Generator] | None = None,
        gust_spike_duration_s: float = 3.0,
    ):
        if not (math.isfinite(gust_spike_duration_s) and gust_spike_duration_s > 0):
            raise ValueError(f"gust_spike_duration_s must be > 0, got {gust_spike_duration_s!r}")
        self.faults = faults
        self._glitch_at = tuple(float(t) for t in faults.gps_glitch_at_s)
        self._glitch_m = float(faults.gps_glitch_m)
        self._glitch_s = float(faults.gps_glitch_duration_s)
        self._glitch_dir = [
            (math.cos(a), math.sin(a)) for a in rng.uniform(0, 2 * math.pi, len(self._glitch_at))
        ]
        self._spike_at = tuple(float(t) for t in faults.gust_spike_at_s)
        self._spike_mps = float(faults.gust_spike_mps)
        self._spike_s = float(gust_spike_duration_s)
        self._spike_dir = [
            (math.cos(a), math.sin(a)) for a in rng.uniform(0, 2 * math.pi, len(self._spike_at))
        ]
        self._blackouts = _windows("faults.blackout", faults.blackout)
        self._occlusions = _windows("faults.marker_occlusion", faults.marker_occlusion)
        self._drop = float(faults.frame_drop_rate)
        self._corrupt = float(faults.frame_corrupt_rate)
        self._frame_rngs = dict(frame_rngs or {})

    # -- scripted, functions of time ------------------------------------------------------
    def gps_glitch_offset(self, t: float) -> tuple[float, float]:
        """Horizontal jump (east, north) m of the GPS position at ``t`` s (glitches summed)."""
        dx = dy = 0.0
        for t0, (cx, cy) in zip(self._glitch_at, self._glitch_dir, strict=True):
            if t0 <= t < t0 + self._glitch_s:
                dx += self._glitch_m * cx
                dy += self._glitch_m * cy
        return dx, dy

    def gust_spike(self, t: float) -> tuple[float, float]:
        """Added wind (east, north) m/s at ``t`` s.

        Each spike adds ``U/2 (1 - cos(2 pi (t - t0) / T))`` from ``t0`` for ``T`` seconds.
        """
        wx = wy = 0.0
        for t0, (cx, cy) in zip(self._spike_at, self._spike_dir, strict=True):
            if t0 <= t < t0 + self._spike_s:
                u = (
                    0.5
                    * self._spike_mps
                    * (1.0 - math.cos(2.0 * math.pi * (t - t0) / self._spike_s))
                )
                wx += u * cx
                wy += u * cy
        return wx, wy

    def in_blackout(self, t: float) -> bool:
        """Whether the link is down at ``t``."""
        return _in_windows(t, self._blackouts)

    def marker_occluded(self, t: float) -> bool:
        """Whether the marker is hidden from the upward camera at ``t``."""
        return _in_windows(t, self._occlusions)

    # -- random, per frame ------------------------------------------------------------------
    def frame_fault(self, camera: str, shape: tuple[int, ...]) -> FrameFault | None:
        """Draw this frame's fault for ``camera`` (None = clean). Always draws the same amount."""
        rng = self._frame_rngs.get(camera)
        if rng is None:
            raise ValueError(
                f"camera = {camera!r}: no frame Generator (have {sorted(self._frame_rngs)})"
            )
        u = rng.random(4)
        h, w = int(shape[0]), int(shape[1])
        if u[0] < self._drop:
            return FrameFault("dropped")
        if u[0] < self._drop + self._corrupt:
            kind = FRAME_FAULTS[min(int(u[1] * len(FRAME_FAULTS)), len(FRAME_FAULTS) - 1)]
            if kind == "torn":
                row = 1 + int(u[2] * (h - 1))
                shift = 1 + int(u[3] * (w // 2))
                return FrameFault("torn", tear_row=min(row, h - 1), tear_shift_px=shift)
            return FrameFault(kind)
        return None

    def apply_frame_faults(
        self, camera: str, frame: np.ndarray
    ) -> tuple[np.ndarray | None, FrameFault | None]:
        """The frame as the controller receives it, and the fault applied (None = clean)."""
        fault = self.frame_fault(camera, frame.shape)
        return corrupt_frame(frame, fault), fault


def corrupt_frame(frame: np.ndarray, fault: FrameFault | None) -> np.ndarray | None:
    """Apply ``fault`` to a HxWx3 uint8 frame (a new array; None for a dropped frame)."""
    if fault is None:
        return frame
    if fault.kind == "dropped":
        return None
    if fault.kind == "black":
        return np.zeros_like(frame)
    if fault.kind == "saturated":
        # Over-exposure: gain 4 and an offset, clipped; most of the image goes white.
        out = frame.astype(np.uint16) * 4 + 60
        return np.minimum(out, 255).astype(np.uint8)
    if fault.kind == "torn":
        out = frame.copy()
        r, s = int(fault.tear_row), int(fault.tear_shift_px)
        out[r:] = np.roll(frame[r:], s, axis=1)
        return out
    raise ValueError(f"fault.kind = {fault.kind!r}: unknown frame fault")
