"""A jump of the autopilot's position estimate (a GPS glitch, or its end) carries the
inspection's ground positions with it; the estimate's own motion does not."""

import numpy as np
import pytest
from mission_helpers import controller, inspecting, state

from saliency_landing.interfaces.ports import EventKind
from saliency_landing.mission.candidates import Candidate
from saliency_landing.mission.controller import NAV_JUMP_M


def _inspecting_controller():
    ctrl = controller(18.0)
    ctx = ctrl.context
    c = inspecting(ctx, (60.0, 40.0))
    ctx.inspection.target_xy = np.array([60.5, 40.5])
    ctx.inspection.retry = Candidate(np.array([10.0, -5.0]), 0.7, 150.0, "site")
    return ctrl, ctx, c


def _jumps(out):
    return [e for e in out.events if e["event"] == str(EventKind.NAV_JUMP)]


def test_a_jump_of_the_estimate_moves_the_inspection_s_positions_with_it():
    ctrl, ctx, c = _inspecting_controller()
    v = (4.0, 0.0, 0.0)
    ctrl.step(200.0, state(50.0, 40.0, v=v, t=200.0), None)
    # 0.1 s on, the UAV has flown 0.4 m east, but the estimate also jumped 15 m north
    out = ctrl.step(200.1, state(50.4, 55.0, v=v, t=200.1), None)
    (event,) = _jumps(out)
    assert event["jump_m"] == pytest.approx([0.0, 15.0], abs=1e-9)
    assert c.enu_m == pytest.approx([60.0, 55.0])
    assert ctx.inspection.target_xy == pytest.approx([60.5, 55.5])
    assert ctx.inspection.retry.enu_m == pytest.approx([10.0, 10.0])
    # and back again when the glitch ends
    out = ctrl.step(200.2, state(50.8, 40.0, v=v, t=200.2), None)
    assert _jumps(out) and c.enu_m == pytest.approx([60.0, 40.0])


@pytest.mark.parametrize("speed", [0.0, 5.0, 12.0])
def test_the_estimate_s_own_motion_is_no_jump(speed):
    ctrl, _, c = _inspecting_controller()
    x, t = 50.0, 200.0
    for _ in range(30):
        out = ctrl.step(t, state(x, 40.0, v=(speed, 0.0, 0.0), t=t), None)
        assert _jumps(out) == []
        x, t = x + speed * 0.1, round(t + 0.1, 1)
    assert c.enu_m == pytest.approx([60.0, 40.0])


def test_a_step_just_under_the_threshold_is_not_a_jump():
    ctrl = _inspecting_controller()[0]
    ctrl.step(200.0, state(50.0, 40.0, t=200.0), None)
    assert _jumps(ctrl.step(200.1, state(50.0, 40.0 + 0.95 * NAV_JUMP_M, t=200.1), None)) == []
    assert _jumps(ctrl.step(200.2, state(50.0, 40.0 - 0.1 * NAV_JUMP_M, t=200.2), None)) != []


def test_states_older_than_the_newest_are_not_compared():
    # a companion gives the state nearest each frame's capture, which can be older than the
    # newest one it had: flying at 10 m/s, a state 0.2 s old is 2 m behind, and no jump
    ctrl, _, c = _inspecting_controller()
    v = (10.0, 0.0, 0.0)
    for k in range(10):
        t = 200.0 + 0.1 * k
        out = ctrl.step(t, state(50.0 + 10.0 * 0.1 * k, 40.0, v=v, t=t), None)
        assert _jumps(out) == []
        old = t - 0.2  # the frame's state: 2 m back
        out = ctrl.step(t + 1e-3, state(50.0 + 10.0 * (0.1 * k - 0.2), 40.0, v=v, t=old), None)
        assert _jumps(out) == []
    assert c.enu_m == pytest.approx([60.0, 40.0])


def test_a_jump_moves_the_landing_s_sightings_too():
    ctrl, ctx, _ = _inspecting_controller()
    seen = ctx.landing.sightings
    seen.extend((199.5 + 0.1 * k, np.array([60.0 + 0.06 * k, 40.0])) for k in range(5))
    ctrl.step(200.0, state(50.0, 40.0, t=200.0), None)
    ctrl.step(200.1, state(50.0, 30.0, t=200.1), None)  # the estimate jumps 10 m south
    assert [p[1] for _, p in seen] == pytest.approx([30.0] * 5)
    assert [p[0] for _, p in seen] == pytest.approx([60.0 + 0.06 * k for k in range(5)])
