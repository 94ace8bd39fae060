"""The landing (Sec. VI): the preparatory descent on the detector, then the assisted landing
on the station's relative pose, filtered (:class:`..relative_filter.RelativeFilter`) and
latency-compensated."""

from __future__ import annotations

import numpy as np

from ...interfaces.ports import AbortReason, AutopilotCommand, CommandKind, VehicleState
from .. import link, motion
from ..context import MissionContext
from ..phases import PerceptionDebug, Phase

__all__ = ["AssistedLanding", "Landed", "PrepDescent"]

#: the control period the relative filter predicts over (the paper's 10 Hz)
CONTROL_DT_S = 0.1
#: without a report for this long (s), the UAV climbs back into the deck camera's view
MARKER_LOST_S = 1.0
#: ... and after this long (s) it goes back to the preparatory descent
MARKER_GIVE_UP_S = 20.0
#: assisted landings given up this many times end the mission in an abort (home, and hold)
LANDING_ATTEMPTS = 3
#: until the station reports the ASV's velocity, the deck's is fitted to the detector's
#: sightings of the helipad over this many seconds (at least VISUAL_MIN_SIGHTINGS over 1 s)
VISUAL_WINDOW_S = 3.0
VISUAL_MIN_SIGHTINGS = 5
#: below ``touchdown_altitude_m`` the descent goes on only this close (m) to the camera's axis
TOUCHDOWN_OFFSET_M = 0.06
#: ... and without a report (the camera too close to see the marker) for the time the final
#: metres take at ``landing_descent_mps`` plus this margin (s), before it climbs
FINAL_LOST_MARGIN_S = 1.0


class PrepDescent:
    """Descend to ``prep_altitude_m`` over the helipad on the detector, asking the station
    for assistance; the station's first reports initialise the relative filter."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: at ``prep_altitude_m`` (+ 0.15 m) the assisted landing starts."""
        mp = ctx.params.mission
        ins, landing = ctx.inspection, ctx.landing
        link.send_assist(ctx, t)
        link.fresh_motion(ctx)  # its velocity is kept; not to be fused later as news
        a = ctx.altitude(state)
        seen = _follow_visually(ctx, t, state, image, a, debug)
        deck_velocity = _reported_or_seen_velocity(ctx)
        if not seen and ins.target_xy is not None:
            # unseen this tick: the helipad moves on with the deck's velocity
            ins.target_xy = ins.target_xy + deck_velocity[:2] * CONTROL_DT_S
        pose = link.fresh_pose(ctx)
        if pose is not None:
            landing.filter.update(np.asarray(pose.relative_enu_m, dtype=np.float64))
        if a <= mp.prep_altitude_m + 0.15:
            ctx.go(
                t,
                Phase.ASSISTED_LANDING,
                f"{mp.prep_altitude_m:g} m above the helipad; following the "
                "station's relative pose",
            )
            landing.lost_since_s = None
        vz = -0.5 * mp.descent_speed_mps if a > mp.prep_altitude_m else 0.0
        return motion.velocity(
            ctx, state, ins.target_xy, vz=vz, vmax=1.0, feed_forward=deck_velocity
        )


class AssistedLanding:
    """Follow the filtered relative pose down, matching the deck's velocity, at
    ``landing_descent_mps`` until the autopilot's land detector reports the UAV on the deck
    (``VehicleState.landed``), then cut the motors. Below ``touchdown_altitude_m`` above the
    deck camera the descent needs the marker within 6 cm of the camera's axis and goes on
    on the filter's prediction when the camera, too close, no longer sees the marker."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: disarm once landed; else predict, fuse a report propagated over its
        latency, then descend, hold (off the axis) or climb (marker lost)."""
        mp = ctx.params.mission
        ins, landing = ctx.inspection, ctx.landing
        if state.landed:
            return _touchdown(ctx, t)
        link.send_assist(ctx, t)
        vel = np.asarray(state.velocity_enu_mps, dtype=np.float64)
        f = landing.filter
        pose, deck = link.fresh_pose(ctx), link.fresh_motion(ctx)
        # the newer velocity of the two; a deck motion alone (the station's velocity between
        # its poses) only once a pose has started the filter, which until then moves with the
        # newest reported velocity (a drift fused without the filter's prediction would
        # average all the reports instead of following them)
        if pose is not None or (deck is not None and f.initialised):
            newer = deck is not None and (pose is None or deck.sent_time_s > pose.sent_time_s)
            f.update_drift((deck if newer else pose).asv_velocity_enu_mps)
        f.predict(CONTROL_DT_S, vel if f.drift_measured else vel - landing.asv_velocity)
        deck_velocity = _deck_velocity(ctx)
        if pose is not None:
            latency = max(0.0, t - pose.sent_time_s)
            meas = (
                np.asarray(pose.relative_enu_m, dtype=np.float64) + (vel - deck_velocity) * latency
            )
            f.update(meas)
            landing.lost_since_s = None
        elif landing.lost_since_s is None:
            landing.lost_since_s = t
        pos = np.asarray(state.position_enu_m, dtype=np.float64)
        rel = f.p
        lost_for = 0.0 if landing.lost_since_s is None else t - landing.lost_since_s
        final = f.initialised and rel[2] <= mp.touchdown_altitude_m
        lost_limit = (
            mp.touchdown_altitude_m / mp.landing_descent_mps + FINAL_LOST_MARGIN_S
            if final
            else MARKER_LOST_S
        )
        if not f.initialised or lost_for > lost_limit:
            # marker lost: climb to bring the UAV back into the deck camera's view (Sec. VI),
            # over where the deck has gone: the filter's prediction, or the last ground point
            # moved on with the deck's velocity
            a = ctx.altitude(state)
            vz = 0.5 if a < mp.prep_altitude_m + 3.0 else 0.0
            if not _follow_visually(ctx, t, state, image, a, debug):
                if f.initialised:
                    ins.target_xy = pos[:2] - rel[:2]
                elif ins.target_xy is not None:
                    ins.target_xy = ins.target_xy + deck_velocity[:2] * CONTROL_DT_S
            target = ins.target_xy if ins.target_xy is not None else pos[:2]
            if lost_for > MARKER_GIVE_UP_S:
                _give_up(ctx, t)
            return motion.velocity(
                ctx, state, target, vz=vz, vmax=0.8, feed_forward=deck_velocity, camera=True
            )
        horiz = float(np.hypot(rel[0], rel[1]))
        ins.target_xy = pos[:2] - rel[:2]
        on_axis = TOUCHDOWN_OFFSET_M if final else 0.1 + 0.05 * rel[2]
        # committed: too close for the camera, the estimate only ages by re-centring
        committed = final and landing.lost_since_s is not None
        vz = -mp.landing_descent_mps if horiz < on_axis or committed else 0.0
        return motion.velocity(
            ctx,
            state,
            ins.target_xy,
            vz=vz,
            gain=1.0,
            vmax=0.8,
            feed_forward=deck_velocity,
            camera=False,
        )


def _follow_visually(
    ctx: MissionContext,
    t: float,
    state: VehicleState,
    image: np.ndarray | None,
    altitude_m: float,
    debug: PerceptionDebug,
) -> bool:
    """The detector on the down frame (above ``prep_altitude_m`` + 0.5 m) keeps the UAV over
    the deck in the preparatory descent and without the station's reports: True when it found
    the helipad and moved ``ctx.inspection.target_xy`` to it."""
    if image is None or altitude_m <= ctx.params.mission.prep_altitude_m + 0.5:
        return False
    debug.detector_ran = True
    det = ctx.perception.detector.detect(image, altitude_m)
    debug.detection = det
    if det is None:
        return False
    _saw_helipad(ctx, t, motion.ground_point(ctx, state, det.center_px, altitude_m))
    return True


def _saw_helipad(ctx: MissionContext, t: float, xy: np.ndarray) -> None:
    """The detector found the helipad at ground point ``xy`` (2,) m at ``t`` s: the landing
    heads there and keeps the sighting for the deck's velocity (:func:`_seen_velocity`)."""
    ctx.inspection.target_xy = xy
    seen = ctx.landing.sightings
    seen.append((t, np.asarray(xy, dtype=np.float64)))
    while seen[0][0] < t - VISUAL_WINDOW_S:
        seen.pop(0)


def _seen_velocity(ctx: MissionContext) -> np.ndarray | None:
    """(3,) m/s: the least-squares velocity of the kept sightings, or None with fewer than
    VISUAL_MIN_SIGHTINGS or spanning under 1 s."""
    seen = ctx.landing.sightings
    if len(seen) < VISUAL_MIN_SIGHTINGS or seen[-1][0] - seen[0][0] < 1.0:
        return None
    t = np.array([s[0] for s in seen])
    xy = np.array([s[1] for s in seen])
    tc = t - t.mean()
    v = tc @ (xy - xy.mean(axis=0)) / float(tc @ tc)
    return np.array([v[0], v[1], 0.0])


def _reported_or_seen_velocity(ctx: MissionContext) -> np.ndarray:
    """(3,) m/s: the ASV's velocity the station last reported (with a pose or a deck motion);
    before any report, the one its sightings give (:func:`_seen_velocity`), else zero."""
    landing = ctx.landing
    if landing.velocity_s is None and (seen := _seen_velocity(ctx)) is not None:
        return seen
    return landing.asv_velocity


def _give_up(ctx: MissionContext, t: float) -> None:
    """The marker lost for MARKER_GIVE_UP_S: back to the preparatory descent, or, after
    LANDING_ATTEMPTS such attempts, an abort with :attr:`AbortReason.LANDING`."""
    landing, log = ctx.landing, ctx.log
    landing.attempts_failed += 1
    if landing.attempts_failed >= LANDING_ATTEMPTS:
        log.abort_cause = AbortReason.LANDING
        log.abort_reason = (
            f"landing: the deck camera lost the marker for {MARKER_GIVE_UP_S:g} s on "
            f"{landing.attempts_failed} attempts"
        )
        ctx.go(t, Phase.ABORT, log.abort_reason)
        return
    ctx.go(t, Phase.PREP_DESCENT, "marker lost for 20 s; re-acquiring the helipad visually")


def _deck_velocity(ctx: MissionContext) -> np.ndarray:
    """(3,) m/s: the filter's deck velocity once the station has reported one, else the
    last reported ASV velocity."""
    landing = ctx.landing
    return (
        landing.filter.drift if landing.filter.drift_measured else _reported_or_seen_velocity(ctx)
    )


def _touchdown(ctx: MissionContext, t: float) -> AutopilotCommand:
    """The land detector says landed: LANDED with the filter's last estimate, motors cut."""
    rel = ctx.landing.filter.p
    horiz = float(np.hypot(rel[0], rel[1]))
    ctx.go(
        t,
        Phase.LANDED,
        f"the autopilot's land detector: on the deck, {horiz:.3f} m off the marker's last "
        "estimate: motors cut",
        height_m=round(float(rel[2]), 3),
        offset_m=round(horiz, 3),
    )
    return AutopilotCommand(CommandKind.DISARM, camera_on=False)


class Landed:
    """On the deck, motors cut."""

    def step(
        self,
        ctx: MissionContext,
        t: float,
        state: VehicleState,
        image: np.ndarray | None,
        debug: PerceptionDebug,
    ) -> AutopilotCommand:
        """One tick: disarm, camera off."""
        return AutopilotCommand(CommandKind.DISARM, camera_on=False)
