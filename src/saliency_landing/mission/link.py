"""The UAV's side of the link: the station's reports in, assistance requests out."""

from __future__ import annotations

import numpy as np

from ..interfaces.ports import AssistRequest, PositionReport, RelativePoseReport
from .context import MissionContext


def handle_messages(ctx: MissionContext, time_s: float, messages) -> None:
    """Take the link's messages: a position report moves the last known position (and tells
    the search); the newest relative pose waits for the landing (:func:`fresh_pose`)."""
    for msg in messages:
        if isinstance(msg, PositionReport):
            x, y = ctx.local_frame.latlon_to_enu(msg.lat_deg, msg.lon_deg)
            ctx.last_known_enu = np.array([float(x), float(y)])
            ctx.last_report_s = msg.sent_time_s
            ctx.search.report(
                ctx.last_known_enu,
                velocity_enu_mps=msg.velocity_enu_mps,
                age_s=max(0.0, time_s - msg.sent_time_s),
            )
        elif isinstance(msg, RelativePoseReport):
            landing = ctx.landing
            if landing.last_pose_s is None or msg.sent_time_s > landing.last_pose_s:
                landing.pending_pose = msg
                landing.last_pose_s = msg.sent_time_s
                landing.asv_velocity = np.asarray(msg.asv_velocity_enu_mps, dtype=np.float64)


def send_assist(ctx: MissionContext, t: float, force: bool = False) -> None:
    """Ask the station to track the marker, at most once a second unless ``force``."""
    if force or t - ctx.landing.last_assist_s >= 1.0:
        ctx.outbox.messages.append(AssistRequest(sent_time_s=t, active=True))
        ctx.landing.last_assist_s = t


def fresh_pose(ctx: MissionContext) -> RelativePoseReport | None:
    """The relative pose received since the last call, or None."""
    msg, ctx.landing.pending_pose = ctx.landing.pending_pose, None
    return msg
