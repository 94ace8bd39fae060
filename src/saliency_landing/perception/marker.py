"""The station's view of the UAV: ArUco marker pose from the deck's upward camera (Sec. VI).

``cv2.aruco.ArucoDetector`` finds the marker; its corners (TL, TR, BR, BL) are
undistorted to normalised coordinates when the camera is the wide-angle fisheye
(:class:`~saliency_landing.camera.FisheyeCamera`) and go straight to PnP with K and
``dist`` for a pinhole. ``solvePnPGeneric(..., SOLVEPNP_IPPE_SQUARE)`` returns both
solutions of the planar ambiguity; the one with the smaller pixel reprojection error,
among those that face the camera, wins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import FisheyeCamera, PinholeCamera
from ..config import MarkerParams

_EYE = np.eye(3)
_NO_DIST = np.zeros(5)
_PREV = np.array([3, 0, 1, 2])
_REFINEMENT = {
    "none": cv2.aruco.CORNER_REFINE_NONE,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
}


def marker_object_points(marker_size_m: float) -> np.ndarray:
    """ArUco corner model ``(4, 3)`` m: TL, TR, BR, BL at ``(-+s/2, +-s/2, 0)``, z out of the face.

    ``s`` is ``marker_size_m``, the printed side of the marker's black square.
    """
    h = marker_size_m / 2
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined ``cv2.aruco`` dictionary called ``name`` (e.g. ``"DICT_4X4_50"``)."""
    code = (
        getattr(cv2.aruco, name, None)
        if isinstance(name, str) and name.startswith("DICT_")
        else None
    )
    if not isinstance(code, int):
        raise ValueError(f"dictionary = {name!r}: not a cv2.aruco predefined dictionary")
    return cv2.aruco.getPredefinedDictionary(code)


@dataclass(frozen=True, eq=False)
class MarkerPose:
    """The marker in the camera frame (OpenCV axes: x right, y down, z along the optical axis)."""

    position_m: np.ndarray  #: (3,) marker centre in the camera frame, metres
    rotation: np.ndarray  #: (3, 3) marker-to-camera rotation
    rvec: np.ndarray  #: (3,) the same rotation as a Rodrigues vector
    marker_id: int
    reprojection_error_px: float  #: RMS pixel distance of the reprojected model to corners_px
    corners_px: np.ndarray  #: (4, 2) detected corners TL, TR, BR, BL, pixels


class MarkerPoseEstimator:
    """Marker detection and pose through a pinhole or fisheye camera model."""

    def __init__(
        self,
        camera: PinholeCamera | FisheyeCamera,
        marker_size_m: float,
        dictionary: str | None = None,
        params: MarkerParams | None = None,
    ):
        if params is None:
            params = MarkerParams()
        if not isinstance(params, MarkerParams):
            raise ValueError(f"params must be a MarkerParams, got {params!r}")
        if not isinstance(camera, PinholeCamera | FisheyeCamera):
            raise ValueError(
                f"camera must be a PinholeCamera or FisheyeCamera, got {type(camera).__name__}"
            )
        if not (
            isinstance(marker_size_m, int | float)
            and np.isfinite(marker_size_m)
            and marker_size_m > 0
        ):
            raise ValueError(f"marker_size_m must be a finite number > 0, got {marker_size_m!r}")
        self.camera = camera
        self.params = params
        self.marker_size_m = float(marker_size_m)
        self.dictionary_name = dictionary if dictionary is not None else params.dictionary
        detector_params = cv2.aruco.DetectorParameters()
        detector_params.cornerRefinementMethod = _REFINEMENT[params.corner_refinement]
        #: The underlying detector (exposed so benchmarks can time detection alone).
        self.detector = cv2.aruco.ArucoDetector(
            aruco_dictionary(self.dictionary_name), detector_params
        )
        self._object = marker_object_points(self.marker_size_m)
        self._fisheye = isinstance(camera, FisheyeCamera)
        self._bits = int(aruco_dictionary(self.dictionary_name).markerSize)

    def estimate(self, image) -> MarkerPose | None:
        """The marker's pose in an ``HxWx3`` BGR or ``HxW`` grey ``uint8`` image, or None.

        With ``params.marker_id >= 0`` only that id is used; otherwise the largest marker.
        """
        grey = _as_grey(image)
        corners, ids, _ = self.detector.detectMarkers(grey)
        if ids is None or len(ids) == 0:
            return None
        ids = ids.ravel()
        best, best_area = None, 0.0
        for k, marker_id in enumerate(ids):
            if self.params.marker_id >= 0 and int(marker_id) != self.params.marker_id:
                continue
            area = abs(float(cv2.contourArea(corners[k].reshape(4, 2).astype(np.float32))))
            if area > best_area:
                best, best_area = k, area
        if best is None:
            return None
        pts = corners[best].reshape(4, 2).astype(np.float64)
        choice = None
        if self.params.edge_refinement:
            refined = self._edge_corners(grey, pts)
            if refined is not None:
                # Lines fitted in normalised coordinates: the model is already undistorted.
                choice = self._solve(refined, _EYE, _NO_DIST, pts)
                if choice is not None and choice[0] > 2.0:
                    choice = None  # the fit disagrees with ArUco's corners: use those
        if choice is None:
            if self._fisheye:
                choice = self._solve(self.camera.undistort_points(pts), _EYE, _NO_DIST, pts)
            else:
                choice = self._solve(pts, self.camera.K, self.camera.dist, pts)
        if choice is None:
            return None
        err, R, rvec, t = choice
        return MarkerPose(
            position_m=t.copy(),
            rotation=R,
            rvec=rvec.copy(),
            marker_id=int(ids[best]),
            reprojection_error_px=err,
            corners_px=pts,
        )

    def _solve(self, image_points, K, dist, pixels):
        """IPPE's two solutions; the one facing the camera with the smallest RMS pixel error.

        Returns ``(rms_px, R, rvec, t)`` against the detected ``pixels``, or None.
        """
        try:
            n, rvecs, tvecs, _ = cv2.solvePnPGeneric(
                self._object,
                image_points.reshape(4, 1, 2),
                K,
                dist,
                flags=cv2.SOLVEPNP_IPPE_SQUARE,
            )
        except cv2.error:
            return None
        found = []
        for rvec, tvec in zip(rvecs[:n], tvecs[:n], strict=True):
            R, _ = cv2.Rodrigues(rvec)
            t = tvec.reshape(3)
            if t[2] <= 0 or float(R[:, 2] @ t) >= 0:
                continue  # behind the camera, or showing its back
            cam_pts = self._object @ R.T + t
            if np.any(cam_pts[:, 2] <= 0):
                continue
            found.append((R, rvec.reshape(3), t, cam_pts))
        if not found:
            return None
        # One projection for both solutions.
        proj = self.camera.project(np.concatenate([f[3] for f in found])).reshape(-1, 4, 2)
        errs = np.sqrt(np.mean(np.sum((proj - pixels) ** 2, axis=2), axis=1))
        j = int(np.argmin(errs))
        R, rvec, t, _ = found[j]
        return float(errs[j]), R, rvec, t

    def _edge_corners(self, grey: np.ndarray, corners: np.ndarray) -> np.ndarray | None:
        """Corners ``(4, 2)`` in normalised coordinates from lines fitted to the marker's edges.

        ArUco's corner refinements sit ~0.1-0.2 px inside a blurred square's corners, which
        biases the range by ~1 % at 3 m. Instead, each side's edge is located at sub-pixel
        precision from grey profiles along its normal (within half a module of the
        border, so only that edge is seen), undistorted through the camera model, fitted
        with a straight line, and adjacent lines are intersected. Returns None (keep
        ArUco's corners) when an edge is too weak.
        """
        # Per-side geometry in plain Python: four sides do not pay for numpy calls.
        pts = corners.tolist()
        mx = sum(p[0] for p in pts) / 4
        my = sum(p[1] for p in pts) / 4
        sides = []
        for i in range(4):
            (x0, y0), (x1, y1) = pts[i], pts[(i + 1) % 4]
            dx, dy = x1 - x0, y1 - y0
            length = math.hypot(dx, dy)
            if length < 8:
                return None
            nx, ny = -dy / length, dx / length
            if nx * (x0 - mx) + ny * (y0 - my) < 0:
                nx, ny = -nx, -ny  # outward: from the black border to the white surround
            sides.append((x0, y0, dx, dy, nx, ny, length))
        shortest = min(sd[6] for sd in sides)
        mean_length = sum(sd[6] for sd in sides) / 4
        half = min(4.0, max(1.0, 0.45 * mean_length / (self._bits + 2)))
        k = 2 * math.ceil(4 * half) + 1
        step = 2 * half / (k - 1)
        offsets = np.arange(k) * step - half
        m = int(min(24, max(4, shortest // 2)))
        geo = np.array(sides).T  # (7, 4)
        t = 0.15 + (0.7 / (m - 1)) * np.arange(m)
        px = (geo[0][:, None] + geo[2][:, None] * t).ravel()  # 4 sides x m samples
        py = (geo[1][:, None] + geo[3][:, None] * t).ravel()
        nxr, nyr = np.repeat(geo[4], m), np.repeat(geo[5], m)
        map_x = (px[:, None] + nxr[:, None] * offsets).astype(np.float32)
        map_y = (py[:, None] + nyr[:, None] * offsets).astype(np.float32)
        prof = cv2.remap(grey, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        prof = prof.astype(np.float32)
        inner = 0.5 * (prof[:, 0] + prof[:, 1])
        outer = 0.5 * (prof[:, -1] + prof[:, -2])
        contrast = outer - inner
        ok = contrast >= 10.0
        # The edge from the profile's area: the integral of the white fraction over
        # [-half, half] is half - s_edge for any blur, and pixel-phase-free (a mid-level
        # crossing of interpolated pixels is biased by up to 0.1 px).
        trapezoid = prof.sum(axis=1) - 0.5 * (prof[:, 0] + prof[:, -1])
        area = step * (trapezoid - (k - 1) * inner) / np.where(ok, contrast, 1.0)
        s_edge = half - area
        ok &= np.abs(s_edge) < half
        edge = np.empty((4 * m, 2))
        edge[:, 0] = px + s_edge * nxr
        edge[:, 1] = py + s_edge * nyr
        norm = self.camera.undistort_points(edge).reshape(4, m, 2)
        w = ok.reshape(4, m).astype(np.float64)
        cnt = w.sum(axis=1)
        if cnt.min() < 3:
            return None
        # Total least squares per side: the line through the centroid along the principal axis.
        cx = (norm[:, :, 0] * w).sum(axis=1) / cnt
        cy = (norm[:, :, 1] * w).sum(axis=1) / cnt
        ex = (norm[:, :, 0] - cx[:, None]) * w
        ey = (norm[:, :, 1] - cy[:, None]) * w
        theta = 0.5 * np.arctan2(2 * (ex * ey).sum(axis=1), (ex * ex - ey * ey).sum(axis=1))
        ux, uy = np.cos(theta), np.sin(theta)
        # Corner i is where side i-1 meets side i.
        qx, qy, vx, vy = cx[_PREV], cy[_PREV], ux[_PREV], uy[_PREV]
        denom = vx * uy - vy * ux
        if float(np.abs(denom).min()) < 1e-9:
            return None
        s_ = ((cx - qx) * uy - (cy - qy) * ux) / denom
        out = np.empty((4, 2))
        out[:, 0] = qx + s_ * vx
        out[:, 1] = qy + s_ * vy
        return out


def _as_grey(image) -> np.ndarray:
    if isinstance(image, np.ndarray) and image.dtype == np.uint8:
        if image.ndim == 2 and min(image.shape) > 0:
            return image
        if image.ndim == 3 and image.shape[2] == 3 and min(image.shape[:2]) > 0:
            return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    shape = getattr(image, "shape", None)
    dtype = getattr(image, "dtype", None)
    raise ValueError(
        f"image must be an HxWx3 BGR or HxW grey uint8 array, got shape {shape} dtype {dtype}"
    )
