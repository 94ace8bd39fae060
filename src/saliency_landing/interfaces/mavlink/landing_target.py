"""``LANDING_TARGET`` in the form each autopilot reads, from the deck camera's relative pose.

The station measures ``relative_enu_m`` (3,), the UAV's marker minus the deck camera in
grid ENU metres (:class:`~saliency_landing.interfaces.ports.RelativePoseReport`). The
target is the deck camera, so the UAV-to-target vector is ``-relative_enu_m``.

* ArduPilot (``AC_PrecLand`` MAVLink backend) takes ``MAV_FRAME_BODY_FRD`` with
  ``position_valid = 1`` and ``distance > 0``, and reads the unit vector ``(x, y, z) /
  distance``: the UAV-to-target vector rotated into the UAV's body frame by its
  ``ATTITUDE`` (``v_frd = R(roll, pitch, yaw)^T v_ned``). Other frames are ignored.
* PX4 (``mavlink_receiver`` -> ``landing_target_pose``) takes ``MAV_FRAME_LOCAL_NED`` with
  ``position_valid = 1`` and reads ``x, y, z`` as the target's absolute position in the
  UAV's local NED frame: the UAV's ``LOCAL_POSITION_NED`` plus the UAV-to-target vector.
  Other frames are refused.

Both read ``time_usec`` in the sender's clock and map it through their TIMESYNC with the
sender, so the station stamps each target with its own clock at the frame's capture.
``angle_x = atan2(y, z)`` and ``angle_y = atan2(-x, z)`` (body FRD, ArduPilot's reading)
are filled in for receivers that only read angles. Positions are metres, angles radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .autopilots import Flavour
from .frames import body_frd_to_ned_matrix, enu_to_ned_vector, ned_to_enu_vector

MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_FRD = 12
LANDING_TARGET_TYPE_VISION_FIDUCIAL = 2
IDENTITY_Q = (1.0, 0.0, 0.0, 0.0)  #: the target's orientation is not reported


@dataclass(frozen=True, eq=False)
class LandingTarget:
    """One ``LANDING_TARGET``'s geometry: its frame, ``xyz_m`` (3,), distance and angles."""

    frame: int  #: MAV_FRAME_BODY_FRD (ArduPilot) or MAV_FRAME_LOCAL_NED (PX4)
    xyz_m: np.ndarray  #: (3,) metres in ``frame``
    distance_m: float  #: UAV-to-target distance, > 0
    angle_x_rad: float
    angle_y_rad: float

    def encode_args(self, time_usec: int, target_num: int) -> tuple:
        """``landing_target_encode`` arguments (position valid, a fiducial marker target)."""
        x, y, z = (float(v) for v in self.xyz_m)
        return (
            int(time_usec),
            int(target_num),
            self.frame,
            self.angle_x_rad,
            self.angle_y_rad,
            self.distance_m,
            0.0,
            0.0,
            x,
            y,
            z,
            IDENTITY_Q,
            LANDING_TARGET_TYPE_VISION_FIDUCIAL,
            1,
        )


def _check3(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {value!r}: must be 3 finite numbers")
    return arr


def uav_to_target_ned(relative_enu_m, *, convergence_rad: float = 0.0) -> np.ndarray:
    """The UAV-to-deck-camera vector (3,) in true-north NED metres from ``relative_enu_m``."""
    rel = _check3("relative_enu_m", relative_enu_m)
    return enu_to_ned_vector(-rel, convergence_rad=convergence_rad)


def _angles(frd: np.ndarray) -> tuple[float, float]:
    x, y, z = (float(v) for v in frd)
    return math.atan2(y, z), math.atan2(-x, z)


def ardupilot_target(
    relative_enu_m, attitude_rpy_rad, *, convergence_rad: float = 0.0
) -> LandingTarget:
    """The ``MAV_FRAME_BODY_FRD`` target: the UAV-to-target vector in the UAV's body axes.

    ``attitude_rpy_rad`` is the UAV's ``ATTITUDE`` (roll, pitch, yaw; NED/FRD, radians).
    """
    roll, pitch, yaw = (float(v) for v in _check3("attitude_rpy_rad", attitude_rpy_rad))
    ned = uav_to_target_ned(relative_enu_m, convergence_rad=convergence_rad)
    frd = body_frd_to_ned_matrix(roll, pitch, yaw).T @ ned
    distance = float(np.linalg.norm(frd))
    if not distance > 0:
        raise ValueError("relative_enu_m = [0, 0, 0]: the target needs a distance > 0")
    return LandingTarget(MAV_FRAME_BODY_FRD, frd, distance, *_angles(frd))


def px4_target(
    relative_enu_m, uav_position_ned_m, attitude_rpy_rad=(0.0, 0.0, 0.0), *, convergence_rad=0.0
) -> LandingTarget:
    """The ``MAV_FRAME_LOCAL_NED`` target: the deck camera's position in the UAV's local frame.

    ``uav_position_ned_m`` (3,) is the UAV's ``LOCAL_POSITION_NED``; the attitude only
    fills in the angles.
    """
    uav = _check3("uav_position_ned_m", uav_position_ned_m)
    roll, pitch, yaw = (float(v) for v in _check3("attitude_rpy_rad", attitude_rpy_rad))
    ned = uav_to_target_ned(relative_enu_m, convergence_rad=convergence_rad)
    distance = float(np.linalg.norm(ned))
    if not distance > 0:
        raise ValueError("relative_enu_m = [0, 0, 0]: the target needs a distance > 0")
    frd = body_frd_to_ned_matrix(roll, pitch, yaw).T @ ned
    return LandingTarget(MAV_FRAME_LOCAL_NED, uav + ned, distance, *_angles(frd))


def landing_target_for(
    flavour: Flavour,
    relative_enu_m,
    *,
    uav_position_ned_m,
    attitude_rpy_rad,
    convergence_rad: float = 0.0,
) -> LandingTarget:
    """The target in the form the UAV's autopilot (``flavour``) reads."""
    if flavour is Flavour.ARDUPILOT:
        return ardupilot_target(relative_enu_m, attitude_rpy_rad, convergence_rad=convergence_rad)
    return px4_target(
        relative_enu_m, uav_position_ned_m, attitude_rpy_rad, convergence_rad=convergence_rad
    )


def relative_enu_from_target(
    frame: int,
    xyz_m,
    *,
    uav_position_ned_m=None,
    attitude_rpy_rad=None,
    convergence_rad: float = 0.0,
) -> np.ndarray:
    """The inverse of :func:`landing_target_for`: ``relative_enu_m`` (3,) from a target.

    BODY_FRD needs ``attitude_rpy_rad``; LOCAL_NED needs ``uav_position_ned_m``.
    """
    xyz = _check3("xyz_m", xyz_m)
    if frame == MAV_FRAME_BODY_FRD:
        roll, pitch, yaw = (float(v) for v in _check3("attitude_rpy_rad", attitude_rpy_rad))
        ned = body_frd_to_ned_matrix(roll, pitch, yaw) @ xyz
    elif frame == MAV_FRAME_LOCAL_NED:
        ned = xyz - _check3("uav_position_ned_m", uav_position_ned_m)
    else:
        raise ValueError(
            f"frame = {frame!r}: must be {MAV_FRAME_BODY_FRD} or {MAV_FRAME_LOCAL_NED}"
        )
    return -ned_to_enu_vector(ned, convergence_rad=convergence_rad)
