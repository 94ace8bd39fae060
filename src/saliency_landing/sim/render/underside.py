"""The UAV's underside seen by the upward fisheye: the marker plate, six arms and motors.

The plate carries the ArUco marker (``cv2.aruco.generateImageMarker``) on a white quiet
zone two cells wide, on a dark airframe (the paper's hexacopter, Fig. 1). Its sprite is
mapped through the homography of the underside's plane: a camera ray (x/z, y/z, 1) meets
the plane P(u, v) = p0 + u ax + v ay at (u, v, 1) ~ M^-1 ray, M = [ax ay p0]. The texel map
is exact on a lattice of every 5th or 3rd pixel and bilinear in between where that stays
within ``map_tol_texels``, else exact at every pixel; ``cv2.remap`` samples the sprite.
The arms and motors are polygons projected through the fisheye.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ...camera import FisheyeCamera
from .raster import (
    AA_SPILL_PX,
    ABOVE_MINUS_2,
    Mip,
    Scratch,
    below_f32,
    cross3,
    inset_directions,
    premultiply,
)

MAP_STEPS = (5, 3)  #: texel maps exact every 5th or 3rd pixel (odd: see Underside._roi_maps)


def project_fisheye(camera: FisheyeCamera, pts: np.ndarray) -> np.ndarray:
    """Pixels (N, 2) of camera-frame points (N, 3) with z > 0: what ``camera.project``
    computes (cv2.fisheye.projectPoints), without its argument checks. With no rotation
    and no translation projectPoints distorts (x/z, y/z), as cv2.fisheye.distortPoints
    does with the same arithmetic (the same pixels, to the bit), without the Jacobian
    that projectPoints always computes from Python (half the time)."""
    xy = pts[:, :2] / pts[:, 2:3]
    return cv2.fisheye.distortPoints(xy.reshape(-1, 1, 2), camera.K, camera.D).reshape(-1, 2)


@dataclass(frozen=True)
class Airframe:
    """The UAV's underside in the marker's plane (metres; x forward, y right): a dark plate
    carrying the marker on a white quiet zone two cells wide (a sprite), six arms and six
    motors."""

    sprite: Mip
    extent_m: float  # side of the sprite (the plate plus a transparent margin)
    plate_m: float  # half side of the plate
    arms: np.ndarray  # (6, 4, 2) quads
    motors: np.ndarray  # (6, 12, 2) polygons
    inset: np.ndarray  # (6 * 4 + 6 * 12, 2) inset directions of the arms' and motors' vertices
    arm_length_m: float
    arm_width_m: float
    motor_radius_m: float


def _plate_sprite(aruco_dict, marker_id: int, marker_size_m: float):
    """The plate's premultiplied BGRA sprite, its texels per metre, side (texels) and half
    side (m)."""
    cells = aruco_dict.markerSize + 2
    cell_px = 32
    marker_px = cells * cell_px
    ppm = marker_px / marker_size_m
    quiet = 2 * marker_size_m / cells  # two cells of white around the marker
    plate = marker_size_m / 2 + quiet + 0.04
    size = int(math.ceil(2 * plate * ppm / 32) * 32) + 32  # 16 transparent texels each side
    if (size - marker_px) % 2:
        size += 32
    c = (size - 1) / 2  # texel coordinate of the centre
    alpha = np.zeros((size, size), np.uint8)
    half = plate * ppm
    cv2.rectangle(
        alpha, (round((c - half + 0.5) * 16), round((c - half + 0.5) * 16)),
        (round((c + half - 0.5) * 16), round((c + half - 0.5) * 16)), 255, -1, cv2.LINE_AA, 4,
    )  # fmt: skip
    bgr = np.full((size, size, 3), 22.0, np.float32)  # dark airframe
    q0 = (size - marker_px) // 2 - 2 * cell_px
    q1 = q0 + marker_px + 4 * cell_px
    bgr[q0:q1, q0:q1] = 235.0  # white quiet zone
    marker = cv2.aruco.generateImageMarker(aruco_dict, int(marker_id), cells)
    marker = cv2.resize(marker, (marker_px, marker_px), interpolation=cv2.INTER_NEAREST)
    m0 = (size - marker_px) // 2
    bgr[m0 : m0 + marker_px, m0 : m0 + marker_px] = np.where(marker > 127, 235.0, 14.0)[..., None]
    return premultiply(bgr, alpha), ppm, size, plate


def airframe(marker_size_m: float, marker_id: int, dictionary: str) -> Airframe:
    """The underside of the paper's hexacopter (Fig. 1) around a marker of this size."""
    aruco_dict = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    sprite, ppm, size, plate = _plate_sprite(aruco_dict, marker_id, marker_size_m)
    arm_len, arm_w, motor_r = max(0.45, plate + 0.2), 0.035, 0.045
    arms, motors = [], []
    ring = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    for k in range(6):
        a = math.pi / 6 + k * math.pi / 3
        d, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        end = arm_len * d
        arms.append([n * arm_w / 2, end + n * arm_w / 2, end - n * arm_w / 2, -n * arm_w / 2])
        motors.append(end + motor_r * np.stack([np.cos(ring), np.sin(ring)], 1))
    return Airframe(
        sprite=Mip(sprite, ppm, levels=5),
        extent_m=size / ppm,
        plate_m=plate,
        arms=np.array(arms),
        motors=np.array(motors),
        inset=np.concatenate([inset_directions(np.asarray(p)) for p in arms + motors]),
        arm_length_m=arm_len,
        arm_width_m=arm_w,
        motor_radius_m=motor_r,
    )


def _unit_square_border() -> np.ndarray:
    """The outline of the square [-1, 1]^2, 9 points a side (36, 2)."""
    edge = np.linspace(-1.0, 1.0, 9)
    return np.concatenate(
        [
            np.stack([edge, np.ones(9)], 1),
            np.stack([np.ones(9), edge], 1),
            np.stack([edge, -np.ones(9)], 1),
            np.stack([-np.ones(9), edge], 1),
        ]
    )


def _arms_outside_plate(a: Airframe, level: int) -> np.ndarray:
    """The arms' quads (6, 4, 2) at mip ``level``: they start where the plate, opaque there
    at that level (4 cm inside its edge: beyond the anti-aliasing and the mip-map's blur of
    the finer levels), hides them; at the coarser levels, at the centre."""
    arms = a.arms.copy()
    if level <= 2:
        inner = a.plate_m - 0.04
        for quad in arms:  # vertices 0 and 3 sit at the centre, +- half the width
            side = quad[0] - quad[3]
            axis = (quad[1] + quad[2]) / 2
            axis /= np.linalg.norm(axis)
            r = min(
                (inner - abs(c)) / abs(d)
                for c, d in zip(side / 2, axis, strict=True)
                if abs(d) > 1e-9
            )
            quad[0], quad[3] = r * axis + side / 2, r * axis - side / 2
    return arms


class Underside:
    """Maps and draws the underside (:class:`Airframe`) in the fisheye ``camera``'s frames.

    ``underside_gain`` scales the sprite's light (the marker's white in shade over 235 DN);
    ``grid`` (gw, gh) is the size of the coarse grid the glare comes on.
    """

    def __init__(
        self,
        camera: FisheyeCamera,
        frame: Airframe,
        scratch: Scratch,
        *,
        underside_gain: float,
        grid,
        map_tol_texels: float,
    ):
        self.camera = camera
        self.airframe = a = frame
        self.sprite, self._extent = a.sprite, a.extent_m
        self.underside_gain = underside_gain
        self.map_tol_texels = float(map_tol_texels)
        self._scratch = scratch
        W, H = int(camera.width), int(camera.height)
        self._size = (W, H)
        self._focal = camera.focal_px
        xs, ys = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
        norm = camera.undistort_points(np.stack([xs.ravel(), ys.ravel()], 1))
        self._norm = norm.reshape(H, W, 2).astype(np.float32)  # x/z, y/z of each pixel's ray
        # The same on lattices of every 5th and every 3rd pixel, reaching beyond the image:
        # the nodes of the underside's texel maps (_roi_maps).
        self._lattice = {}
        for step in MAP_STEPS:
            lx, ly = np.meshgrid(
                step * np.arange((W - 1) // step + 3, dtype=np.float64),
                step * np.arange((H - 1) // step + 3, dtype=np.float64),
            )
            n = camera.undistort_points(np.stack([lx.ravel(), ly.ravel()], 1))
            self._lattice[step] = n.reshape(*lx.shape, 2).astype(np.float32)
        self._inside_hi: dict = {}  # per sprite shape: _roi_maps' bounds of its texels
        gw, gh = grid
        self._glare_roi = np.array([[gw / W, 0.0, 0.0], [0.0, gh / H, 0.0]])
        # Points of the underside in its plane (u, v), projected together each frame: the
        # outline of a unit square (scaled to the plate's), then the arms and motors.
        border = _unit_square_border()
        self._n_border = len(border)
        self._plane_uv = [
            np.concatenate(
                [border, _arms_outside_plate(a, k).reshape(-1, 2), a.motors.reshape(-1, 2)]
            )
            for k in range(len(self.sprite.levels))
        ]
        self._plane_dirs = np.concatenate([np.zeros_like(border), a.inset])  # inset directions
        self._border_scale = np.ones((len(self._plane_uv[0]), 1))
        # The farthest any part reaches from the centre (and a hair more: rounding).
        self._reach_m = 1.001 * max(
            a.arm_length_m + a.motor_radius_m,
            math.hypot(a.arm_length_m, a.arm_width_m / 2),
            math.sqrt(2) * a.plate_m,
        )
        self._arm_trig = [
            (math.cos(math.pi / 6 + k * math.pi / 3), math.sin(math.pi / 6 + k * math.pi / 3))
            for k in range(6)
        ]
        n_arm, n_mot = a.arms.shape[1], a.motors.shape[1]
        self._arm_slices = [slice(k * n_arm, (k + 1) * n_arm) for k in range(6)] + [
            slice(6 * n_arm + k * n_mot, 6 * n_arm + (k + 1) * n_mot) for k in range(6)
        ]

    def map(self, p0, ax, ay, corners_px, marker_size_m: float):
        """Where the underside lands: (its sprite remapped over the image region (premultiplied
        BGRA), the region (x0, y0, x1, y1), the arms' and motors' pixels (N, 2) and which
        are in front of the lens), or None if out of view. ``p0``: the plate's centre,
        ``ax``, ``ay`` its unit axes (camera frame); ``corners_px`` the marker's (4, 2)."""
        W, H = self._size
        # Sprite plane: P(u, v) = p0 + u ax + v ay, (u, v) metres, x right / y up on the print.
        # Mip level from the marker's projected size.
        if corners_px is not None:
            (x0, y0), (x1, y1), (x2, y2), (x3, y3) = corners_px.tolist()
            sides = (
                math.hypot(x0 - x3, y0 - y3) + math.hypot(x1 - x0, y1 - y0)
                + math.hypot(x2 - x1, y2 - y1) + math.hypot(x3 - x2, y3 - y2)
            )  # fmt: skip
            px_per_m = sides / 4 / marker_size_m
        else:
            px_per_m = self._focal / max(float(p0[2]), 1e-3)
        level = self.sprite.level(px_per_m)
        img, tpm = self.sprite.levels[level], self.sprite.texels_per_m[level]
        px, ok, border_ok = self._outline_pixels(p0, ax, ay, level, tpm)
        nb = self._n_border
        arms = (px[nb:], ok[nb:])
        if border_ok:
            xs, ys = px[:nb, 0].tolist(), px[:nb, 1].tolist()
            x0, y0 = max(0, math.floor(min(xs)) - 2), max(0, math.floor(min(ys)) - 2)
            x1, y1 = min(W, math.ceil(max(xs)) + 3), min(H, math.ceil(max(ys)) + 3)
            if x1 <= x0 or y1 <= y0:
                return None
            Hn = self._ray_to_texel(p0, ax, ay, tpm)
            maps = self._roi_maps(Hn, x0, y0, x1 - x0, y1 - y0, img.shape[:2])
        else:
            x0, y0, x1, y1 = 0, 0, W, H
            maps = self._exact_maps(p0, ax, ay, tpm)
        # The sprite over the region (now, while the maps are in the cache).
        sprite = cv2.remap(
            img, maps, None, cv2.INTER_LINEAR, dst=self._scratch.get("sp", (*maps.shape[:2], 4)),
            borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0, 0),
        )  # fmt: skip
        return sprite, (x0, y0, x1, y1), arms

    def _outline_pixels(self, p0, ax, ay, level: int, tpm: float):
        """Pixels of the plate's outline (where its edge's anti-aliasing and the bilinear
        sampling end, two texels out) and of the arms and motors moved in by OpenCV's
        anti-aliasing spill at the plate's scale; which are in front of the lens; and
        whether all the outline is."""
        a = self.airframe
        nb = self._n_border
        scale = self._border_scale
        scale[:nb] = a.plate_m + 2.0 / tpm
        dist = math.sqrt(float(p0 @ p0))
        spill = min(AA_SPILL_PX * max(dist, 1e-3) / self._focal, 0.3 * a.arm_width_m)
        cam = self._plane_uv[level] * scale
        cam += spill * self._plane_dirs
        cam = cam @ np.array((ax, ay))
        cam += p0
        ok = cam[:, 2] > 1e-3
        if ok.all():
            return project_fisheye(self.camera, cam), ok, True
        px = np.zeros((len(cam), 2))
        if ok.any():
            px[ok] = project_fisheye(self.camera, cam[ok])
        return px, ok, bool(ok[:nb].all())

    def _ray_to_texel(self, p0, ax, ay, tpm: float) -> np.ndarray:
        """The homography (3, 3) camera ray (x/z, y/z, 1) -> texel: (u, v, 1) = M^-1 ray for
        M = [ax ay p0] (the rows of M^-1: cross products of its columns over its
        determinant), then metres -> texels."""
        r0, r1, r2 = cross3(ay, p0), cross3(p0, ax), cross3(ax, ay)
        det = float(ax @ r0)
        r0 /= det
        r1 /= det
        r2 /= det
        c = tpm * self._extent / 2 - 0.5
        return np.array((tpm * r0 + c * r2, c * r2 - tpm * r1, r2))

    def _exact_maps(self, p0, ax, ay, tpm: float) -> np.ndarray:
        """Texel maps (H, W, 2) of the whole image when part of the airframe is level with
        the camera: each ray intersected with the plane, the rays that meet it behind the
        camera dropped."""
        W, H = self._size
        E = self._extent
        n = self._norm.reshape(-1, 2)
        rays = np.column_stack([n, np.ones(len(n))])
        normal = cross3(ax, ay)
        lam = (normal @ p0) / (rays @ normal)
        q = rays * lam[:, None]
        u = (q - p0) @ ax
        v = (q - p0) @ ay
        col = tpm * (u + E / 2) - 0.5
        row = tpm * (E / 2 - v) - 0.5
        bad = ~(lam > 0)
        col[bad] = row[bad] = -10.0
        return np.stack([col, row], 1).reshape(H, W, 2).astype(np.float32)

    def _bilinear_error(self, coarse: np.ndarray, shape) -> float:
        """Bilinear interpolation's error (texels) on the lattice map ``coarse``: at most an
        eighth of the largest of |d2x|, |d2y| and |d2x + d2y| (second differences at a
        node), where the map reads the sprite (``shape``: its rows and columns; beyond it
        remap reads zeros anyway): -2 < col < columns + 1, -2 < row < rows + 1 (cv2.inRange's
        bounds are inclusive: the nearest float32 values inside)."""
        mid = coarse[1:-1, 1:-1]
        hi = self._inside_hi.get(shape)
        if hi is None:
            hi = self._inside_hi[shape] = (below_f32(shape[1] + 1), below_f32(shape[0] + 1))
        inside = cv2.inRange(mid, ABOVE_MINUS_2, hi)
        mid = mid * 2
        d2x = coarse[1:-1, 2:] + coarse[1:-1, :-2]
        d2x -= mid
        d2y = coarse[2:, 1:-1] + coarse[:-2, 1:-1]
        d2y -= mid
        mid = d2x + d2y
        np.abs(mid, out=mid)
        np.abs(d2x, out=d2x)
        np.abs(d2y, out=d2y)
        np.maximum(mid, d2x, out=mid)
        np.maximum(mid, d2y, out=mid)
        mid = np.maximum(mid[..., 0], mid[..., 1])  # (max over axis 2: 5x slower)
        return cv2.minMaxLoc(mid, mask=inside)[1] / 8  # 0 if nothing is inside

    def _roi_maps(self, Hn: np.ndarray, x0: int, y0: int, w: int, h: int, shape) -> np.ndarray:
        """Texel coordinates (h, w, 2) of the pixels of the region at (x0, y0): the ray ->
        texel homography ``Hn`` applied exactly on the nodes of a lattice of every 5th (or
        3rd) pixel and bilinear between, where that is within map_tol_texels of the exact
        map on the sprite (its ``shape``, rows and columns); else at every pixel."""
        tol = self.map_tol_texels
        err = 0.0
        for step in MAP_STEPS:
            if err * (step / MAP_STEPS[0]) ** 2 > 0.9 * tol:
                continue  # the error scales with the square of the step
            i0, j0 = x0 // step, y0 // step
            nx = (x0 + w - 1) // step - i0 + 2  # nodes up to (at least) the last pixel
            ny = (y0 + h - 1) // step - j0 + 2
            coarse = cv2.perspectiveTransform(self._lattice[step][j0 : j0 + ny, i0 : i0 + nx], Hn)
            if step == MAP_STEPS[0] and nx > 2 and ny > 2:
                err = self._bilinear_error(coarse, shape)
                if err > tol:
                    continue
            # cv2.resize by an odd factor puts node i at pixel step i + (step - 1) / 2.
            fine = cv2.resize(
                coarse,
                (step * nx, step * ny),
                dst=self._scratch.get("map", (step * ny, step * nx, 2), np.float32),
                interpolation=cv2.INTER_LINEAR,
            )
            o = (step - 1) // 2
            ox, oy = o + x0 - step * i0, o + y0 - step * j0
            return fine[oy : oy + h, ox : ox + w]
        return cv2.perspectiveTransform(self._norm[y0 : y0 + h, x0 : x0 + w], Hn)

    def hides_sun(self, ax, ay, p0, sun_cam) -> bool:
        """Whether the opaque airframe (plate, arms, motors) on the plane through ``p0``
        spanned by the unit vectors ``ax``, ``ay`` covers the sun's disc."""
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = ax.tolist(), ay.tolist(), p0.tolist()
        s0, s1, s2 = sun_cam.tolist()
        if s2 <= 0:
            return False
        n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        lam = (n0 * c0 + n1 * c1 + n2 * c2) / (n0 * s0 + n1 * s1 + n2 * s2)
        if lam <= 0:  # the sun's ray does not meet the underside's plane
            return False
        q0, q1, q2 = lam * s0 - c0, lam * s1 - c1, lam * s2 - c2
        u, v = q0 * a0 + q1 * a1 + q2 * a2, q0 * b0 + q1 * b1 + q2 * b2
        if math.hypot(u, v) > self._reach_m:
            return False  # beyond every part (the usual case: a quick answer)
        a = self.airframe
        if max(abs(u), abs(v)) <= a.plate_m:
            return True
        for c, s in self._arm_trig:
            along = u * c + v * s
            across = -u * s + v * c
            if 0 <= along <= a.arm_length_m and abs(across) <= a.arm_width_m / 2:
                return True
            if math.hypot(along - a.arm_length_m, across) <= a.motor_radius_m:
                return True
        return False

    def draw(self, frame, under, glare: np.ndarray, exposure) -> None:
        """Composite the arms and the plate (``under``: :meth:`map`), plus the lens glare over
        them (``glare``: coarse, uint8)."""
        sprite, (x0, y0, x1, y1), arms = under
        h, w = y1 - y0, x1 - x0
        buf = self._scratch
        self._draw_arms(frame, arms, exposure)
        alpha = cv2.extractChannel(sprite, 3, dst=buf.get("a", (h, w)))
        if not cv2.countNonZero(alpha):
            return
        # The sprite is grey (premultiplied); its light plus the glare on it, one channel:
        # gain * sprite + glare * alpha. The glare: bilinear from the coarse grid, as the sky.
        A = self._glare_roi
        A[0, 2] = (x0 + 0.5) * A[0, 0] - 0.5
        A[1, 2] = (y0 + 0.5) * A[1, 1] - 0.5
        light = cv2.warpAffine(
            glare, A, (w, h), dst=buf.get("gl", (h, w)),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        cv2.multiply(light, alpha, dst=light, scale=1 / 255)
        grey = cv2.extractChannel(sprite, 0, dst=buf.get("g", (h, w)))
        cv2.addWeighted(grey, self.underside_gain * exposure, light, 1.0, 0.0, dst=light)
        # frame = frame (1 - alpha) + light
        roi = frame[y0:y1, x0:x1]
        inv = cv2.bitwise_not(alpha, dst=alpha)
        cv2.multiply(roi, cv2.cvtColor(inv, cv2.COLOR_GRAY2BGR, dst=buf.get("i3", (h, w, 3))),
                     dst=roi, scale=1 / 255)  # fmt: skip
        cv2.add(roi, cv2.cvtColor(light, cv2.COLOR_GRAY2BGR, dst=buf.get("l3", (h, w, 3))), dst=roi)

    def _draw_arms(self, frame, arms, exposure) -> None:
        """The arms and motors, dark, as polygons projected through the fisheye (``arms``:
        their vertices' pixels, moved in by the anti-aliasing spill, and which are valid)."""
        px, ok = arms
        px *= 16
        q = px.round().astype(np.int32)  # as fill_convex(..., hull=False) rounds
        colour = (22.0 * self.underside_gain * exposure,) * 3
        if ok.all():
            for sl in self._arm_slices:
                cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)
        else:
            ok = ok.tolist()
            for sl in self._arm_slices:
                if all(ok[sl]):
                    cv2.fillConvexPoly(frame, q[sl], colour, cv2.LINE_AA, 4)
