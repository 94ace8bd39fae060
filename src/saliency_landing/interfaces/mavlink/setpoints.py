"""The ports' AutopilotCommand as ``SET_POSITION_TARGET_LOCAL_NED`` fields (local NED frame).

``type_mask`` bits say which fields the autopilot ignores (MAVLink ``POSITION_TARGET_TYPEMASK``):
x, y, z = 1, 2, 4; vx, vy, vz = 8, 16, 32; ax, ay, az = 64, 128, 256; yaw = 1024;
yaw rate = 2048. Ignored fields are sent as 0. :func:`target_from_command` (ENU in, NED
out) and :func:`command_from_target` (NED in, ENU out, the autopilot's reading) are a pair.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..ports import AutopilotCommand, CommandKind
from .frames import LocalNedFrame

MAV_FRAME_LOCAL_NED = 1
IGNORE_POSITION = 1 | 2 | 4
IGNORE_VELOCITY = 8 | 16 | 32
IGNORE_ACCELERATION = 64 | 128 | 256
IGNORE_YAW = 1024
IGNORE_YAW_RATE = 2048


@dataclass(frozen=True, eq=False)
class LocalNedTarget:
    """One ``SET_POSITION_TARGET_LOCAL_NED`` target: NED metres, m/s, heading in radians."""

    type_mask: int
    position_ned_m: np.ndarray  #: (3,)
    velocity_ned_mps: np.ndarray  #: (3,)
    yaw_ned_rad: float = 0.0

    def encode_args(self) -> tuple:
        """``(coordinate_frame, type_mask, x, y, z, vx, vy, vz, afx, afy, afz, yaw, yaw_rate)``."""
        p, v = self.position_ned_m, self.velocity_ned_mps
        return (
            MAV_FRAME_LOCAL_NED,
            self.type_mask,
            *(float(a) for a in p),
            *(float(a) for a in v),
            0.0,
            0.0,
            0.0,
            float(self.yaw_ned_rad),
            0.0,
        )


def target_from_command(
    command: AutopilotCommand, frame: LocalNedFrame, *, hold_position_enu_m=None
) -> LocalNedTarget:
    """The local-NED target of a POSITION, VELOCITY or HOLD command (ENU in, NED out).

    HOLD holds ``hold_position_enu_m`` (3,) at zero velocity. DISARM has no target
    (ValueError): it is a command, not a setpoint.
    """
    mask = IGNORE_ACCELERATION | IGNORE_YAW_RATE
    zero = np.zeros(3)
    position, velocity = zero, zero
    if command.kind is CommandKind.POSITION:
        if command.position_enu_m is None:
            raise ValueError("position_enu_m = None: a POSITION command needs a position")
        position = frame.enu_to_ned_position(command.position_enu_m)
        if command.velocity_enu_mps is None:
            mask |= IGNORE_VELOCITY
        else:
            velocity = frame.enu_to_ned_velocity(command.velocity_enu_mps)
    elif command.kind is CommandKind.VELOCITY:
        if command.velocity_enu_mps is None:
            raise ValueError("velocity_enu_mps = None: a VELOCITY command needs a velocity")
        velocity = frame.enu_to_ned_velocity(command.velocity_enu_mps)
        mask |= IGNORE_POSITION
    elif command.kind is CommandKind.HOLD:
        if hold_position_enu_m is None:
            raise ValueError("hold_position_enu_m = None: HOLD needs the position to hold")
        position = frame.enu_to_ned_position(hold_position_enu_m)
    else:
        raise ValueError(f"kind = {command.kind!r}: not a setpoint (POSITION, VELOCITY, HOLD)")
    yaw = 0.0
    if command.yaw_rad is None or not math.isfinite(command.yaw_rad):
        mask |= IGNORE_YAW
    else:
        yaw = frame.yaw_enu_to_ned(command.yaw_rad)
    return LocalNedTarget(mask, np.asarray(position, float), np.asarray(velocity, float), yaw)


def command_from_target(
    target: LocalNedTarget, frame: LocalNedFrame, *, max_speed_mps: float | None = None
) -> AutopilotCommand:
    """The AutopilotCommand a ``SET_POSITION_TARGET_LOCAL_NED`` asks for (NED in, ENU out).

    Position given: POSITION (velocity as feed-forward unless ignored); position ignored:
    VELOCITY. ``max_speed_mps`` is the speed limit the autopilot holds (``DO_CHANGE_SPEED``).
    ValueError when both position and velocity are ignored.
    """
    mask = int(target.type_mask)
    yaw = None if mask & IGNORE_YAW else frame.yaw_ned_to_enu(float(target.yaw_ned_rad))
    velocity = None
    if not mask & IGNORE_VELOCITY:
        velocity = frame.ned_to_enu_velocity(target.velocity_ned_mps)
    if not mask & IGNORE_POSITION:
        position = frame.ned_to_enu_position(target.position_ned_m)
        return AutopilotCommand(
            CommandKind.POSITION,
            position_enu_m=position,
            velocity_enu_mps=velocity,
            yaw_rad=yaw,
            max_speed_mps=max_speed_mps,
        )
    if velocity is None:
        raise ValueError(f"type_mask = {mask}: ignores both the position and the velocity")
    return AutopilotCommand(
        CommandKind.VELOCITY, velocity_enu_mps=velocity, yaw_rad=yaw, max_speed_mps=max_speed_mps
    )


def target_from_message(message) -> LocalNedTarget:
    """The :class:`LocalNedTarget` of a received ``SET_POSITION_TARGET_LOCAL_NED``."""
    if int(message.coordinate_frame) != MAV_FRAME_LOCAL_NED:
        raise ValueError(
            f"coordinate_frame = {message.coordinate_frame}: only MAV_FRAME_LOCAL_NED "
            f"({MAV_FRAME_LOCAL_NED}) is read"
        )
    return LocalNedTarget(
        int(message.type_mask),
        np.array([message.x, message.y, message.z], dtype=np.float64),
        np.array([message.vx, message.vy, message.vz], dtype=np.float64),
        float(message.yaw),
    )
