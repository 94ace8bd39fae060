"""Camera models: the UAV's nadir pinhole camera and the ASV's upward wide-angle camera.

Conventions (docs/architecture.md): OpenCV camera frame (x right, y down, z along the
optical axis), pixels ``(x right, y down)`` with the centre of the top-left pixel at (0, 0);
metres and radians, ENU world frame (yaw counter-clockwise from east).

* The downward camera is gimbal-stabilised: its optical axis points straight down and
  the top of the image points along the UAV's heading (yaw, ENU, counter-clockwise
  from east). :func:`nadir_rotation` gives its world-to-camera rotation.
* The upward camera sits at the helipad's centre looking at the zenith, with the top of
  the image towards the ASV's bow. :func:`zenith_rotation` gives its rotation.

The paper states the upward camera as 120 deg x 71 deg at 640x480, which no pinhole can
do; it is modelled here with OpenCV's fisheye (equidistant, Kannala-Brandt) model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np


def _as_points(points, dims: int, name: str) -> np.ndarray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dims:
        raise ValueError(f"{name} must have shape (N, {dims}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _one_point(points) -> tuple[float, float] | None:
    """``(x, y)`` of a float64 array holding one finite 2-D point, (2,) or (1, 2); else None."""
    if isinstance(points, np.ndarray) and points.dtype == np.float64 and points.size == 2:
        if points.shape in ((2,), (1, 2)):
            x, y = points.ravel().tolist()
            if math.isfinite(x) and math.isfinite(y):
                return x, y
    return None


def check_altitude(altitude_m: float) -> float:
    """``altitude_m`` as a float, or ``ValueError`` naming it unless it is a finite number > 0."""
    if not (
        isinstance(altitude_m, int | float | np.floating)
        and math.isfinite(altitude_m)
        and altitude_m > 0
    ):
        raise ValueError(f"altitude_m must be a finite number > 0, got {altitude_m!r}")
    return float(altitude_m)


def nadir_rotation(yaw_rad: float) -> np.ndarray:
    """World (ENU) to camera (3, 3) rotation of a nadir camera, image top along ``yaw_rad``."""
    s, c = math.sin(yaw_rad), math.cos(yaw_rad)
    return np.array([[s, -c, 0.0], [-c, -s, 0.0], [0.0, 0.0, -1.0]])


def zenith_rotation(heading_rad: float) -> np.ndarray:
    """World (ENU) to camera (3, 3) rotation of an upward camera, image top along ``heading_rad``.

    Camera x is the ASV's port side, y points to the stern, z to the zenith.
    """
    s, c = math.sin(heading_rad), math.cos(heading_rad)
    return np.array([[-s, c, 0.0], [-c, -s, 0.0], [0.0, 0.0, 1.0]])


#: Deck frame (x bow, y port, z up) -> upward camera frame (x port, y stern, z zenith): the
#: deck camera's mounting. On a level deck, ``CAM_FROM_DECK @ Rz(heading).T`` is
#: :func:`zenith_rotation` of the heading.
CAM_FROM_DECK = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
CAM_FROM_DECK.setflags(write=False)


@dataclass(frozen=True, eq=False)
class PinholeCamera:
    """A pinhole camera with OpenCV's radial-tangential distortion ``dist`` (zeros by default).

    ``K`` (3, 3) intrinsics in pixels; ``width`` x ``height`` pixels.
    """

    K: np.ndarray
    width: int
    height: int
    dist: np.ndarray = field(default_factory=lambda: np.zeros(5))

    def __post_init__(self):
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ValueError(
                "K must be a finite 3x3 intrinsic matrix with positive focal lengths, "
                f"got {K.tolist()}"
            )
        if int(self.width) < 1 or int(self.height) < 1:
            raise ValueError(f"width x height must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "dist", np.asarray(self.dist, dtype=np.float64).ravel())

    @classmethod
    def from_fov(cls, width: int, height: int, diagonal_fov_deg: float) -> PinholeCamera:
        """Square pixels, principal point at the image centre, the given diagonal field of view.

        The paper's downward camera, ``from_fov(640, 480, 69)``, has f ~ 582 px.
        """
        if not (0 < diagonal_fov_deg < 180):
            raise ValueError(f"diagonal_fov_deg must be in (0, 180), got {diagonal_fov_deg!r}")
        half_diag = 0.5 * math.hypot(width, height)
        f = half_diag / math.tan(math.radians(diagonal_fov_deg) / 2)
        K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
        return cls(K=K, width=int(width), height=int(height))

    @property
    def focal_px(self) -> float:
        """Mean focal length in pixels."""
        return float(0.5 * (self.K[0, 0] + self.K[1, 1]))

    @property
    def center_px(self) -> tuple[float, float]:
        """Principal point ``(cx, cy)`` in pixels."""
        return float(self.K[0, 2]), float(self.K[1, 2])

    def footprint_m(self, altitude_m: float) -> tuple[float, float]:
        """Ground footprint ``(width_m, height_m)`` of a nadir view from ``altitude_m`` metres."""
        a = check_altitude(altitude_m)
        return float(self.width * a / self.K[0, 0]), float(self.height * a / self.K[1, 1])

    def size_px(self, size_m: float, altitude_m: float) -> float:
        """Apparent size (px) of a ground length ``size_m`` seen from ``altitude_m``: f size / a."""
        return self.focal_px * size_m / check_altitude(altitude_m)

    def project(self, points_cam) -> np.ndarray:
        """Pixels ``(N, 2)`` of camera-frame points ``(N, 3)`` (z > 0), through the distortion."""
        pts = _as_points(points_cam, 3, "points_cam")
        out, _ = cv2.projectPoints(
            pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.K, self.dist
        )
        return out.reshape(-1, 2)

    def undistort_points(self, pixels) -> np.ndarray:
        """Normalised image coordinates ``(N, 2)`` (x/z, y/z) of distorted pixels ``(N, 2)``."""
        px = _as_points(pixels, 2, "pixels")
        return cv2.undistortPoints(px.reshape(-1, 1, 2), self.K, self.dist).reshape(-1, 2)

    def ground_to_pixel(
        self, points_enu, *, altitude_m: float, position_enu=(0.0, 0.0), yaw_rad: float = 0.0
    ):
        """Pixels ``(N, 2)`` of ground points ``(N, 2)`` ENU metres, seen by the nadir camera.

        The camera is at ``position_enu`` (x, y), ``altitude_m`` above the ground plane,
        its image top along ``yaw_rad``. Distortion is ignored (nadir use is undistorted).
        """
        a = check_altitude(altitude_m)
        pts = _as_points(points_enu, 2, "points_enu")
        d = pts - np.asarray(position_enu, dtype=np.float64)[None, :2]
        s, c = math.sin(yaw_rad), math.cos(yaw_rad)
        x_cam = d[:, 0] * s - d[:, 1] * c
        y_cam = -d[:, 0] * c - d[:, 1] * s
        u = self.K[0, 2] + self.K[0, 0] * x_cam / a
        v = self.K[1, 2] + self.K[1, 1] * y_cam / a
        return np.stack([u, v], axis=1)

    def pixel_to_ground(
        self, pixels, *, altitude_m: float, position_enu=(0.0, 0.0), yaw_rad: float = 0.0
    ):
        """ENU ground points ``(N, 2)`` m under ``pixels`` ``(N, 2)``: ground_to_pixel inverted."""
        a = check_altitude(altitude_m)
        one = _one_point(pixels)
        if one is not None:
            # one pixel: the same arithmetic on floats (bit for bit), without the arrays
            x_cam = (one[0] - float(self.K[0, 2])) * a / float(self.K[0, 0])
            y_cam = (one[1] - float(self.K[1, 2])) * a / float(self.K[1, 1])
            s, c = math.sin(yaw_rad), math.cos(yaw_rad)
            p = np.asarray(position_enu, dtype=np.float64)
            return np.array([[p[0] + (x_cam * s - y_cam * c), p[1] + (-x_cam * c - y_cam * s)]])
        px = _as_points(pixels, 2, "pixels")
        x_cam = (px[:, 0] - self.K[0, 2]) * a / self.K[0, 0]
        y_cam = (px[:, 1] - self.K[1, 2]) * a / self.K[1, 1]
        s, c = math.sin(yaw_rad), math.cos(yaw_rad)
        dx = x_cam * s - y_cam * c
        dy = -x_cam * c - y_cam * s
        p = np.asarray(position_enu, dtype=np.float64)
        return np.stack([p[0] + dx, p[1] + dy], axis=1)


@dataclass(frozen=True, eq=False)
class FisheyeCamera:
    """A wide-angle camera with OpenCV's fisheye (equidistant, Kannala-Brandt) model.

    A ray at theta rad from the axis lands at ``f theta_d`` px from the principal point,
    ``theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)``. ``K`` (3, 3)
    intrinsics in pixels, ``D`` (4,) the coefficients k1..k4.
    """

    K: np.ndarray
    D: np.ndarray
    width: int
    height: int

    def __post_init__(self):
        K = np.asarray(self.K, dtype=np.float64)
        D = np.asarray(self.D, dtype=np.float64).ravel()
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ValueError(
                "K must be a finite 3x3 intrinsic matrix with positive focal lengths, "
                f"got {K.tolist()}"
            )
        if D.shape != (4,) or not np.all(np.isfinite(D)):
            raise ValueError(f"D must hold 4 finite fisheye coefficients, got {D.tolist()}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", D)

    @property
    def dist(self) -> np.ndarray:
        """The distortion coefficients ``D`` (4,), named as for :class:`PinholeCamera`."""
        return self.D

    @classmethod
    def from_fov(
        cls,
        width: int = 640,
        height: int = 480,
        horizontal_fov_deg: float = 120.0,
        D=(-0.02, 0.003, 0.0, 0.0),
    ) -> FisheyeCamera:
        """Square pixels, centred principal point, f so the image spans ``horizontal_fov_deg``.

        With 640x480 and 120 deg the vertical field of view would be the paper's 71 deg only
        for a strongly non-equidistant lens: the horizontal figure is kept and the vertical
        one is :attr:`vertical_fov_deg`.
        """
        if not (0 < horizontal_fov_deg < 180):
            raise ValueError(f"horizontal_fov_deg must be in (0, 180), got {horizontal_fov_deg!r}")
        D = np.asarray(D, dtype=np.float64)
        theta = math.radians(horizontal_fov_deg) / 2
        theta_d = theta * (
            1 + D[0] * theta**2 + D[1] * theta**4 + D[2] * theta**6 + D[3] * theta**8
        )
        f = (width / 2) / theta_d
        K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
        return cls(K=K, D=D, width=int(width), height=int(height))

    @property
    def focal_px(self) -> float:
        """Mean focal length in pixels."""
        return float(0.5 * (self.K[0, 0] + self.K[1, 1]))

    @property
    def vertical_fov_deg(self) -> float:
        """Vertical field of view, by inverting the distortion at the top edge."""
        n = self.undistort_points([[self.K[0, 2], 0.0]])[0]
        return float(2 * math.degrees(math.atan(abs(n[1]))))

    def project(self, points_cam) -> np.ndarray:
        """Pixels ``(N, 2)`` of camera-frame points ``(N, 3)`` (z > 0)."""
        pts = _as_points(points_cam, 3, "points_cam")
        out, _ = cv2.fisheye.projectPoints(
            pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.K, self.D
        )
        return out.reshape(-1, 2)

    def undistort_points(self, pixels) -> np.ndarray:
        """Normalised image coordinates ``(N, 2)`` (x/z, y/z) of distorted pixels ``(N, 2)``."""
        px = _as_points(pixels, 2, "pixels")
        return cv2.fisheye.undistortPoints(px.reshape(-1, 1, 2), self.K, self.D).reshape(-1, 2)


def downward_camera() -> PinholeCamera:
    """The paper's downward camera: 640x480, 69 deg diagonal field of view (f ~ 582 px)."""
    return PinholeCamera.from_fov(640, 480, 69.0)


def upward_camera() -> FisheyeCamera:
    """The paper's upward deck camera: 640x480, 120 deg horizontal, fisheye model."""
    return FisheyeCamera.from_fov(640, 480, 120.0)
