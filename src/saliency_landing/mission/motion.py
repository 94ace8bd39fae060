"""Setpoints for the autopilot and the camera's ground geometry, shared by the phases."""

from __future__ import annotations

import numpy as np

from ..interfaces.ports import AutopilotCommand, CommandKind, VehicleState
from ..perception.helipad import HelipadDetection
from .context import MissionContext


def goto(
    ctx: MissionContext,
    xy,
    altitude_m: float,
    speed_mps: float | None = None,
    camera: bool = False,
) -> AutopilotCommand:
    """A position setpoint at ``xy`` (2,) m, ``altitude_m`` above the deck plane, at the
    commanded yaw; ``speed_mps`` None: the plan's cruise speed."""
    target = np.array([xy[0], xy[1], ctx.z_for(altitude_m)], dtype=np.float64)
    return AutopilotCommand(
        CommandKind.POSITION,
        position_enu_m=target,
        yaw_rad=ctx.yaw_rad,
        max_speed_mps=speed_mps or ctx.plan.cruise_speed_mps,
        camera_on=camera,
    )


def velocity(
    ctx: MissionContext,
    state: VehicleState,
    target_xy,
    vz: float,
    *,
    gain: float = 0.6,
    vmax: float = 2.0,
    feed_forward=None,
    camera: bool = True,
) -> AutopilotCommand:
    """Velocity setpoint (m/s): P (``gain``, 1/s) on the horizontal error to ``target_xy``
    clipped to ``vmax``, plus the horizontal ``feed_forward`` (3,), and a vertical speed ``vz``."""
    err = np.asarray(target_xy, dtype=np.float64) - np.asarray(
        state.position_enu_m[:2], dtype=np.float64
    )
    v = gain * err
    n = float(np.hypot(*v))
    if n > vmax:
        v *= vmax / n
    if feed_forward is not None:
        v = v + np.asarray(feed_forward, dtype=np.float64)[:2]
    return AutopilotCommand(
        CommandKind.VELOCITY,
        velocity_enu_mps=np.array([v[0], v[1], vz]),
        yaw_rad=ctx.yaw_rad,
        camera_on=camera,
    )


def ground_point(ctx: MissionContext, state: VehicleState, pixel, height_m: float) -> np.ndarray:
    """(2,) ENU point of the surface seen at ``pixel`` (x, y) from ``height_m`` (>= 0.5) above."""
    return ctx.camera.pixel_to_ground(
        np.asarray(pixel, dtype=np.float64)[None, :],
        altitude_m=max(0.5, height_m),
        position_enu=np.asarray(state.position_enu_m[:2], dtype=np.float64),
        yaw_rad=float(state.yaw_rad),
    )[0]


def well_in_view(ctx: MissionContext, state: VehicleState, enu_m):
    """Whether surface points ``enu_m`` (2,) or (N, 2) project at least a tenth of the
    image height inside the frame (a hull there is wholly in view): a bool, or N bools."""
    camera = ctx.camera
    pts = np.asarray(enu_m, dtype=np.float64)
    uv = camera.ground_to_pixel(
        pts.reshape(-1, 2),
        altitude_m=max(0.5, float(state.position_enu_m[2])),
        position_enu=state.position_enu_m[:2],
        yaw_rad=float(state.yaw_rad),
    )
    margin = 0.1 * camera.height
    inside = (
        (uv[:, 0] >= margin)
        & (uv[:, 0] < camera.width - margin)
        & (uv[:, 1] >= margin)
        & (uv[:, 1] < camera.height - margin)
    )
    return inside if pts.ndim == 2 else bool(inside[0])


def pad_box(det: HelipadDetection) -> tuple[int, int, int, int]:
    """The helipad square's box (x, y, w, h) px around a detected ring (``det.ring_outer``: the
    detector's template's ring radius / side)."""
    if det.ring_outer is None:
        raise ValueError(f"det.ring_outer = None: a detector's detection is needed, got {det!r}")
    half = det.radius_px / (2 * det.ring_outer)
    cx, cy = det.center_px
    side = max(2, round(2 * half))
    return (round(cx - half), round(cy - half), side, side)
