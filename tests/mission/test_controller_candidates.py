"""The controller's handling of queued candidates, on synthetic frames (no simulator)."""

import numpy as np
import pytest
from mission_helpers import CAMERA, frame, params, plan, state

from saliency_landing.config import MissionParams
from saliency_landing.interfaces.ports import MissionPlan
from saliency_landing.mission import inspection
from saliency_landing.mission.candidates import Candidate
from saliency_landing.mission.context import MissionContext
from saliency_landing.mission.controller import MissionController
from saliency_landing.mission.phases import CloseInStep, Phase

SEA = np.full((480, 640, 3), (90, 60, 20), np.uint8)  # an empty, flat sea (BGR)


def controller_inspecting(enu) -> MissionController:
    """A controller (no sun) that starts inspecting a candidate at ``enu`` at t = 100 s."""
    ctrl = MissionController(plan(None), camera=CAMERA, rng=np.random.default_rng(0))
    ctrl.step(0.0, state(0.0, 0.0, 0.0), None)  # the deck's height is 0
    candidate = Candidate(np.asarray(enu, float), 0.8, seen_time_s=100.0, source="site")
    inspection.start_inspection(ctrl.context, 100.0, candidate)
    assert ctrl.phase is Phase.CLOSE_IN and ctrl.sub_state is CloseInStep.GOTO
    return ctrl


def fly(ctrl, frames: int, image, xy=(0.0, 0.0)):
    """Hold the UAV at ``xy`` (it does not move) for ``frames`` ticks from t = 100 s."""
    events = []
    for k in range(frames):
        t = 100.0 + 0.1 * (k + 1)
        events += ctrl.step(t, state(*xy, t=t), None if image is None else frame(t, image)).events
        if ctrl.phase != Phase.CLOSE_IN:
            break
    return events


def test_a_candidate_in_view_but_unseen_is_dropped_on_the_way():
    ctrl = controller_inspecting((8.0, 3.0))  # well inside the 33 m x 25 m view
    events = fly(ctrl, 60, SEA)
    gone = [e for e in events if e["event"] == "gone"]
    assert len(gone) == 1 and gone[0]["enu_m"] == [8.0, 3.0]
    assert 3.0 <= gone[0]["time_s"] - 100.0 <= 3.2  # after gone_after_s, not before
    assert ctrl.phase == Phase.GLOBAL_SEARCH
    book = ctrl.context.book
    assert book.is_rejected(110.0, (8.0, 3.0))  # for soft_reject_memory_s only
    assert not book.is_rejected(100.0 + 3.1 + 121.0, (8.0, 3.0))


def test_a_candidate_out_of_view_or_without_frames_is_flown_to():
    ctrl = controller_inspecting((80.0, 0.0))  # beyond the view: no judgement yet
    assert not [e for e in fly(ctrl, 60, SEA) if e["event"] == "gone"]
    assert ctrl.phase == Phase.CLOSE_IN and ctrl.sub_state is CloseInStep.GOTO
    ctrl = controller_inspecting((8.0, 3.0))
    assert not [e for e in fly(ctrl, 60, None) if e["event"] == "gone"]
    assert ctrl.phase == Phase.CLOSE_IN


def test_glint_tilt_is_the_facet_tilt_that_mirrors_the_sun_into_the_camera():
    east_sun = plan((50.0, 90.0))  # due east
    ctrl = MissionController(east_sun, camera=CAMERA, rng=np.random.default_rng(0))
    ctrl.step(0.0, state(0.0, 0.0, 0.0), None)
    ctx = ctrl.context
    uav = state(0.0, 0.0, 30.0)
    assert ctx.glint_tilt_deg(uav, (0.0, 0.0)) == pytest.approx(20.0)  # (90 - 50) / 2 at nadir
    # 30 m / tan(50 deg) east of nadir the flat sea mirrors the sun: the heart of the glint
    east = 30.0 / np.tan(np.radians(50.0))
    assert ctx.glint_tilt_deg(uav, (east, 0.0)) == pytest.approx(0.0, abs=1e-6)
    assert ctx.glint_tilt_deg(uav, (-10.0, 0.0)) > 25.0  # the side away from the sun
    unknown = controller_inspecting((0.0, 0.0)).context
    assert unknown.glint_tilt_deg(uav, (east, 0.0)) == 90.0


def test_the_sun_is_given_whole_and_in_range():
    with pytest.raises(ValueError, match="given together"):
        MissionPlan(0.0, 0.0, (1.0, 0.0), task_s=1.0, budget_s=10.0, sun_elevation_deg=40.0)
    with pytest.raises(ValueError, match=r"sun_elevation_deg must be in \(0, 90\], got 95"):
        MissionPlan(
            0.0,
            0.0,
            (1.0, 0.0),
            task_s=1.0,
            budget_s=10.0,
            sun_elevation_deg=95.0,
            sun_azimuth_deg=0.0,
        )


def _after_rejection(margin: float, queued: list[Candidate], uav_xy) -> np.ndarray:
    """Which of ``queued`` (values, positions) the climb after a rejection inspects next."""
    ctx = MissionContext.create(
        plan(None),
        params(inspect_value_margin=margin),
        camera=CAMERA,
        rng=np.random.default_rng(0),
    )
    ctx.book.queue = lambda t: sorted(queued, key=lambda c: -c.value)  # the book's order
    inspection.next_after_rejection(ctx, 300.0, (*uav_xy, 30.0))
    assert ctx.phase is Phase.CLOSE_IN
    return ctx.inspection.current.enu_m


def test_the_next_inspection_is_the_nearest_of_similar_value_only_with_a_margin():
    far_twin = Candidate(np.array([90.0, 21.5]), 0.903, 290.0, "en-route")  # a sister ship
    near = Candidate(np.array([-95.6, -55.2]), 0.839, 299.0, "site")  # beside the UAV
    buoy = Candidate(np.array([-90.0, -60.0]), 0.70, 299.0, "site")  # nearer, much weaker
    uav = (-84.0, -66.0)
    # the paper's ranking (margin 0): the best value first, 190 m away
    assert np.array_equal(_after_rejection(0.0, [near, far_twin, buoy], uav), far_twin.enu_m)
    # within 0.1 of the best: the nearest of those, not the weak buoy nearer still
    assert np.array_equal(_after_rejection(0.1, [near, far_twin, buoy], uav), near.enu_m)
    # a margin that takes the buoy in picks it; from beside the twin, the twin
    assert np.array_equal(_after_rejection(0.25, [near, far_twin, buoy], uav), buoy.enu_m)
    assert np.array_equal(_after_rejection(0.1, [near, far_twin], (85.0, 20.0)), far_twin.enu_m)


def test_a_negative_inspect_value_margin_is_refused_by_name():
    with pytest.raises(ValueError, match="inspect_value_margin"):
        MissionParams(inspect_value_margin=-0.1)
