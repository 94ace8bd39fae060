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
of each frame's 30th percentile), plus ``margin_deg``. Until ``min_frames`` frames are in,
the radius is the prior ``default_deg``.

The functions below the zone are the mission's glint geometry, pure over explicit
arguments: how far the glint reaches past the nadir (2 R - Z), where to hover to see a
point out of it, the sweep of a cell along the sun's axis, the search heading and how much
of a cell the glint hides on the sun's side. Angles in degrees, distances in metres (ENU).

Beyond the paper: see docs/decisions/0015-glint-learn.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import PinholeCamera

GRID = (40, 30)  #: coarse cells (columns, rows) of the mean frame
BIN_DEG = 2.0  #: width of the tilt bins
_MIN_CELLS = 4  #: a bin needs this many cells to count
_YAW_STEP_RAD = math.radians(0.5)  #: the cells' tilts are recomputed per this much yaw


def facet_tilt_deg(sun_enu: np.ndarray, points_enu, camera_enu) -> np.ndarray:
    """Tilt (degrees) of the facet at each ground point ``(N, 2)`` (on the plane z = 0, the
    camera at ``camera_enu`` (3,) above it) that mirrors the sun (unit ENU vector) into the
    camera."""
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
        self._bins: dict[int, np.ndarray] = {}  # per yaw key: the tilt bin of each coarse cell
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
        """Add a downward frame (BGR or grey uint8) taken at the search altitude at ``yaw_rad``."""
        if self.sun_enu is None:
            return
        if float(frame[::8, ::8].std()) < 3.0:
            return  # a blank (black or saturated) frame says nothing about the glint
        key = round(math.remainder(float(yaw_rad), 2 * math.pi) / _YAW_STEP_RAD)
        bins = self._bins.get(key)
        if bins is None:  # at most 2 pi / _YAW_STEP_RAD + 1 keys
            bins = self._bins[key] = self._cell_bins(key * _YAW_STEP_RAD)
        small = cv2.resize(frame, GRID, interpolation=cv2.INTER_AREA)
        if small.ndim == 3:
            small = small.mean(axis=2)
        small = small.ravel().astype(np.float64)
        n = len(self._sums)
        self._sums += np.bincount(bins, weights=small, minlength=n)
        self._counts += np.bincount(bins, minlength=n)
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


@dataclass(frozen=True, eq=False)
class SunGeometry:
    """The sun as the mission's glint geometry needs it: zenith angle and horizontal direction."""

    zenith_deg: float  #: Z, the sun's angle from the zenith
    xy: np.ndarray  #: (2,) the east and north components of the unit vector to the sun
    xy_norm: float  #: their length (sin Z)

    @classmethod
    def from_enu(cls, sun_enu: np.ndarray | None) -> SunGeometry | None:
        """From a unit ENU vector towards the sun; None when unknown or overhead."""
        if sun_enu is None or math.hypot(sun_enu[0], sun_enu[1]) < 1e-6:
            return None
        zenith = math.degrees(math.acos(min(1.0, float(sun_enu[2]))))
        return cls(zenith, np.asarray(sun_enu[:2], dtype=np.float64), math.hypot(*sun_enu[:2]))

    @property
    def unit_xy(self) -> np.ndarray:
        """(2,) unit horizontal direction towards the sun."""
        return self.xy / self.xy_norm


def glint_past_nadir_deg(radius_deg: float, zenith_deg: float) -> float:
    """How far a glint of facet-tilt radius R reaches past the nadir, away from the sun: 2 R - Z.

    Seen from straight above, the facet that mirrors the sun into the camera is tilted by
    Z / 2; a point theta past the nadir on the side away from the sun needs (Z + theta) / 2,
    which stays below R up to theta = 2 R - Z (negative: the glint starts Z - 2 R sunward).
    """
    return 2.0 * radius_deg - zenith_deg


def nadir_in_glint(radius_deg: float, sun: SunGeometry | None, *, nadir_deg: float) -> bool:
    """Whether the glint reaches more than ``nadir_deg`` past the nadir; False without a sun.

    See docs/decisions/0018-glint-nadir-deg.md.
    """
    if sun is None:
        return False
    return glint_past_nadir_deg(radius_deg, sun.zenith_deg) > nadir_deg


def sunward_offset(
    sun: SunGeometry | None,
    radius_deg: float,
    *,
    altitude_m: float,
    hover_deg: float,
    nadir_deg: float,
    cell_m: float,
) -> np.ndarray:
    """(2,) ENU offset from a point to a hover ``altitude_m`` above it that sees it clear.

    Zero unless the glint covers the nadir (:func:`nadir_in_glint`) and ``hover_deg`` >= 0;
    else the view angle theta = 2 R - Z + ``hover_deg`` (at most 80) towards the sun, the
    distance ``altitude_m`` tan(theta) capped at 0.45 ``cell_m`` (the hover stays in its cell).
    See docs/decisions/0017-glint-hover-deg.md.
    """
    if hover_deg < 0 or not nadir_in_glint(radius_deg, sun, nadir_deg=nadir_deg):
        return np.zeros(2)
    theta = min(80.0, glint_past_nadir_deg(radius_deg, sun.zenith_deg) + hover_deg)
    d = min(altitude_m * math.tan(math.radians(theta)), 0.45 * cell_m)
    return d * sun.xy / sun.xy_norm


def glint_sweep(
    sun: SunGeometry,
    radius_deg: float,
    *,
    camera: PinholeCamera,
    altitude_m: float,
    cell_m: float,
    baseline_m: float,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Offsets (2,) from a cell's centre where a sweep along the sun's axis starts and ends, a yaw.

    Seen from the UAV, the clear band lies from ``near`` = a tan(2 R - Z) to ``far`` (half
    the footprint's long side less a tenth of its short side) on the anti-sun side; the cell
    reaches ``half`` = c/2 (|s_x| + |s_y|) along the sun's unit axis s. Starting at half +
    near + b/2 sunward and ending at min(far - half - b, start - b) lets the band cross the
    whole cell (b = ``baseline_m``). The yaw puts the image's long (u) side along s. See
    docs/decisions/0019-glint-sweep.md.
    """
    s = sun.xy / sun.xy_norm
    near = altitude_m * math.tan(
        math.radians(min(80.0, glint_past_nadir_deg(radius_deg, sun.zenith_deg)))
    )
    long_m, short_m = camera.footprint_m(altitude_m)
    far = 0.5 * long_m - 0.1 * short_m
    half = 0.5 * cell_m * (abs(float(s[0])) + abs(float(s[1])))
    b = baseline_m
    start = half + near + 0.5 * b
    end = min(far - half - b, start - b)
    yaw = math.remainder(math.atan2(float(s[1]), float(s[0])) + 0.5 * math.pi, 2 * math.pi)
    return start * s, end * s, yaw


def sun_side_hidden_m(
    sun: SunGeometry, radius_deg: float, *, altitude_m: float, cell_m: float
) -> float:
    """How far (m) a cell hovered at its centre reaches sunward into the glint (negative: none).

    A point x metres sunward of the hover needs a facet tilted by (Z - atan(x / a)) / 2, in
    the glint once x > a tan(Z - 2 R); the cell reaches c/2 (|s_x| + |s_y|) along s. See
    docs/decisions/0031-datum-glint-look.md.
    """
    s = sun.xy / sun.xy_norm
    clear_deg = min(80.0, max(0.0, -glint_past_nadir_deg(radius_deg, sun.zenith_deg)))
    clear_m = altitude_m * math.tan(math.radians(clear_deg))
    return 0.5 * cell_m * (abs(float(s[0])) + abs(float(s[1]))) - clear_m


def grid_yaw(yaw_rad: float, sun_xy: np.ndarray | None = None) -> float:
    """The grid axis (a quarter turn, radians) nearest ``yaw_rad``; with ``sun_xy`` (2,), the
    nearer of the two that put the footprint's long side (the image's u axis) along the sun's axis.

    A sun on the grid's diagonal rounds half up, after rounding off the last bits of atan2,
    so that every machine turns the same way. See docs/decisions/0013-search-yaw.md.
    """
    quarter = math.pi / 2
    if sun_xy is None:
        return math.remainder(round(yaw_rad / quarter) * quarter, 2 * math.pi)
    s = sun_xy
    quarters = round((math.atan2(float(s[1]), float(s[0])) + quarter) / quarter, 6)
    along = math.floor(quarters + 0.5) * quarter
    choices = (along, along + math.pi)
    best = min(choices, key=lambda y: abs(math.remainder(y - yaw_rad, 2 * math.pi)))
    return math.remainder(best, 2 * math.pi)


def view_glint_tilt_deg(
    sun_enu: np.ndarray | None, uav_enu: np.ndarray, deck_z_m: float, point_enu
) -> float:
    """Tilt (degrees) of the facet at surface point ``point_enu`` (2,) that mirrors the sun into
    a camera at ``uav_enu`` (3,), its height measured from the deck plane ``deck_z_m``; 90
    without a sun (no glint to avoid)."""
    if sun_enu is None:
        return 90.0
    camera = (float(uav_enu[0]), float(uav_enu[1]), float(uav_enu[2]) - float(deck_z_m))
    return float(facet_tilt_deg(sun_enu, point_enu, camera)[0])
