"""Where the sun's glint lies: learned from the downward frames, in the tilt of the mirroring facet.

Sun glint on the sea comes from wave facets that mirror the sun into the camera. A ground
point needs a facet tilted by ``tilt`` (the half-angle between the sun and the camera as
seen from the point); facets that steep are common only up to about twice the sea's slope
spread (Cox & Munk 1954: sigma^2 = 0.003 + 5.12e-3 U, about 4 degrees on a calm sea and 11
at 7 m/s of wind). Inside that radius the glitter makes bright, flickering specks that can
pass for objects, so a view from there should not confirm a candidate.

The radius depends on the sea, which the UAV does not know. It sees it, though: with the
camera nadir, a pixel's tilt depends only on the yaw, so the mean brightness of many
frames at the search altitude, binned by tilt, shows the glint as a bright core around
the specular point while the moving sea texture and the few objects average out.
:class:`GlintZone` shrinks each frame to a coarse grid (40 x 30 cells), adds each cell to
the bin of its tilt, and takes as the radius the upper edge of the last bin, going out
from the specular point, whose mean stands ``excess_dn`` above the background (the mean
of each frame's 30th percentile), plus ``margin_deg``. Until ``min_frames`` frames are in, the radius is the prior
``default_deg``.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ..camera import PinholeCamera

GRID = (40, 30)  #: coarse cells (columns, rows) of the mean frame
BIN_DEG = 2.0  #: width of the tilt bins
_MIN_CELLS = 4  #: a bin needs this many cells to count
_YAW_STEP_RAD = math.radians(0.5)  #: the cells' tilts are recomputed per this much yaw


def facet_tilt_deg(sun_enu: np.ndarray, points_enu, camera_enu) -> np.ndarray:
    """Tilt (degrees) of the facet at each ground point ``(N, 2)`` (on the plane z = 0, the
    camera at ``camera_enu`` (3,) above it) that mirrors the sun (unit ENU vector) into the camera."""
    pts = np.asarray(points_enu, dtype=np.float64).reshape(-1, 2)
    cam = np.asarray(camera_enu, dtype=np.float64)
    to_cam = np.empty((len(pts), 3))
    to_cam[:, 0] = cam[0] - pts[:, 0]
    to_cam[:, 1] = cam[1] - pts[:, 1]
    to_cam[:, 2] = max(0.5, float(cam[2]))
    to_cam /= np.linalg.norm(to_cam, axis=1, keepdims=True)
    normal = to_cam + np.asarray(sun_enu, dtype=np.float64)
    cos_t = normal[:, 2] / np.linalg.norm(normal, axis=1)
    return np.degrees(np.arccos(np.clip(cos_t, -1.0, 1.0)))


class GlintZone:
    """The glint's radius in facet tilt, learned from the mean of the frames (module doc)."""

    def __init__(
        self,
        camera: PinholeCamera,
        sun_enu: np.ndarray | None,
        *,
        default_deg: float,
        margin_deg: float = 2.0,
        excess_dn: float = 5.0,
        min_frames: int = 100,
    ):
        self.camera = camera
        self.sun_enu = None if sun_enu is None else np.asarray(sun_enu, dtype=np.float64)
        self.default_deg = float(default_deg)
        self.margin_deg = float(margin_deg)
        self.excess_dn = float(excess_dn)
        self.min_frames = int(min_frames)
        self.frames = 0  #: frames in the mean
        n_bins = math.ceil(180.0 / BIN_DEG) + 1
        self._sums = np.zeros(n_bins)  # per tilt bin: brightness of its cells, summed over frames
        self._counts = np.zeros(n_bins)  # ... and how many cells
        self._background = 0.0  # sum over frames of each frame's background
        self._yaw_key: int | None = None
        self._bins: np.ndarray | None = None  # tilt bin of each coarse cell at that yaw
        self._radius: float | None = None  # cached estimate, None when stale

    def _cell_bins(self, yaw_rad: float) -> np.ndarray:
        cam = self.camera
        sx, sy = cam.width / GRID[0], cam.height / GRID[1]
        u, v = np.meshgrid((np.arange(GRID[0]) + 0.5) * sx, (np.arange(GRID[1]) + 0.5) * sy)
        ground = cam.pixel_to_ground(
            np.stack([u.ravel(), v.ravel()], 1), altitude_m=1.0, yaw_rad=yaw_rad
        )
        tilt = facet_tilt_deg(self.sun_enu, ground, (0.0, 0.0, 1.0))
        return np.floor(tilt / BIN_DEG).astype(np.int64)

    def add(self, frame: np.ndarray, yaw_rad: float) -> None:
        """Add a downward frame (BGR or grey uint8) taken at the search altitude with yaw ``yaw_rad``."""
        if self.sun_enu is None:
            return
        if float(frame[::8, ::8].std()) < 3.0:
            return  # a blank (black or saturated) frame says nothing about the glint
        key = round(math.remainder(float(yaw_rad), 2 * math.pi) / _YAW_STEP_RAD)
        if key != self._yaw_key:
            self._yaw_key = key
            self._bins = self._cell_bins(key * _YAW_STEP_RAD)
        small = cv2.resize(frame, GRID, interpolation=cv2.INTER_AREA)
        if small.ndim == 3:
            small = small.mean(axis=2)
        small = small.ravel().astype(np.float64)
        n = len(self._sums)
        self._sums += np.bincount(self._bins, weights=small, minlength=n)
        self._counts += np.bincount(self._bins, minlength=n)
        self._background += float(np.percentile(small, 30))
        self.frames += 1
        self._radius = None

    @property
    def learned(self) -> bool:
        """Whether the radius comes from the frames (else it is the prior ``default_deg``)."""
        return self.sun_enu is not None and self.frames >= self.min_frames

    @property
    def radius_deg(self) -> float:
        """Facet tilts below this are in the glint."""
        if not self.learned:
            return self.default_deg
        if self._radius is None:
            self._radius = self._estimate()
        return self._radius

    def _estimate(self) -> float:
        background = self._background / self.frames
        radius = None
        for b in np.flatnonzero(self._counts).tolist():
            if self._counts[b] < _MIN_CELLS * self.frames:
                continue  # a bin the frames barely touch
            if self._sums[b] / self._counts[b] - background > self.excess_dn:
                radius = (b + 1) * BIN_DEG
            else:
                break  # the glint ends (or, at the first bin, is not in view)
        if radius is None:
            return 0.0
        return radius + self.margin_deg

    def tilt_deg(self, camera_enu, point_enu) -> float:
        """Tilt of the facet mirroring the sun into the camera from ``point_enu``; 90 without a sun."""
        if self.sun_enu is None:
            return 90.0
        return float(facet_tilt_deg(self.sun_enu, point_enu, camera_enu)[0])
