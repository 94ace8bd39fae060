"""The deck's upward fisheye camera at the helipad's centre, looking at the UAV's marker.

Per frame: the sky (:mod:`.sky`) at a coarse grid of rays, upsampled; the sun's disc; the
underside (:mod:`.underside`) with the lens's veiling glare over it; an occluder when the
marker is hidden (a fault); Gaussian read noise. When the sun is just behind the UAV the
marker's contrast collapses (the paper's Sec. VII-B warning); a camera looking up at a UAV
that sits on it sees the dark airframe only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ...camera import CAM_FROM_DECK, FisheyeCamera, upward_camera
from ..world import World, rotation_rpy
from .raster import Scratch, add_noise, as_vector, coarse_rays, noise_tile
from .sky import Sky
from .underside import Underside, airframe, project_fisheye


@dataclass(frozen=True, eq=False)
class UpTruth:
    """What the upward frame shows: the marker's corners (TL, TR, BR, BL as ArUco orders
    them) projected through the fisheye, ``None`` when the marker is not above the camera;
    ``marker_visible`` when all four are in the image and nothing hides the marker;
    ``marker_position_cam_m`` the marker's centre ``(3,)`` in the camera frame."""

    marker_corners_px: np.ndarray | None
    marker_visible: bool
    marker_position_cam_m: np.ndarray


class UpCameraRenderer:
    """Frames of the deck's upward fisheye camera at the helipad's centre, looking at the
    ArUco marker under the UAV (the marker's x axis along the UAV's heading, printed face
    down, at the UAV's position; it tilts with the UAV).

    ``underside_dn`` is the brightness of the marker's white in shade (lit from below by
    the sea and the deck), ``zenith_dn`` the clear sky at the zenith, both at
    ``exposure = 1``; ``glare_dn`` the lens's veiling glare next to the sun.
    ``map_tol_texels``: the largest error of the underside's interpolated texel maps
    (below 0, every pixel's map is exact).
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
        map_tol_texels: float = 0.03,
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
        cam = self.camera
        W, H = int(cam.width), int(cam.height)
        self._size = (W, H)
        rays, grid = coarse_rays(cam)
        gw, gh = grid
        self._sky_up = np.array(
            [[gw / W, 0.0, 0.5 * gw / W - 0.5], [0.0, gh / H, 0.5 * gh / H - 0.5]]
        )
        self._scratch = Scratch()
        self._underside = Underside(
            cam,
            airframe(self.marker_size_m, self.marker_id, self.dictionary),
            self._scratch,
            underside_gain=float(underside_dn) / 235.0,
            grid=grid,
            map_tol_texels=map_tol_texels,
        )
        self.airframe = self._underside.airframe
        self.sprite = self.airframe.sprite
        self._noise = noise_tile(np.random.default_rng([world.appearance_seed, 2]), 2.0, W * H * 3)
        self._sun = world.sun_direction_enu
        self._sky = Sky(self._sun, rays, grid, zenith_dn=zenith_dn, glare_dn=glare_dn)

    @property
    def zenith_dn(self) -> float:
        """The clear sky at the zenith (DN at exposure 1)."""
        return self._sky.zenith_dn

    @property
    def glare_dn(self) -> float:
        """The lens's veiling glare next to the sun (DN at exposure 1)."""
        return self._sky.glare_dn

    @property
    def underside_gain(self) -> float:
        """The marker's white in shade over 235 DN (its print)."""
        return self._underside.underside_gain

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
        (:func:`~saliency_landing.sim.world.rotation_rpy`); and its :class:`UpTruth`.
        ``occluded`` hides the marker behind something (a fault); ``rng`` draws the sensor
        noise (and the occluder's angle); ``exposure`` scales the gain (1 = nominal)."""
        p = as_vector(uav_position_enu, 3, "uav_position_enu")
        rpy = as_vector(uav_attitude_rpy, 3, "uav_attitude_rpy")
        if not (math.isfinite(exposure) and exposure > 0):
            raise ValueError(f"exposure must be a finite number > 0, got {exposure!r}")
        W, H = self._size
        cam_pos, R_deck = self.world.helipad_pose(float(t))
        R_cw = CAM_FROM_DECK @ R_deck.T  # world -> camera
        R_bw = rotation_rpy(*rpy)  # body -> world
        ax = R_cw @ R_bw[:, 0]  # marker x: the UAV's heading
        ay = R_cw @ -R_bw[:, 1]  # marker y: the UAV's right (printed face down)
        p0 = R_cw @ (p - cam_pos)
        sun_cam = R_cw @ self._sun
        corners_px, sun_px = self._marker_and_sun(p0, ax, ay, sun_cam)
        covered = p0[2] < 0.08  # sitting on the camera
        under = None if covered else self._underside.map(p0, ax, ay, corners_px, self.marker_size_m)
        hidden = under is not None and self._underside.hides_sun(ax, ay, p0, sun_cam)
        frame, glare = self._sky_frame(R_cw, sun_cam, exposure, sun_in_lens=not (covered or hidden))
        if sun_px is not None:  # the sun's disc, saturated
            sx, sy = sun_px.tolist()
            cv2.circle(frame, (round(sx * 16), round(sy * 16)), 5 * 16, (255, 255, 255),
                       -1, cv2.LINE_AA, 4)  # fmt: skip
        if covered:
            frame[:] = 10
        elif under is not None:
            self._underside.draw(frame, under, glare, exposure)
        if occluded and corners_px is not None and not covered:
            self._draw_occluder(frame, corners_px, rng)
        if self.noise:
            add_noise(frame, self._noise, rng)
        visible = corners_px is not None and not occluded and not covered
        if visible:
            xs, ys = corners_px[:, 0].tolist(), corners_px[:, 1].tolist()
            visible = min(xs) >= 0 and max(xs) <= W - 1 and min(ys) >= 0 and max(ys) <= H - 1
        return frame, UpTruth(corners_px, bool(visible), p0)

    def _marker_and_sun(self, p0, ax, ay, sun_cam):
        """The marker's corners (TL, TR, BR, BL) (4, 2) px, None unless all are in front of
        the lens, and the sun's pixel (2,), None unless the sun is 0.05 (sine) above the
        lens's horizon; projected together."""
        # In plain floats: p0 -+ s ax +- s ay, the same sums as numpy's for a few points.
        s = self.marker_size_m / 2
        (c0, c1, c2), (x0, x1, x2), (y0, y1, y2) = p0.tolist(), (s * ax).tolist(), (s * ay).tolist()
        left, right = (c0 - x0, c1 - x1, c2 - x2), (c0 + x0, c1 + x1, c2 + x2)
        pts = [
            (left[0] + y0, left[1] + y1, left[2] + y2),
            (right[0] + y0, right[1] + y1, right[2] + y2),
            (right[0] - y0, right[1] - y1, right[2] - y2),
            (left[0] - y0, left[1] - y1, left[2] - y2),
        ]
        front = min(p[2] for p in pts) > 1e-3
        sun_up = sun_cam[2] > 0.05
        if not front:
            pts = [(0.0, 0.0, 1.0)] * 4
        pts.append(tuple(sun_cam.tolist()) if sun_up else (0.0, 0.0, 1.0))
        px = project_fisheye(self.camera, np.array(pts))
        return (px[:4] if front else None), (px[4] if sun_up else None)

    def _sky_frame(self, R_cw, sun_cam, exposure: float, *, sun_in_lens: bool):
        """The full-resolution sky with glare (BGR uint8) and the coarse glare (uint8)."""
        W, H = self._size
        table = self._sky.at_rays(R_cw, sun_cam)
        sky, glare = self._sky.with_glare(table, sun_cam, exposure, sun_in_lens=sun_in_lens)
        # Bilinear from the coarse grid (cv2.resize's sample positions): warpAffine's
        # axis-aligned path is ~3x faster than cv2.resize's.
        frame = cv2.warpAffine(
            sky, self._sky_up, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        return frame, glare

    def _draw_occluder(self, frame, corners_px, rng) -> None:
        """Something between the camera and the marker (a leg, spray on the lens): a grey bar
        through the marker at an angle drawn from ``rng``."""
        centre = corners_px.mean(axis=0)
        span = float(np.max(np.linalg.norm(corners_px - centre, axis=1)))
        ang = float(rng.uniform(0, math.pi))
        d = np.array([math.cos(ang), math.sin(ang)]) * span * 1.6
        a, b = centre - d, centre + d
        cv2.line(frame, (round(a[0] * 16), round(a[1] * 16)), (round(b[0] * 16), round(b[1] * 16)),
                 (48, 48, 52), max(2, round(span * 0.9)), cv2.LINE_AA, 4)  # fmt: skip
