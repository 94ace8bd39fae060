"""Test scenes with known answers: textured sea or grass, hulls, the H-pad, buoys, rings.

Everything is drawn in full-image pixels on ``HxWx3 uint8`` BGR images, from an explicit
``numpy.random.Generator``. Shapes are anti-aliased by drawing at 4x and area-averaging.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from saliency_landing.camera import PinholeCamera
from saliency_landing.perception.helipad import helipad_pattern

SS = 4  # supersampling factor of the shape masks

WHITE_HULL_BGR = (245, 250, 250)  # the scenario's hull [250, 250, 245] RGB


def _smooth_noise(rng: np.random.Generator, shape, sigma: float) -> np.ndarray:
    """Zero-mean, unit-std Gaussian random field with correlation length ~sigma px."""
    h, w = shape
    # Wide fields are drawn coarse and interpolated: the same look, a fraction of the cost.
    k = max(1, int(sigma // 3))
    small = (math.ceil(h / k) + 2, math.ceil(w / k) + 2)
    field = cv2.GaussianBlur(rng.standard_normal(small).astype(np.float32), (0, 0), sigma / k)
    if k > 1:
        field = cv2.resize(field, (small[1] * k, small[0] * k), interpolation=cv2.INTER_CUBIC)
        field = field[k : k + h, k : k + w]
    else:
        field = field[1 : 1 + h, 1 : 1 + w]
    field = field - float(field.mean())
    return field / max(float(field.std()), 1e-6)


def sea(
    rng: np.random.Generator,
    shape=(480, 640),
    *,
    colour_bgr=(105, 80, 35),
    texture: float = 12.0,
    glints: int = 60,
    whitecaps: int = 8,
) -> np.ndarray:
    """A textured sea: a blue-green base, swell, ripples, sun glints and a few whitecaps."""
    h, w = shape
    img = np.empty((h, w, 3), np.float32)
    img[:] = colour_bgr
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    theta = rng.uniform(0, math.pi)
    swell = np.sin((xx * math.cos(theta) + yy * math.sin(theta)) * (2 * math.pi / 37.0))
    ripples = _smooth_noise(rng, shape, 1.5)
    patches = _smooth_noise(rng, shape, 25.0)
    shade = texture * (0.5 * swell + 0.6 * ripples + 0.8 * patches)
    img += shade[:, :, None] * np.array([1.0, 0.9, 0.6], np.float32)
    for _ in range(glints):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        r = rng.uniform(0.6, 1.8)
        cv2.circle(
            img, (round(x * 16), round(y * 16)), round(r * 16), (240, 240, 240), -1, cv2.LINE_AA, 4
        )
    for _ in range(whitecaps):
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        axes = (round(rng.uniform(3, 7) * 16), round(rng.uniform(1, 2.5) * 16))
        cv2.ellipse(
            img,
            (round(x * 16), round(y * 16)),
            axes,
            rng.uniform(0, 180),
            0,
            360,
            (225, 228, 228),
            -1,
            cv2.LINE_AA,
            4,
        )
    return np.clip(img, 0, 255).astype(np.uint8)


def grass(rng: np.random.Generator, shape=(480, 640), *, texture: float = 18.0) -> np.ndarray:
    """A grass field: green base, darker and yellower patches, blade-scale texture."""
    h, w = shape
    img = np.empty((h, w, 3), np.float32)
    img[:] = (45, 120, 70)
    fine = _smooth_noise(rng, shape, 1.0)
    patches = _smooth_noise(rng, shape, 30.0)
    dry = np.clip(_smooth_noise(rng, shape, 45.0), 0, None)
    img += (texture * (0.7 * fine + 0.8 * patches))[:, :, None]
    img += (20 * dry)[:, :, None] * np.array([-0.5, 0.6, 1.2], np.float32)
    return np.clip(img, 0, 255).astype(np.uint8)


def _composite(img: np.ndarray, colour, alpha: np.ndarray) -> None:
    a = alpha[:, :, None].astype(np.float32)
    out = img.astype(np.float32) * (1 - a) + np.asarray(colour, np.float32) * a
    img[:] = np.clip(out + 0.5, 0, 255).astype(np.uint8)


def _polygon_alpha(shape, points: np.ndarray):
    """Anti-aliased coverage in [0, 1] of a polygon in full-image pixels, on its bounding ROI."""
    h, w = shape
    x0, y0 = (max(0, int(v) - 2) for v in points.min(axis=0))
    x1, y1 = min(w, int(points[:, 0].max()) + 3), min(h, int(points[:, 1].max()) + 3)
    big = np.zeros(((y1 - y0) * SS, (x1 - x0) * SS), np.uint8)
    local = points - (x0, y0)
    pts = np.round((local * SS + (SS - 1) / 2) * 16).astype(np.int32)
    cv2.fillPoly(big, [pts], 255, cv2.LINE_8, 4)
    alpha = cv2.resize(big, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    return (slice(y0, y1), slice(x0, x1)), alpha.astype(np.float32) / 255


def hull_polygon(center, length_px: float, width_px: float, angle_rad: float) -> np.ndarray:
    """Outline of a hull (a rectangle with a pointed bow) along ``angle_rad`` (image x axis = 0)."""
    L, W = length_px / 2, width_px / 2
    local = np.array([[-L, -W], [0.55 * L, -W], [L, 0.0], [0.55 * L, W], [-L, W]], dtype=np.float64)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(center, np.float64)


def draw_hull(img, center, length_px, width_px, angle_rad=0.0, colour_bgr=WHITE_HULL_BGR):
    """Draw a hull in place; returns its polygon."""
    poly = hull_polygon(center, length_px, width_px, angle_rad)
    roi, alpha = _polygon_alpha(img.shape[:2], poly)
    patch = img[roi].copy()
    _composite(patch, colour_bgr, alpha)
    img[roi] = patch
    return poly


def draw_helipad(
    img,
    center,
    size_px: float,
    angle_rad: float = 0.0,
    *,
    with_h: bool = True,
    black: float = 20.0,
    white: float = 245.0,
):
    """Draw the helipad (``helipad_pattern``) of side ``size_px`` centred at ``center``, rotated.

    With ``with_h=False`` the H is painted over in black: a white ring on a black square.
    """
    n = max(8, math.ceil(size_px))
    pattern = helipad_pattern(n)
    if not with_h:
        keep = np.zeros_like(pattern)
        c = (n - 1) / 2
        cv2.circle(
            keep, (round(c * 16), round(c * 16)), round(0.36 * n * 16), 255, -1, cv2.LINE_AA, 4
        )
        pattern = np.where(keep > 0, 0, pattern).astype(np.uint8)
    scale = size_px / n
    c = (n - 1) / 2
    half = 0.75 * size_px + 2  # the rotated square's half-diagonal, and a margin
    h, w = img.shape[:2]
    x0, x1 = max(0, int(center[0] - half)), min(w, int(center[0] + half) + 1)
    y0, y1 = max(0, int(center[1] - half)), min(h, int(center[1] + half) + 1)
    M = cv2.getRotationMatrix2D((c, c), -math.degrees(angle_rad), scale)
    M[:, 2] += np.asarray(center, np.float64) - np.array([c, c]) - (x0, y0)
    size = (x1 - x0, y1 - y0)
    value = cv2.warpAffine(pattern.astype(np.float32), M, size, flags=cv2.INTER_LINEAR)
    cover = cv2.warpAffine(np.ones((n, n), np.float32), M, size, flags=cv2.INTER_LINEAR)
    base = img[y0:y1, x0:x1].astype(np.float32)
    paint = black * cover + value * ((white - black) / 255.0)
    out = base * (1 - cover[:, :, None]) + paint[:, :, None]
    img[y0:y1, x0:x1] = np.clip(out + 0.5, 0, 255).astype(np.uint8)


def _roi(img, center, radius: float):
    h, w = img.shape[:2]
    x0, x1 = max(0, int(center[0] - radius) - 2), min(w, int(center[0] + radius) + 3)
    y0, y1 = max(0, int(center[1] - radius) - 2), min(h, int(center[1] + radius) + 3)
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    return (slice(y0, y1), slice(x0, x1)), np.hypot(xx - center[0], yy - center[1])


def draw_disk(img, center, radius_px: float, colour_bgr, *, shading: float = 0.35):
    """A shaded sphere seen from above (a buoy): colour darkening towards the rim."""
    roi, dist = _roi(img, center, radius_px)
    r = dist / radius_px
    alpha = np.clip((1.0 - r) * radius_px + 0.5, 0, 1)[:, :, None]
    light = 1.0 - shading * np.clip(r, 0, 1) ** 2
    col = np.asarray(colour_bgr, np.float32)[None, None, :] * light[:, :, None]
    base = img[roi].astype(np.float32)
    img[roi] = np.clip(base * (1 - alpha) + col * alpha + 0.5, 0, 255).astype(np.uint8)


def draw_ring(img, center, radius_px: float, width_px: float, colour_bgr=(245, 245, 245)):
    """An anti-aliased ring (a lifebuoy, or a circle without an H)."""
    roi, dist = _roi(img, center, radius_px + width_px)
    alpha = np.clip(width_px / 2 - np.abs(dist - radius_px) + 0.5, 0, 1)
    patch = img[roi].copy()
    _composite(patch, colour_bgr, alpha)
    img[roi] = patch


def degrade(
    img,
    rng: np.random.Generator,
    *,
    noise_std: float = 0.0,
    blur_sigma: float = 0.0,
    motion_px: float = 0.0,
    motion_angle_rad: float = 0.0,
    gain_gradient: float = 0.0,
) -> np.ndarray:
    """Optics and sensor: Gaussian blur, linear motion blur, an illumination ramp, noise."""
    out = img.astype(np.float32)
    if blur_sigma > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_sigma)
    if motion_px > 1:
        k = math.ceil(motion_px) | 1
        kernel = np.zeros((k, k), np.float32)
        c = k // 2
        dx, dy = math.cos(motion_angle_rad), math.sin(motion_angle_rad)
        p0 = (round((c - dx * motion_px / 2) * 16), round((c - dy * motion_px / 2) * 16))
        p1 = (round((c + dx * motion_px / 2) * 16), round((c + dy * motion_px / 2) * 16))
        cv2.line(kernel, p0, p1, 1.0, 1, cv2.LINE_AA, 4)
        out = cv2.filter2D(out, -1, kernel / kernel.sum())
    if gain_gradient:
        _h, w = out.shape[:2]
        ramp = 1.0 + gain_gradient * (np.linspace(-1, 1, w, dtype=np.float32)[None, :])
        out *= ramp[:, :, None]
    if noise_std > 0:
        out += rng.normal(0.0, noise_std, out.shape).astype(np.float32)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def flat(shape=(480, 640), colour_bgr=(128, 128, 128)) -> np.ndarray:
    img = np.empty((*shape, 3), np.uint8)
    img[:] = colour_bgr
    return img


def render_marker(
    camera,
    R: np.ndarray,
    t: np.ndarray,
    *,
    marker_size_m: float,
    marker_id: int = 7,
    dictionary: str = "DICT_4X4_50",
    plate: float = 1.6,
    shape=(480, 640),
    background: float = 170.0,
    supersample: int = 3,
) -> np.ndarray:
    """The grey image of an ArUco marker (on a white plate ``plate`` times its side) at pose (R, t).

    ``R`` is marker-to-camera, ``t`` the marker centre in the camera frame (metres). Rays of
    the camera model (``camera.undistort_points``) are intersected with the marker plane,
    so the wide-angle distortion is exact; pixels are supersampled and area-averaged.
    """
    side = 60  # 10 texels a module: bilinear lookups stay a low-pass, free of aliasing
    code = cv2.aruco.generateImageMarker(
        cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)), marker_id, side
    )
    h, w = shape
    half = plate * marker_size_m / 2
    edge = np.linspace(-half, half, 9)
    rim = np.concatenate(
        [np.stack([edge, np.full(9, s * half), np.zeros(9)], 1) for s in (-1, 1)]
        + [np.stack([np.full(9, s * half), edge, np.zeros(9)], 1) for s in (-1, 1)]
    )
    px = camera.project(rim @ R.T + t)
    x0 = max(0, int(px[:, 0].min()) - 3)
    x1 = min(w, int(px[:, 0].max()) + 4)
    y0 = max(0, int(px[:, 1].min()) - 3)
    y1 = min(h, int(px[:, 1].max()) + 4)
    img = np.full(shape, background, np.float32)
    if x1 <= x0 or y1 <= y0:
        return img.astype(np.uint8)
    ss = supersample
    us = x0 + (np.arange((x1 - x0) * ss) + 0.5) / ss - 0.5
    vs = y0 + (np.arange((y1 - y0) * ss) + 0.5) / ss - 0.5
    grid = np.stack(np.meshgrid(us, vs), -1).reshape(-1, 2)
    if isinstance(camera, PinholeCamera) and not np.any(camera.dist):
        normalised = (grid - camera.K[:2, 2]) / np.diag(camera.K)[:2]  # exact, and fast
    else:
        normalised = camera.undistort_points(grid)
    rays = np.concatenate([normalised, np.ones((len(grid), 1))], 1)
    n = R[:, 2]
    s = (n @ t) / (rays @ n)
    q = (rays * s[:, None] - t) @ R  # marker-frame coordinates
    u, v = q[:, 0] / marker_size_m, q[:, 1] / marker_size_m
    col = (u + 0.5) * side - 0.5
    row = (0.5 - v) * side - 0.5
    tex = cv2.copyMakeBorder(code, side, side, side, side, cv2.BORDER_CONSTANT, value=255)
    roi_shape = (len(vs), len(us))
    val = cv2.remap(
        tex.astype(np.float32),
        (col + side).astype(np.float32).reshape(roi_shape),
        (row + side).astype(np.float32).reshape(roi_shape),
        cv2.INTER_LINEAR,
        borderValue=255.0,
    ).ravel()
    on_plate = (np.abs(u) <= plate / 2) & (np.abs(v) <= plate / 2) & (s > 0)
    val = np.where(on_plate, 0.08 * 255 + 0.84 * val, background)
    roi = val.reshape(roi_shape).astype(np.float32)
    img[y0:y1, x0:x1] = cv2.resize(roi, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


def shadow(img, rng: np.random.Generator, strength: float) -> np.ndarray:
    """A soft-edged shadow over a random half-plane (partial illumination change)."""
    h, w = img.shape[:2]
    theta = rng.uniform(0, 2 * math.pi)
    cx, cy = rng.uniform(0, w), rng.uniform(0, h)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    side = ((xx - cx) * math.cos(theta) + (yy - cy) * math.sin(theta)) > 0
    side = cv2.GaussianBlur(side.astype(np.float32), (0, 0), 3)
    out = img.astype(np.float32) * (1 - strength * side)[:, :, None]
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def inspection_scene(
    rng: np.random.Generator,
    kind: str,
    altitude_m: float,
    focal_px: float,
    *,
    surface: str = "sea",
    near_border: bool = False,
    shade: bool = False,
    harsh: bool = False,
):
    """A nadir frame of the close-in inspection, with the object at a random place and rotation.

    ``kind``: "pad" (the H-pad on a white hull), "ring" (a white ring on a black square,
    no H, on a white hull), "buoy" (an orange sphere), "lifebuoy" (a white ring on the
    water), "deck" (a white hull without a pad) or "empty". The 1 m pad appears
    ``focal_px / altitude_m`` pixels wide. Returns ``(image, (x, y) of the object, size_px)``.
    """
    img = sea(rng) if surface == "sea" else grass(rng)
    size = focal_px / altitude_m
    h, w = img.shape[:2]
    if near_border:
        m = 0.5 * size + 2
        side = rng.integers(4)
        cx = [m, w - 1 - m, rng.uniform(m, w - m), rng.uniform(m, w - m)][side]
        cy = [rng.uniform(m, h - m), rng.uniform(m, h - m), m, h - 1 - m][side]
    else:
        mx, my = min(1.6 * size, w / 2), min(1.1 * size, h / 2)
        cx, cy = rng.uniform(mx, w - mx), rng.uniform(my, h - my)
    angle = rng.uniform(0, 2 * math.pi)
    if kind in ("pad", "ring", "deck") and not near_border and surface == "sea":
        draw_hull(img, (cx, cy), 3.0 * size, 2.0 * size, angle + rng.normal(0, 0.1))
    if kind == "pad":
        draw_helipad(img, (cx, cy), size, angle)
    elif kind == "ring":
        draw_helipad(img, (cx, cy), size, angle, with_h=False)
    elif kind == "buoy":
        r = 0.45 * size * rng.uniform(0.7, 1.3)
        draw_disk(img, (cx, cy), r, (0, 120, 255), shading=rng.uniform(0.1, 0.6))
    elif kind == "lifebuoy":
        draw_ring(img, (cx, cy), 0.42 * size * rng.uniform(0.8, 1.2), 0.12 * size)
    elif kind not in ("deck", "empty"):
        raise ValueError(f"kind = {kind!r}")
    if shade:
        img = shadow(img, rng, rng.uniform(0.3, 0.6))
    lo, hi = (6, 14) if harsh else (0, 8)
    img = degrade(
        img,
        rng,
        noise_std=rng.uniform(lo, hi),
        blur_sigma=rng.uniform(0.8, 1.8) if harsh else rng.uniform(0, 1.2),
        motion_px=rng.uniform(2, 5) if harsh else rng.uniform(0, 3),
        motion_angle_rad=rng.uniform(0, math.pi),
        gain_gradient=rng.uniform(-0.3, 0.3),
    )
    if harsh:
        img = np.clip(img * rng.uniform(0.45, 1.0), 0, 255).astype(np.uint8)
    return img, (float(cx), float(cy)), size
