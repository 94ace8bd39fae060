"""The UAV's gimbal-stabilised nadir camera, exact in geometry and cheap per frame.

Per frame: the surface's two periodic layers (:mod:`.textures`) mapped onto the plane
z = 0 by the exact ground-to-pixel affine of a nadir pinhole (``camera.ground_to_pixel``),
the fine layer at full resolution times the colour layer at half resolution, each from a
mip-map level whose texels are about one pixel; whitecaps and the Cox-Munk glint
(:mod:`.sea`); the bodies' shadows, sides and tops (:mod:`.bodies`); motion blur over the
shutter time (:mod:`.blur`); exposure (shutter and gain, applied before the sensor
saturates); lens distortion (rendered undistorted, then remapped); Gaussian read noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ...camera import PinholeCamera, downward_camera, nadir_rotation
from ..world import World
from .blur import MotionBlur
from .bodies import BodyLayout, SpriteCompositor, project_pinhole
from .raster import Scratch, add_noise, as_vector, clip_box, coarse_rays, line_kernel, noise_tile
from .scene import helipad_template, scene_appearance
from .sea import GlintShader, WhitecapShader, add_glitter
from .textures import TileWarper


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
        self.noise = bool(noise)
        self.appearance = scene_appearance(world)
        cam = self.camera
        self._scratch = _scratch = Scratch()
        self._noise = noise_tile(
            np.random.default_rng([world.appearance_seed, 1]), 2.0, cam.width * cam.height * 3
        )
        self._size = (int(cam.width), int(cam.height))
        self._half = ((cam.width + 1) // 2, (cam.height + 1) // 2)
        self._up2 = np.array([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]])  # full pixel 2j = half pixel j
        self._focal = cam.focal_px
        self._has_dist = bool(np.any(cam.dist))
        self._intrinsics = tuple(float(v) for v in cam.K[[0, 1, 0, 1], [0, 1, 2, 2]])
        self._warper = TileWarper()
        self._layout = BodyLayout(world, self.appearance, cam)
        self._compositor = SpriteCompositor(world, cam, _scratch)
        self._blur = MotionBlur(self._size, self._focal, float(shutter_s), _scratch)
        self._whitecaps = WhitecapShader(self.appearance, self._warper, self._half, _scratch)
        rays, grid = coarse_rays(cam)
        self._glint = GlintShader(world, rays, grid, self._size, self._half, glint_gain)
        self._distortion_map = None
        if np.any(cam.dist):
            # Render undistorted, then remap: each output pixel reads its undistorted position.
            xs, ys = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
            n = cam.undistort_points(np.stack([xs.ravel(), ys.ravel()], 1))
            u = cam.K[0, 0] * n[:, 0] + cam.K[0, 2]
            v = cam.K[1, 1] * n[:, 1] + cam.K[1, 2]
            m = np.stack([u, v], 1).reshape(cam.height, cam.width, 2).astype(np.float32)
            self._distortion_map = cv2.convertMaps(m, None, cv2.CV_16SC2)

    @property
    def shutter_s(self) -> float:
        """Exposure time (s) at ``exposure = 1``."""
        return self._blur.shutter_s

    @property
    def glint_gain(self) -> float:
        """Scale of the Cox-Munk glint (1 = physical)."""
        return self._glint.glint_gain

    def streak_px(self, velocity_enu, yaw_rad: float, altitude_m: float, *, exposure=1.0):
        """The motion blur's streak ``(2,)`` (x, y pixels) over the shutter time of a camera
        ``altitude_m`` above the datum moving at ``velocity_enu`` (2,) or (3,) m/s, image
        top along ``yaw_rad``: ``-(R_cam[:2, :2] v) f / z`` times the shutter; None when
        shorter than half a pixel (then no blur is applied)."""
        vel = np.asarray(velocity_enu, dtype=np.float64).ravel()
        return self._blur.streak(vel, math.sin(yaw_rad), math.cos(yaw_rad), altitude_m, exposure)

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
        C, vel = _check_render_args(position_enu, yaw_rad, velocity_enu, exposure)
        world = self.world
        cz = float(C[2])
        if cz <= 0.05:  # in the water (after a crash) or in the grass: nothing to see
            frame = np.full((self._size[1], self._size[0], 3), 12, np.uint8)
            if self.noise:
                add_noise(frame, self._noise, rng)
            decoys = (None,) * len(world.scenario.decoys)
            return frame, DownTruth(None, 0.0, False, False, None, decoys)
        t = float(t)
        R_cam = nadir_rotation(yaw_rad)
        sin_yaw, cos_yaw = math.sin(yaw_rad), math.cos(yaw_rad)
        detail, colour = self._surface(t, C, sin_yaw, cos_yaw, exposure)
        # The bodies in view, and their shadows on the surface (at half resolution: soft).
        helipad = world.helipad_pose(t)
        visible = self._layout.visible(t, C, R_cam, helipad, sin_yaw, cos_yaw)
        glint = self._glint.mean_glint(yaw_rad, exposure)
        if glint is not None:  # glitter (at half resolution), then the shadows dim it too
            add_glitter(colour, detail, glint, self.appearance.sparkle_lut, self._scratch)
        self._compositor.shadows(colour, visible)
        # Motion blur over the shutter time, along the image velocity of the ground.
        streak = self._blur.streak(vel, sin_yaw, cos_yaw, cz, exposure)
        frame, boxes = self._compose(detail, colour, visible, streak, C, R_cam, exposure)
        if self._distortion_map is not None:
            frame = cv2.remap(frame, *self._distortion_map, cv2.INTER_LINEAR)
        if self.noise:
            add_noise(frame, self._noise, rng)
        return frame, self._truth(helipad, C, R_cam, *boxes)

    def _surface(self, t: float, C, sin_yaw: float, cos_yaw: float, exposure: float):
        """The fine layer at full resolution (uint8, (H, W)) and the colour layer at half
        resolution (BGR, whitecaps blended) seen from ``C`` at time ``t``."""
        app, buf = self.appearance, self._scratch
        W, H = self._size
        hw, hh = self._half
        cx, cy, cz = C.tolist()
        px_m = cz / self._focal  # ground sampling distance at the datum
        ground = self._pixel_to_ground(cx, cy, cz, sin_yaw, cos_yaw)
        (dvx, dvy), (cvx, cvy) = app.detail_velocity.tolist(), app.colour_velocity.tolist()
        detail = self._warper.warp(
            app.detail, px_m, ground, dvx * t, dvy * t, (W, H), buf.get("d", (H, W))
        )
        # Half-resolution pixel j is full-resolution pixel 2j.
        (g00, g01, g02), (g10, g11, g12) = ground
        ground_h = ((2 * g00, 2 * g01, g02), (2 * g10, 2 * g11, g12))
        colour = self._warper.warp(
            app.colour, 2 * px_m, ground_h, cvx * t, cvy * t, self._half, buf.get("h4", (hh, hw, 4))
        )
        colour = cv2.cvtColor(colour, cv2.COLOR_BGRA2BGR, dst=buf.get("h3", (hh, hw, 3)))
        if exposure != 1.0:
            cv2.convertScaleAbs(colour, dst=colour, alpha=exposure)
        if app.whitecaps:
            self._whitecaps.blend(colour, t, px_m, ground_h, exposure)
        return detail, colour

    def _compose(self, detail, colour, visible, streak, C, R_cam, exposure):
        """The frame: the surface layers multiplied and the bodies drawn, blurred along
        ``streak`` (:meth:`MotionBlur.streak`, None: sharp); and the boxes
        (:meth:`SpriteCompositor.draw`)."""
        W, H = self._size
        hw, hh = self._half
        buf, blur = self._scratch, self._blur
        kernel = region = None
        by_layers = False
        if streak is not None:
            kernel = line_kernel(streak)
            region = blur.body_region(visible, kernel.shape[0] // 2)
            # Bodies over more than a quarter of the frame (low over a deck): the whole frame
            # is blurred at once, cheaper then than the layers and the bodies' region.
            rx0, ry0, rx1, ry1 = region[1] if region is not None else (0, 0, 0, 0)
            by_layers = (rx1 - rx0) * (ry1 - ry0) <= W * H // 4
        sharp = None
        if by_layers:
            # The fine layer at full resolution, the colour layer at half resolution by half
            # the streak (together a third of the values of the BGR frame).
            sharp = (colour, detail)
            detail = cv2.filter2D(detail, -1, kernel, dst=buf.get("db", (H, W)))
            colour = cv2.filter2D(
                colour, -1, line_kernel(streak / 2), dst=buf.get("hb", (hh, hw, 3))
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
            canvas = blur.sharp_canvas(sharp, region)
        boxes = self._compositor.draw(canvas, visible, C, R_cam, exposure)
        if by_layers:
            if region is not None:
                blur.blur_bodies(frame, canvas, region, kernel)
        elif kernel is not None:  # the whole frame at once
            frame = cv2.filter2D(frame, -1, kernel)
        return frame, boxes

    def _pixel_to_ground(self, cx: float, cy: float, a: float, s: float, c: float):
        """The affine pixel (u, v, 1) -> ENU (x, y) on the plane ``a`` metres below the
        camera at (cx, cy), image top along the yaw of sine ``s`` and cosine ``c``: its two
        rows."""
        fx, fy, u0, v0 = self._intrinsics
        return (
            (s * a / fx, -c * a / fy, cx - s * a * u0 / fx + c * a * v0 / fy),
            (-c * a / fx, -s * a / fy, cy + c * a * u0 / fx + s * a * v0 / fy),
        )

    def _truth(self, helipad, C, R_cam, target_box, px, decoy_boxes) -> DownTruth:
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
            square = self._layout.helipad_square
            pts = np.vstack([centre[None, :], centre + (R[:, :2] @ square).T])
            if self._has_dist:
                px = self.camera.project((pts - C) @ R_cam.T)
            else:
                px = project_pinhole(self._intrinsics, R_cam, C, pts)
        corners = px[1:]
        inside = all(-0.5 <= u <= W - 0.5 and -0.5 <= v <= H - 0.5 for u, v in corners.tolist())
        in_view = clip_box(corners, W, H) is not None
        return DownTruth(
            helipad_center_px=(float(px[0, 0]), float(px[0, 1])),
            helipad_radius_px=float(self._focal * helipad_template(world).ring_outer * s / depth),
            helipad_in_view=bool(in_view),
            helipad_fully_in_view=inside,
            target_box_px=target_box,
            decoy_boxes_px=tuple(decoy_boxes),
            helipad_corners_px=corners,
            helipad_distance_m=float(depth),
        )


def _check_render_args(position_enu, yaw_rad, velocity_enu, exposure):
    """The camera's position (3,) and velocity (2,) or (3,) as float64; ValueError naming
    the argument otherwise."""
    C = as_vector(position_enu, 3, "position_enu")
    vel = np.asarray(velocity_enu, dtype=np.float64).ravel()
    if vel.shape not in ((2,), (3,)) or not all(map(math.isfinite, vel.tolist())):
        raise ValueError(f"velocity_enu must be 2 or 3 finite numbers, got {velocity_enu!r}")
    if not (math.isfinite(yaw_rad)):
        raise ValueError(f"yaw_rad must be finite, got {yaw_rad!r}")
    if not (math.isfinite(exposure) and exposure > 0):
        raise ValueError(f"exposure must be a finite number > 0, got {exposure!r}")
    return C, vel
