"""The bodies of the downward view: which are in view, their pixels, shadows and drawing.

A body (:class:`~.scene.Body`) is a prism: its top (flat convex polygons and a sprite on
the plane of the tilted, heaving deck), its side (the convex hull of the top's outline and
the waterline) and its shadow (the top's outline cast along the sun onto z = 0). The
helipad is its pattern warped by the exact homography ``K R_cam [R0 R1 d] T`` of the deck
plane (:func:`~.raster.plane_homography`) over the square's exact anti-aliased coverage.
Decks are lit by the sun (Lambert) plus a fifth of it as skylight.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from ...camera import PinholeCamera
from ..world import World
from .raster import (
    AA_SPILL_PX,
    Mip,
    Scratch,
    blend_premultiplied,
    clip_box,
    fill_convex,
    fixed_point,
    hull_xy,
    inset_xy,
    min_edge,
    plane_homography,
)
from .scene import Body, BodyPoints, SceneAppearance


def project_pinhole(intrinsics, R_cam: np.ndarray, C: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Pixels (N, 2) of ENU points (N, 3) seen from ``C`` with rotation ``R_cam`` (world ->
    camera) by an undistorted pinhole of ``intrinsics`` (fx, fy, cx, cy)."""
    p = (pts - C) @ R_cam.T
    fx, fy, cx, cy = intrinsics
    z = p[:, 2]
    out = np.empty((len(p), 2))
    out[:, 0] = fx * p[:, 0] / z + cx
    out[:, 1] = fy * p[:, 1] / z + cy
    return out


class BodyLayout:
    """Where a world's bodies are in a nadir view: culling and the pixels of their points."""

    def __init__(self, world: World, appearance: SceneAppearance, camera: PinholeCamera):
        self.world = world
        cam = camera
        self._size = (int(cam.width), int(cam.height))
        self._focal = cam.focal_px
        self._intrinsics = tuple(float(v) for v in cam.K[[0, 1, 0, 1], [0, 1, 2, 2]])
        s = world.scenario.target.helipad_size_m
        #: (2, 4) corners of the helipad square in the deck frame (m): TL, TR, BR, BL
        self.helipad_square = (
            np.array([[-1, 1], [1, 1], [1, -1], [-1, -1]], dtype=np.float64) * s / 2
        ).T
        # Early rejection of far bodies (before their pose is computed): the horizontal
        # offset, per metre of depth, of the image's farthest corner.
        K = cam.K
        self._reach_per_m = math.hypot(
            max(K[0, 2], cam.width - K[0, 2]) / K[0, 0],
            max(K[1, 2], cam.height - K[1, 2]) / K[1, 1],
        )
        bound_gain = self._focal * math.hypot(1 / K[0, 0], 1 / K[1, 1])
        # Heave is a sum of three sinusoids of std / 2.45 each (world._DeckMotion): 4 std
        # bounds it. Decoys do not move horizontally (World.decoy_pose3d).
        heave = 4.0 * world.sea.heave_std_m + 0.1 if world.sea is not None else 0.1
        # (body, its fixed (x, y) or None, lowest top, bound in the image, its points)
        self._bodies = []
        for body in appearance.bodies:
            if body.kind == "target":
                points = BodyPoints(body, self.helipad_square.T)
                self._bodies.append((body, None, 0.0, 0.0, points))
            else:
                d = world.scenario.decoys[body.index]
                z_min = min(0.0, d.deck_height_m or 0.0) - heave
                xy = (float(d.position[0]), float(d.position[1]))
                bound = body.bound_m * bound_gain + 1.0
                self._bodies.append((body, xy, z_min, bound, BodyPoints(body)))
        sun = world.sun_direction_enu
        self._along = (sun / max(sun[2], 1e-6))[None, :]  # shadow offset per metre of height

    def visible(self, t: float, C: np.ndarray, R_cam: np.ndarray, helipad, s: float, c: float):
        """The bodies in view at ``t`` from ``C`` (ENU m, yaw's sine ``s`` and cosine ``c``),
        ``helipad`` the target's pose: ``[(body, (centre, R), points, pixels)]``."""
        world = self.world
        cx, cy, cz = C.tolist()
        visible = []
        reach = self._reach_per_m
        for body, xy, z_min, bound, points in self._bodies:
            if xy is None:
                pose = helipad
            elif math.hypot(xy[0] - cx, xy[1] - cy) > (cz - z_min) * reach + bound:
                continue  # far outside the view whatever its deck motion
            else:
                pose = world.decoy_pose3d(body.index, t)
            if self._in_view(body, pose[0], cx, cy, cz, s, c):
                px = self._pixels(points, *pose, C, R_cam)
                visible.append((body, pose, points, px))
        return visible

    def _in_view(self, body: Body, centre, cx, cy, cz, s, c) -> bool:
        """Whether the body, below the camera at (cx, cy, cz) (yaw's sine and cosine
        ``s``, ``c``), has its bounding circle touching the image."""
        x, y, z = centre.tolist()
        depth = cz - z
        if depth <= 0.05:  # at or above the camera: cannot be seen
            return False
        W, H = self._size
        fx, fy, u0, v0 = self._intrinsics
        dx, dy = x - cx, y - cy
        u = u0 + fx * (s * dx - c * dy) / depth  # nadir_rotation's rows: (s, -c, 0), (-c, -s, 0)
        v = v0 + fy * (-c * dx - s * dy) / depth
        r = body.bound_m * self._focal / depth
        return -r <= u <= W + r and -r <= v <= H + r

    def _pixels(self, points: BodyPoints, centre, R, C, R_cam) -> np.ndarray:
        """Pixels of a body's points at this pose (:class:`BodyPoints`' order): its top's
        outline, polygons (moved in on the deck by OpenCV's anti-aliasing spill, ~0.65 px),
        sprite corners and truth points, then its waterline and its shadow's outline."""
        local = points.local
        if points.dirs is not None:
            local = local + (AA_SPILL_PX * (C[2] - centre[2]) / self._focal) * points.dirs
        P = local @ R[:, :2].T + centre
        n = points.n_out
        if n:
            heading = math.atan2(R[1, 0], R[0, 0])
            c, s = math.cos(heading), math.sin(heading)
            cx, cy = centre[:2].tolist()
            base = points.outline @ np.array([[c, s, 0.0], [-s, c, 0.0]]) + (cx, cy, 0.0)
            top = P[:n]
            P = np.concatenate((P, base, top - top[:, 2:3] * self._along))
        return project_pinhole(self._intrinsics, R_cam, C, P)


class SpriteCompositor:
    """Draws the visible bodies (:meth:`BodyLayout.visible`) into a nadir frame: shadows on
    the half-resolution surface, then each body's side and top."""

    def __init__(self, world: World, camera: PinholeCamera, scratch: Scratch):
        self.world = world
        self.camera = camera
        self._size = (int(camera.width), int(camera.height))
        self._focal = camera.focal_px
        self._scratch = scratch
        self._sprite_levels: dict = {}
        self._shadow_dn = round(255 * (0.3 if world.is_sea else 0.5))  # shade in shadows

    def shadows(self, colour: np.ndarray, visible) -> None:
        """Darken the half-resolution surface colour (BGR, in place) in the bodies' shadows,
        cast along the sun."""
        hh, hw = colour.shape[:2]
        hulls = []
        for _, _, points, px in visible:
            n = points.n_out
            if n:  # the waterline and the shadow's outline; pixel 2j -> half pixel j
                k = len(points.local)
                hulls.append(hull_xy((px[k : k + 2 * n] * 0.5).tolist()))
        if not hulls:
            return
        xs = [x for hull in hulls for x, _ in hull]
        ys = [y for hull in hulls for _, y in hull]
        x0, y0 = max(0, math.floor(min(xs)) - 1), max(0, math.floor(min(ys)) - 1)
        x1, y1 = min(hw, math.ceil(max(xs)) + 2), min(hh, math.ceil(max(ys)) + 2)
        if x1 <= x0 or y1 <= y0:
            return
        h, w = y1 - y0, x1 - x0
        mask = self._scratch.get("sh", (h, w))
        mask[:] = 0
        for hull in hulls:
            q = fixed_point([(x - x0, y - y0) for x, y in hull])
            cv2.fillConvexPoly(mask, q, self._shadow_dn, lineType=cv2.LINE_AA, shift=4)
        keep = cv2.bitwise_not(mask, dst=mask)
        keep3 = cv2.cvtColor(keep, cv2.COLOR_GRAY2BGR, dst=self._scratch.get("sh3", (h, w, 3)))
        roi = colour[y0:y1, x0:x1]
        cv2.multiply(roi, keep3, dst=roi, scale=1 / 255)

    def draw(self, canvas, visible, C, R_cam, exposure: float):
        """Draw every visible body on ``canvas`` (BGR, in place); return the target's box,
        the helipad's centre and corners' pixels (5, 2) (None when not in view) and the
        decoys' boxes (``scenario.decoys`` order)."""
        target_box = None
        truth_px = None
        decoy_boxes: list = [None] * len(self.world.scenario.decoys)
        for body, pose, points, px in visible:
            box = self._draw_body(canvas, body, *pose, points, px, C, R_cam, exposure)
            if body.kind == "target":
                target_box = box
                truth_px = px[points.truth]
            else:
                decoy_boxes[body.index] = box
        return target_box, truth_px, decoy_boxes

    def _draw_body(self, frame, body: Body, centre, R, points, px, C, R_cam, exposure):
        """Draw one object in view (hull side, then its top); return its clipped box or None.
        ``px``: :meth:`BodyLayout._pixels` at this pose."""
        W, H = self._size
        sun = self.world.sun_direction_enu
        # Lambert lighting of the (tilted) top: sun plus a fifth of it as skylight.
        light = (0.2 + max(0.0, float(R[:, 2] @ sun))) / (0.2 + sun[2]) * exposure
        n = points.n_out
        silhouette = None
        if n and centre[2] > 0.01:  # a flat top has no side
            k = len(points.local)
            silhouette = np.concatenate((px[:n], px[k : k + n]))  # the top and the waterline
            fill_convex(frame, silhouette, tuple(v * exposure for v in body.side_bgr))
        if body.polys:
            q = np.round(px[points.polys] * 16).astype(np.int32)
            for sl, (_, _, bgr) in zip(body.poly_slices, body.polys, strict=True):
                colour = tuple(min(255.0, v * light) for v in bgr)
                cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)
        corners = px[points.corners]
        if body.kind == "target" and body.sprite is not None:
            self._draw_helipad(frame, body.sprite, centre, R, px[points.truth][1:], C, R_cam, light)
        elif body.sprite is not None:
            self._draw_sprite(frame, body, centre, R, corners, C, R_cam, light)
        return clip_box(corners if silhouette is None else silhouette, W, H)

    def _draw_sprite(self, frame, body: Body, centre, R, corners, C, R_cam, gain) -> None:
        """Warp a body's sprite by the homography of its plane into its image region
        (``corners``: the sprite's corners' pixels)."""
        W, H = self._size
        depth = C[2] - centre[2]
        k = body.sprite.level(self._focal / depth)
        key = (id(body), k)
        level = self._sprite_levels.get(key)
        if level is None:  # texel -> sprite metres
            img, tpm = body.sprite.levels[k], body.sprite.texels_per_m[k]
            ex, ey = body.extent_m
            T = np.array(
                [
                    [1 / tpm, 0.0, 0.5 / tpm - ex / 2],
                    [0.0, -1 / tpm, ey / 2 - 0.5 / tpm],
                    [0, 0, 1.0],
                ]
            )
            level = self._sprite_levels[key] = (img, T)
        img, T = level
        xs, ys = corners[:, 0].tolist(), corners[:, 1].tolist()
        x0, y0 = max(0, math.floor(min(xs))), max(0, math.floor(min(ys)))
        x1, y1 = min(W, math.ceil(max(xs)) + 1), min(H, math.ceil(max(ys)) + 1)
        if x1 <= x0 or y1 <= y0:
            return
        Hm = plane_homography(self.camera.K, R_cam, R, (centre - C).tolist(), T, x0, y0)
        warped = cv2.warpPerspective(
            img,
            Hm,
            (x1 - x0, y1 - y0),
            dst=self._scratch.get("w4", (y1 - y0, x1 - x0, 4)),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0, 0),
        )
        blend_premultiplied(frame[y0:y1, x0:x1], warped, self._scratch, gain)

    def _helipad_level(self, mip: Mip, k: int):
        """Mip level ``k`` of the helipad (grey or BGR), its texel -> deck metres affine and
        its edge DN (an int, or a BGR tuple)."""
        level = self._sprite_levels.get((id(mip), k))
        if level is None:
            img, tpm = mip.levels[k], mip.texels_per_m[k]
            s = self.world.scenario.target.helipad_size_m / 2
            T = np.array(
                [[1 / tpm, 0.0, 0.5 / tpm - s], [0.0, -1 / tpm, s - 0.5 / tpm], [0, 0, 1.0]]
            )
            edge = img[0, 0]
            edge_dn = int(edge) if img.ndim == 2 else tuple(float(v) for v in edge)
            level = self._sprite_levels[(id(mip), k)] = (img, T, edge_dn)
        return level

    def _draw_helipad(self, frame, mip: Mip, centre, R, corners, C, R_cam, gain) -> None:
        """Draw the helipad: its pattern (grey or BGR) warped by the homography of the deck's
        plane, over the square's exact coverage (an anti-aliased polygon moved in by OpenCV's
        spill: ``frame (1 - coverage) + gain pattern coverage``). ``corners``: its pixels."""
        W, H = self._size
        img, T, edge_dn = self._helipad_level(mip, mip.level(self._focal / (C[2] - centre[2])))
        poly = corners.tolist()
        poly = inset_xy(poly, min(AA_SPILL_PX, 0.3 * min_edge(poly)))
        xs, ys = [x for x, _ in poly], [y for _, y in poly]
        x0, y0 = max(0, math.floor(min(xs)) - 1), max(0, math.floor(min(ys)) - 1)
        x1, y1 = min(W, math.ceil(max(xs)) + 2), min(H, math.ceil(max(ys)) + 2)
        if x1 <= x0 or y1 <= y0:
            return
        h, w = y1 - y0, x1 - x0
        q = fixed_point(poly)
        cv2.fillConvexPoly(frame, q, (0, 0, 0), cv2.LINE_AA, 4)  # frame (1 - coverage)
        buf = self._scratch
        cover = buf.get("pc", (h, w))
        cover[:] = 0
        q -= np.array([16 * x0, 16 * y0], np.int32)
        cv2.fillConvexPoly(cover, q, 255, cv2.LINE_AA, 4)
        Hm = plane_homography(self.camera.K, R_cam, R, (centre - C).tolist(), T, x0, y0)
        grey = img.ndim == 2
        pattern = cv2.warpPerspective(
            img, Hm, (w, h), dst=buf.get("pw", (h, w) if grey else (h, w, 3)),
            flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=edge_dn,
        )  # fmt: skip
        roi = frame[y0:y1, x0:x1]
        if grey:
            cv2.multiply(pattern, cover, dst=pattern, scale=gain / 255)
            pattern = cv2.cvtColor(pattern, cv2.COLOR_GRAY2BGR, dst=buf.get("p3", (h, w, 3)))
        else:
            cover3 = cv2.cvtColor(cover, cv2.COLOR_GRAY2BGR, dst=buf.get("p3", (h, w, 3)))
            cv2.multiply(pattern, cover3, dst=pattern, scale=gain / 255)
        cv2.add(roi, pattern, dst=roi)
