"""The assisted landing (Sec. VI): latency compensation, the marker lost (climb, then back to
the preparatory descent), the descent's axis gates; and the controller's aborts."""

import dataclasses

import numpy as np
import pytest
from mission_helpers import CAMERA, landing, params, plan, state

from saliency_landing.interfaces.ports import (
    AbortReason,
    CommandKind,
    DeckMotionReport,
    RelativePoseReport,
)
from saliency_landing.mission.controller import MissionController
from saliency_landing.mission.phases import Phase


def pose(sent_s: float, rel, asv_v=(0.0, 0.0, 0.0)) -> RelativePoseReport:
    return RelativePoseReport(sent_s, np.array(rel, float), 7, 0.3, np.array(asv_v, float))


def test_a_report_is_propagated_over_its_latency_with_the_relative_velocity():
    ctrl = landing()
    uav_v, asv_v = (0.4, -0.2, -0.3), (0.1, 0.1, 0.0)
    # sent 0.25 s before this tick: the UAV has moved (v_uav - v_asv) 0.25 s relative to it since
    ctrl.step(100.0, state(1.0, 2.0, 1.5, v=uav_v), None, [pose(99.75, (0.5, -0.2, 1.5), asv_v)])
    expected = np.array([0.5, -0.2, 1.5]) + (np.array(uav_v) - np.array(asv_v)) * 0.25
    assert ctrl.context.landing.filter.p == pytest.approx(expected, abs=1e-12)
    # and a report from the future (clock skew) is not extrapolated backwards
    late = landing()
    late.step(100.0, state(1.0, 2.0, 1.5, v=uav_v), None, [pose(100.5, (0.5, -0.2, 1.5))])
    assert late.context.landing.filter.p == pytest.approx([0.5, -0.2, 1.5])


def test_the_marker_lost_for_a_second_climbs_then_for_20_s_goes_back_to_the_descent():
    ctrl = landing()
    ctrl.step(100.0, state(0.0, 0.0, 1.5), None, [pose(100.0, (0.0, 0.0, 1.5))])
    t, commands = 100.0, []
    while ctrl.phase is Phase.ASSISTED_LANDING and t < 130.0:
        t = round(t + 0.1, 1)
        out = ctrl.step(t, state(0.0, 0.0, 1.5), None)
        commands.append((t, out.command, out.transitions))
    # up to a second without a report: the filter's estimate is followed (no climb)
    assert all(c.velocity_enu_mps[2] <= 0.0 for s, c, _ in commands if s <= 101.1)
    # then the UAV climbs at 0.5 m/s (below prep_altitude_m + 3 m), camera on
    climbing = [c for s, c, _ in commands if 101.2 <= s <= 121.0]
    assert climbing and all(c.velocity_enu_mps[2] == 0.5 and c.camera_on for c in climbing)
    # lost for 20 s (from 100.1 s, the first tick without a report): the preparatory descent
    (transition,) = commands[-1][2]
    assert ctrl.phase is Phase.PREP_DESCENT and transition.source is Phase.ASSISTED_LANDING
    assert commands[-1][0] == pytest.approx(120.2)
    assert transition.reason == "marker lost for 20 s; re-acquiring the helipad visually"


def test_the_climb_stops_3_m_above_the_preparatory_height():
    ctrl = landing()
    ctrl.step(100.0, state(0.0, 0.0, 5.5), None, [pose(100.0, (0.0, 0.0, 5.5))])
    for k in range(1, 16):
        out = ctrl.step(100.0 + 0.1 * k, state(0.0, 0.0, 5.5), None)
    assert out.command.velocity_enu_mps[2] == 0.0  # 5.5 m >= prep_altitude_m (2) + 3


@pytest.mark.parametrize(
    ("rel", "vz"),
    [
        ((0.03, 0.0, 0.35), -0.3),  # 3 cm off, 35 cm above the deck camera: the final descent
        ((0.05, 0.05, 0.35), 0.0),  # 7.1 cm off below touchdown_altitude_m: hold, re-centre
        ((0.05, 0.05, 0.45), -0.3),  # above it: 7.1 cm is within 0.1 + 0.05 z of the axis
        ((0.12, 0.05, 0.45), 0.0),  # 13 cm: beyond 0.1 + 0.05 z = 12.25 cm, hold
    ],
)
def test_the_descent_near_the_deck_keeps_to_the_axis_and_never_cuts_the_motors(rel, vz):
    ctrl = landing()
    out = ctrl.step(100.0, state(0.0, 0.0, 0.4), None, [pose(100.0, rel)])
    assert out.command.kind is CommandKind.VELOCITY and ctrl.phase is Phase.ASSISTED_LANDING
    assert out.command.velocity_enu_mps[2] == pytest.approx(vz)


def test_no_touchdown_on_the_filter_alone_without_the_land_detector():
    ctrl = landing()
    ctrl.step(100.0, state(0.0, 0.0, 0.5), None, [pose(100.0, (0.0, 0.0, 0.45))])
    # the filter predicts the UAV down to 0.39 m at 0.6 m/s; no report comes this tick
    out = ctrl.step(100.1, state(0.0, 0.0, 0.4, v=(0.0, 0.0, -0.6)), None)
    assert ctrl.context.landing.filter.p[2] == pytest.approx(0.39)
    assert out.command.kind is CommandKind.VELOCITY and ctrl.phase is Phase.ASSISTED_LANDING


def _searching(**mission) -> MissionController:
    ctrl = MissionController(
        plan(None, budget_s=1800.0), params(**mission), camera=CAMERA, rng=np.random.default_rng(0)
    )
    ctrl.step(0.0, state(0.0, 0.0, 0.0), None)
    ctrl.context.phase = Phase.GLOBAL_SEARCH
    return ctrl


def test_the_battery_abort_keeps_the_way_home_and_the_reserve():
    # 150 m from home at 5 m/s with a 60 s reserve: 90 s of the 1800 s budget, 5 %
    for battery, aborts in ((0.049, True), (0.051, False)):
        ctrl = _searching()
        st = dataclasses.replace(state(150.0, 0.0), battery_fraction=battery)
        out = ctrl.step(100.0, st, None)
        assert (ctrl.phase is Phase.ABORT) is aborts, battery
        if aborts:
            assert ctrl.abort_reason == "battery at 5%"
            assert ctrl.abort_cause is AbortReason.BATTERY
            assert [t.reason for t in out.transitions] == ["battery at 5%"]
            assert out.command.position_enu_m == pytest.approx([0.0, 0.0, 30.0])  # home, a_h


def test_the_time_budget_abort():
    ctrl = _searching()
    # 150 m from home: 90 s needed; at 1711 s 89 s are left
    ctrl.step(1711.0, state(150.0, 0.0), None)
    assert ctrl.phase is Phase.ABORT and ctrl.abort_cause is AbortReason.TIME_BUDGET
    assert ctrl.abort_reason == ("time budget: 89 s left, 90 s needed to get home with the reserve")
    ctrl = _searching()
    ctrl.step(1709.0, state(150.0, 0.0), None)  # 91 s left
    assert ctrl.phase is not Phase.ABORT and ctrl.abort_reason is None


def test_the_search_is_exhausted_after_max_sites_vantage_points_in_the_global_search():
    far = state(600.0, 600.0, 30.0)  # off the grid: no vantage point is reached at once
    ctrl = _searching(max_sites=3)
    ctrl.context.log.sites_visited = 2
    ctrl.step(100.0, far, None)
    assert ctrl.phase is Phase.GLOBAL_SEARCH  # one more to go
    ctrl.context.log.sites_visited = 3
    ctrl.context.phase = Phase.LOCAL_SEARCH  # the last site is searched to its end
    ctrl.step(100.1, far, None)
    assert ctrl.phase is Phase.LOCAL_SEARCH
    ctrl.context.phase = Phase.GLOBAL_SEARCH
    ctrl.step(100.2, far, None)
    assert ctrl.phase is Phase.ABORT and ctrl.abort_cause is AbortReason.SEARCH_EXHAUSTED
    assert ctrl.abort_reason == "search exhausted after 3 vantage points"
    assert ctrl.summary()["abort_reason"] == ctrl.abort_reason


def _lose_marker(ctrl: MissionController, t0: float, until: float, xy=(0.0, 0.0)) -> list:
    """Ticks of 0.1 s from ``t0`` without a report while the UAV holds ``xy`` 1.5 m up."""
    outs, t = [], t0
    while ctrl.phase is Phase.ASSISTED_LANDING and t < until:
        t = round(t + 0.1, 1)
        outs.append((t, ctrl.step(t, state(*xy, 1.5), None)))
    return outs


def test_the_third_landing_given_up_aborts_with_its_reason():
    for failed_before, phase in (
        (0, Phase.PREP_DESCENT),
        (1, Phase.PREP_DESCENT),
        (2, Phase.ABORT),
    ):
        ctrl = landing()
        ctrl.context.landing.attempts_failed = failed_before
        ctrl.step(100.0, state(0.0, 0.0, 1.5), None, [pose(100.0, (0.0, 0.0, 1.5))])
        outs = _lose_marker(ctrl, 100.0, 130.0)
        assert ctrl.phase is phase and outs[-1][0] == pytest.approx(120.2), failed_before
        if phase is Phase.ABORT:
            assert ctrl.abort_cause is AbortReason.LANDING
            assert ctrl.abort_reason == (
                "landing: the deck camera lost the marker for 20 s on 3 attempts"
            )
            assert ctrl.step(120.3, state(0.0, 0.0, 1.5), None).command.position_enu_m == (
                pytest.approx([0.0, 0.0, 30.0])
            )  # home, at a_h, and hold
        else:
            assert ctrl.abort_cause is None


def test_the_landing_is_cut_short_only_below_the_reserve():
    # 150 m from home: a search would need 60 + 30 s; over the deck only the 60 s reserve counts
    for t, aborts in ((1739.0, False), (1741.0, True)):
        ctrl = landing()
        ctrl.step(t, state(150.0, 0.0, 1.5), None, [pose(t, (0.0, 0.0, 1.5))])
        assert (ctrl.phase is Phase.ABORT) is aborts, t
        if aborts:
            assert ctrl.abort_cause is AbortReason.TIME_BUDGET
            assert (
                ctrl.abort_reason == "time budget: 59 s left in the landing, under the 60 s reserve"
            )
    ctrl = landing()
    low = dataclasses.replace(state(150.0, 0.0, 1.5), battery_fraction=0.03)  # < 60 / 1800
    ctrl.step(100.0, low, None, [pose(100.0, (0.0, 0.0, 1.5))])
    assert ctrl.abort_cause is AbortReason.BATTERY and ctrl.abort_reason == (
        "battery at 3% in the landing"
    )


def test_with_the_marker_lost_the_uav_follows_where_a_moving_deck_has_gone():
    # the station last saw the deck under the UAV, sailing east at 1 m/s
    ctrl = landing()
    ctrl.step(100.0, state(0.0, 0.0, 1.5), None, [pose(100.0, (0.0, 0.0, 1.5), (1.0, 0.0, 0.0))])
    outs = _lose_marker(ctrl, 100.0, 105.0)
    target = ctrl.context.inspection.target_xy
    # 5 s on, the deck is 5 m east: the UAV (held at the origin here) heads there, not to
    # where the station last saw it
    assert target[0] == pytest.approx(5.0, abs=0.15) and abs(target[1]) < 0.05
    assert outs[-1][1].command.velocity_enu_mps[0] > 0.8


def test_before_any_report_the_deck_velocity_comes_from_the_detector_sightings():
    # no report has come (the link down as the landing began); the landing's detector saw the
    # helipad move east at 0.6 m/s for 2 s
    ctrl = landing()
    seen = ctrl.context.landing.sightings
    seen.extend((100.0 + 0.1 * k, np.array([0.06 * k, 0.0])) for k in range(21))
    ctrl.context.inspection.target_xy = np.array([1.2, 0.0])
    outs = _lose_marker(ctrl, 102.0, 107.0, xy=(1.2, 0.0))
    target = ctrl.context.inspection.target_xy
    assert target[0] == pytest.approx(1.2 + 0.6 * 5.0, abs=0.1) and abs(target[1]) < 1e-9
    assert all(out.command.velocity_enu_mps[0] >= 0.6 - 1e-9 for _, out in outs)
    # a report's ASV velocity, once one has come, is the one the landing uses
    ctrl = landing()
    ctrl.context.landing.sightings.extend(seen)
    ctrl.step(102.0, state(1.2, 0.0, 1.5), None, [pose(102.0, (0.0, 0.0, 1.5), (0.0, 0.3, 0.0))])
    _lose_marker(ctrl, 102.0, 107.0, xy=(1.2, 0.0))
    assert abs(ctrl.context.inspection.target_xy[0] - 1.2) < 0.1


def test_with_the_marker_lost_the_station_s_deck_motion_carries_the_uav_along():
    # the station saw the UAV over a still deck; then its camera lost the UAV as the deck got
    # under way east at 1 m/s, which the station's deck motion reports say every 0.2 s
    def fly(with_motion: bool):
        ctrl = landing()
        ctrl.step(100.0, state(0.0, 0.0, 1.5), None, [pose(100.0, (0.0, 0.0, 1.5))])
        t, outs = 100.0, []
        while ctrl.phase is Phase.ASSISTED_LANDING and t < 105.0:
            t = round(t + 0.1, 1)
            msgs = [DeckMotionReport(t, np.array([1.0, 0.0, 0.0]))] if with_motion else []
            outs.append(ctrl.step(t, state(0.0, 0.0, 1.5), None, msgs if t % 0.2 < 0.05 else []))
        return ctrl, outs

    ctrl, outs = fly(True)
    assert ctrl.context.landing.asv_velocity == pytest.approx([1.0, 0.0, 0.0])
    target = ctrl.context.inspection.target_xy
    # 5 s on, the deck is 5 m east (the UAV held at the origin here): the UAV heads there, a
    # few tenths short while the filter's drift moves from the pose's 0 to the reports' 1 m/s
    assert 4.3 < target[0] < 5.05 and abs(target[1]) < 0.05
    assert outs[-1].command.velocity_enu_mps[0] > 0.8
    # without them, it holds where the station last saw the deck
    ctrl, outs = fly(False)
    assert np.hypot(*ctrl.context.inspection.target_xy) < 0.05


def test_an_older_deck_motion_does_not_replace_a_newer_pose_s_velocity():
    ctrl = landing()
    ctrl.step(
        100.0,
        state(0.0, 0.0, 1.5),
        None,
        [pose(100.0, (0.0, 0.0, 1.5), (0.3, 0.0, 0.0)), DeckMotionReport(99.9, np.zeros(3))],
    )
    mem = ctrl.context.landing
    assert mem.asv_velocity == pytest.approx([0.3, 0.0, 0.0]) and mem.velocity_s == 100.0
    assert mem.pending_motion is None


def test_before_any_pose_the_landing_follows_the_newest_deck_motion_not_their_mean():
    # the station's camera lost the UAV before its first pose: 5 s of reports of a still
    # deck, then 5 s of one sailing east at 1 m/s; the UAV (held at the origin) must follow
    # the newest, not an average of all
    ctrl = landing()
    ctrl.context.inspection.target_xy = np.zeros(2)
    t = 100.0
    while ctrl.phase is Phase.ASSISTED_LANDING and t < 110.0:
        t = round(t + 0.1, 1)
        v = (0.0, 0.0, 0.0) if t <= 105.0 else (1.0, 0.0, 0.0)
        out = ctrl.step(t, state(0.0, 0.0, 1.5), None, [DeckMotionReport(t, np.array(v))])
    assert not ctrl.context.landing.filter.initialised
    assert ctrl.context.inspection.target_xy[0] == pytest.approx(5.0, abs=0.15)
    assert out.command.velocity_enu_mps[0] > 0.9


def test_a_pose_and_a_newer_deck_motion_in_one_tick_give_the_motion_s_velocity():
    ctrl = landing()
    ctrl.step(100.0, state(0.0, 0.0, 1.5), None, [pose(100.0, (0.0, 0.0, 1.5), (0.5, 0.0, 0.0))])
    ctrl.step(
        100.1,
        state(0.0, 0.0, 1.5),
        None,
        [pose(100.05, (0.0, 0.0, 1.5), (0.5, 0.0, 0.0)), DeckMotionReport(100.1, np.zeros(3))],
    )
    f = ctrl.context.landing.filter
    assert ctrl.context.landing.asv_velocity == pytest.approx([0.0, 0.0, 0.0])
    assert f.drift[0] < 0.3  # pulled from the pose's 0.5 m/s towards the newer 0
