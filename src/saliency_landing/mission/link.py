"""The UAV's side of the link: the station's reports in, assistance requests out."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..interfaces.ports import (
    AssistRequest,
    AsvPlan,
    CurrentForecast,
    DeckMotionReport,
    PositionReport,
    RelativePoseReport,
    VehicleState,
)
from ..search.drift import Forecast, Route
from ..search.prior import DriftAware
from .context import LandingMemory, MissionContext

#: The current's spread (m/s, 1-sigma per axis) assumed for an ASV adrift with no forecast.
UNKNOWN_CURRENT_SIGMA_MPS = 0.2
#: Time constant (s) of the average of the autopilot's wind estimate (gusts last seconds).
WIND_AVERAGE_S = 60.0
#: The averaged wind's 1-sigma error per axis (m/s) given to the drift model's leeway.
OWN_WIND_SIGMA_MPS = 0.5


def track_wind(ctx: MissionContext, state: VehicleState, dt_s: float) -> None:
    """Average the autopilot's wind estimate (``VehicleState.wind_enu_mps``) over
    ``WIND_AVERAGE_S`` into ``ctx.wind_enu_mps``: the UAV's own estimate of the wind that
    drives a drifting hull's leeway."""
    w = state.wind_enu_mps
    if w is None:
        return
    w = np.asarray(w, dtype=np.float64)[:2]
    if w.shape != (2,) or not np.all(np.isfinite(w)):
        return
    if ctx.wind_enu_mps is None:
        ctx.wind_enu_mps = w.copy()
    else:
        ctx.wind_enu_mps += min(1.0, max(0.0, dt_s) / WIND_AVERAGE_S) * (w - ctx.wind_enu_mps)


def handle_messages(ctx: MissionContext, time_s: float, messages) -> None:
    """Take the link's messages: a position report moves the last known position (and tells
    the search); the ASV's plan and the current's forecast, with the UAV's own wind estimate
    (:func:`with_own_wind`), go to the search once each time they change (:func:`share`); the
    newest relative pose and deck motion wait for the landing (:func:`fresh_pose`,
    :func:`fresh_motion`), and the newest of their velocities is the deck's."""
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
                _keep_deck_velocity(landing, msg.sent_time_s, msg.asv_velocity_enu_mps)
        elif isinstance(msg, DeckMotionReport):
            if _keep_deck_velocity(ctx.landing, msg.sent_time_s, msg.asv_velocity_enu_mps):
                ctx.landing.pending_motion = msg
        elif isinstance(msg, AsvPlan):
            forecast = ctx.shared_forecast
            if msg.adrift and forecast is None:
                forecast = Forecast(current_sigma_mps=UNKNOWN_CURRENT_SIGMA_MPS)
            share(ctx, route_of(ctx, msg), with_own_wind(ctx, forecast))
        elif isinstance(msg, CurrentForecast):
            share(ctx, ctx.shared_route, with_own_wind(ctx, forecast_of(msg)))


def _keep_deck_velocity(landing: LandingMemory, sent_time_s: float, velocity) -> bool:
    """Keep the deck's velocity of a report sent at ``sent_time_s`` unless a newer one is
    known; True when kept."""
    if landing.velocity_s is not None and sent_time_s <= landing.velocity_s:
        return False
    landing.velocity_s = sent_time_s
    landing.asv_velocity = np.asarray(velocity, dtype=np.float64)
    return True


def route_of(ctx: MissionContext, plan: AsvPlan) -> Route | None:
    """The search's :class:`Route` of a shared plan, in local ENU; None when the plan has no
    route to follow (adrift, fewer than two distinct waypoints, no speed, bad numbers)."""
    if plan.adrift or len(plan.waypoints_latlon_deg) < 2 or not plan.speed_mps > 0:
        return None
    try:
        points = tuple(
            tuple(float(v) for v in ctx.local_frame.latlon_to_enu(lat, lon))
            for lat, lon in plan.waypoints_latlon_deg
        )
        return Route(points, float(plan.speed_mps), loop=bool(plan.loop))
    except (TypeError, ValueError):
        return None


def forecast_of(msg: CurrentForecast) -> Forecast | None:
    """The search's :class:`Forecast` of the current the ASV was told (its stated error, or
    the default); None when the numbers are not finite."""
    try:
        current = tuple(float(v) for v in msg.current_enu_mps)
        sigma = msg.sigma_mps
        if sigma is None:
            return Forecast(current_mps=current)
        if not (math.isfinite(sigma) and sigma >= 0):
            return None
        return Forecast(current_mps=current, current_sigma_mps=float(sigma))
    except (TypeError, ValueError):
        return None


def with_own_wind(ctx: MissionContext, forecast: Forecast | None) -> Forecast | None:
    """``forecast`` with the UAV's own wind estimate (``ctx.wind_enu_mps``), when it has one."""
    if forecast is None or ctx.wind_enu_mps is None:
        return forecast
    wind = (round(float(ctx.wind_enu_mps[0]), 2), round(float(ctx.wind_enu_mps[1]), 2))
    return dataclasses.replace(forecast, wind_mps=wind, wind_sigma_mps=OWN_WIND_SIGMA_MPS)


def share(ctx: MissionContext, route: Route | None, forecast: Forecast | None) -> bool:
    """Give the search what the UAV now knows of the ASV's motion, if it changed (the station
    repeats its plan; sharing again would restart the drift model and forget its looks).
    True when the search took it."""
    if route == ctx.shared_route and forecast == ctx.shared_forecast:
        return False
    ctx.shared_route, ctx.shared_forecast = route, forecast
    if isinstance(ctx.search, DriftAware):
        return bool(ctx.search.share(route=route, forecast=forecast))
    return False


def send_assist(ctx: MissionContext, t: float, force: bool = False) -> None:
    """Ask the station to track the marker, at most once a second unless ``force``."""
    if force or t - ctx.landing.last_assist_s >= 1.0:
        ctx.outbox.messages.append(AssistRequest(sent_time_s=t, active=True))
        ctx.landing.last_assist_s = t


def fresh_pose(ctx: MissionContext) -> RelativePoseReport | None:
    """The relative pose received since the last call, or None."""
    msg, ctx.landing.pending_pose = ctx.landing.pending_pose, None
    return msg


def fresh_motion(ctx: MissionContext) -> DeckMotionReport | None:
    """The deck motion received since the last call (if no newer pose came), or None."""
    msg, ctx.landing.pending_motion = ctx.landing.pending_motion, None
    last_pose_s = ctx.landing.last_pose_s
    if msg is None or (last_pose_s is not None and msg.sent_time_s < last_pose_s):
        return None
    return msg
