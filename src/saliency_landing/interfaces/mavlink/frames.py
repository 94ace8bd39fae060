"""Paired frame converters: the project's ENU and FLU <-> the autopilot's NED and FRD.

The project's ENU axes are the UTM grid axes of home's zone (:mod:`saliency_landing.geo`);
an autopilot's local NED frame points at true north. The two differ by the meridian
convergence ``c`` (radians, :attr:`geo.LocalFrame.convergence_rad`): a horizontal vector
in true ENU turns counter-clockwise by ``c`` into grid ENU, and ``yaw_enu = yaw_true + c``.
With ``c = 0`` the converters are the plain axis swaps (x_n = y_e, y_e = x_n, z_d = -z_u).

Positions are metres, velocities metres per second, angles radians; every function takes
an array of shape ``(3,)`` or ``(N, 3)`` and returns float64 of the same shape. NED and FRD
exist only inside this adapter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _vectors(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape[-1:] != (3,) or arr.ndim > 2:
        raise ValueError(f"{name} must have shape (3,) or (N, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _turn(xy_east: np.ndarray, xy_north: np.ndarray, angle_rad: float):
    """Rotate the horizontal components counter-clockwise (seen from above) by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return c * xy_east - s * xy_north, s * xy_east + c * xy_north


def enu_to_ned_vector(vector_enu, *, convergence_rad: float = 0.0) -> np.ndarray:
    """A grid-ENU vector (3,) or (N, 3) as a true-north NED vector (no origin shift)."""
    v = _vectors("vector_enu", vector_enu)
    east, north = _turn(v[..., 0], v[..., 1], -convergence_rad)
    return np.stack([north, east, -v[..., 2]], axis=-1)


def ned_to_enu_vector(vector_ned, *, convergence_rad: float = 0.0) -> np.ndarray:
    """A true-north NED vector (3,) or (N, 3) as a grid-ENU vector (no origin shift)."""
    v = _vectors("vector_ned", vector_ned)
    east, north = _turn(v[..., 1], v[..., 0], convergence_rad)
    return np.stack([east, north, -v[..., 2]], axis=-1)


def flu_to_frd(vector_flu) -> np.ndarray:
    """A body vector (3,) or (N, 3) from forward-left-up to forward-right-down axes."""
    v = _vectors("vector_flu", vector_flu)
    return v * np.array([1.0, -1.0, -1.0])


def frd_to_flu(vector_frd) -> np.ndarray:
    """A body vector (3,) or (N, 3) from forward-right-down to forward-left-up axes."""
    v = _vectors("vector_frd", vector_frd)
    return v * np.array([1.0, -1.0, -1.0])


def wrap_pi(angle_rad: float) -> float:
    """An angle wrapped into [-pi, pi)."""
    return (float(angle_rad) + math.pi) % (2.0 * math.pi) - math.pi


def yaw_enu_to_heading_ned(yaw_enu_rad: float, *, convergence_rad: float = 0.0) -> float:
    """Grid-ENU yaw (counter-clockwise from grid east) -> NED heading (clockwise from true north).

    Returns radians in [-pi, pi), the range of ``ATTITUDE.yaw``.
    """
    return wrap_pi(math.pi / 2.0 - (float(yaw_enu_rad) - convergence_rad))


def heading_ned_to_yaw_enu(heading_ned_rad: float, *, convergence_rad: float = 0.0) -> float:
    """NED heading (clockwise from true north) -> grid-ENU yaw in [-pi, pi)."""
    return wrap_pi(math.pi / 2.0 - float(heading_ned_rad) + convergence_rad)


def euler_to_quaternion(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)`` of the intrinsic Z-Y-X (yaw, pitch, roll) rotation.

    With NED/FRD angles it is the body-to-NED quaternion MAVLink uses (``HOME_POSITION.q``,
    ``LANDING_TARGET.q``); the scalar part is kept >= 0.
    """
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    q = np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )
    return q if q[0] >= 0 else -q


def quaternion_to_euler(q) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` radians of a quaternion ``(w, x, y, z)`` (normalised here)."""
    w, x, y, z = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def body_frd_to_ned_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """The (3, 3) rotation taking FRD body vectors to NED (Z-Y-X Euler angles, radians)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(
        [
            [cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy],
            [cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy],
            [-sp, sr * cp, cr * cp],
        ]
    )


@dataclass(frozen=True, eq=False)
class LocalNedFrame:
    """The autopilot's local NED frame seen from the project's ENU frame.

    ``origin_ned_m`` (3,) is where the ENU origin (the helipad at takeoff) lies in the
    autopilot's local NED frame, metres; ``convergence_rad`` the grid-to-true-north angle.
    """

    origin_ned_m: np.ndarray
    convergence_rad: float = 0.0

    def __post_init__(self):
        origin = _vectors("origin_ned_m", self.origin_ned_m)
        if origin.shape != (3,):
            raise ValueError(f"origin_ned_m must have shape (3,), got {origin.shape}")
        if not math.isfinite(self.convergence_rad):
            raise ValueError(f"convergence_rad must be finite, got {self.convergence_rad!r}")
        object.__setattr__(self, "origin_ned_m", origin)

    def enu_to_ned_position(self, position_enu_m) -> np.ndarray:
        """ENU position(s) (3,) or (N, 3) -> local NED position(s), metres."""
        c = self.convergence_rad
        return enu_to_ned_vector(position_enu_m, convergence_rad=c) + self.origin_ned_m

    def ned_to_enu_position(self, position_ned_m) -> np.ndarray:
        """Local NED position(s) (3,) or (N, 3) -> ENU position(s), metres."""
        rel = _vectors("position_ned_m", position_ned_m) - self.origin_ned_m
        return ned_to_enu_vector(rel, convergence_rad=self.convergence_rad)

    def enu_to_ned_velocity(self, velocity_enu_mps) -> np.ndarray:
        """ENU velocity (3,) or (N, 3) -> NED velocity, metres per second."""
        return enu_to_ned_vector(velocity_enu_mps, convergence_rad=self.convergence_rad)

    def ned_to_enu_velocity(self, velocity_ned_mps) -> np.ndarray:
        """NED velocity (3,) or (N, 3) -> ENU velocity, metres per second."""
        return ned_to_enu_vector(velocity_ned_mps, convergence_rad=self.convergence_rad)

    def yaw_enu_to_ned(self, yaw_enu_rad: float) -> float:
        """ENU yaw -> NED heading, radians."""
        return yaw_enu_to_heading_ned(yaw_enu_rad, convergence_rad=self.convergence_rad)

    def yaw_ned_to_enu(self, heading_ned_rad: float) -> float:
        """NED heading -> ENU yaw, radians."""
        return heading_ned_to_yaw_enu(heading_ned_rad, convergence_rad=self.convergence_rad)
