"""The controller's handling of queued candidates, on synthetic frames (no simulator)."""

import dataclasses

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import MissionParams, Params
from saliency_landing.interfaces.ports import VehicleState
from saliency_landing.mission.candidates import Candidate
from saliency_landing.mission.controller import MissionController, MissionPlan, Phase

SEA = np.full((480, 640, 3), (90, 60, 20), np.uint8)  # an empty, flat sea (BGR)


def state(t: float, x: float, y: float, z: float = 30.0) -> VehicleState:
    return VehicleState(
        time_s=t,
        position_enu_m=np.array([x, y, z]),
        velocity_enu_mps=np.zeros(3),
        yaw_rad=0.0,
        lat_deg=0.0,
        lon_deg=0.0,
        altitude_agl_m=z,
    )


def controller_inspecting(enu) -> MissionController:
    plan = MissionPlan(0.0, 0.0, (300.0, 0.0), task_s=10.0, budget_s=1800.0)
    ctrl = MissionController(plan, camera=downward_camera(), rng=np.random.default_rng(0))
    ctrl.step(0.0, state(0.0, 0.0, 0.0, 0.0), None)  # the deck's height is 0
    ctrl._current = Candidate(np.asarray(enu, float), 0.8, seen_time_s=100.0, source="site")
    ctrl.phase, ctrl.phase_start_s, ctrl.sub = Phase.CLOSE_IN, 100.0, "goto"
    return ctrl


def fly(ctrl, frames: int, frame, xy=(0.0, 0.0)):
    """Hold the UAV at ``xy`` (it does not move) for ``frames`` ticks from t = 100 s."""
    events = []
    for k in range(frames):
        t = 100.0 + 0.1 * (k + 1)
        events += ctrl.step(t, state(t, *xy), frame).events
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
    assert ctrl.book.is_rejected(110.0, (8.0, 3.0))  # for soft_reject_memory_s only
    assert not ctrl.book.is_rejected(100.0 + 3.1 + 121.0, (8.0, 3.0))


def test_a_candidate_out_of_view_or_without_frames_is_flown_to():
    ctrl = controller_inspecting((80.0, 0.0))  # beyond the view: no judgement yet
    assert not [e for e in fly(ctrl, 60, SEA) if e["event"] == "gone"]
    assert ctrl.phase == Phase.CLOSE_IN and ctrl.sub == "goto"
    ctrl = controller_inspecting((8.0, 3.0))
    assert not [e for e in fly(ctrl, 60, None) if e["event"] == "gone"]
    assert ctrl.phase == Phase.CLOSE_IN


def test_glint_tilt_is_the_facet_tilt_that_mirrors_the_sun_into_the_camera():
    plan = MissionPlan(
        0.0,
        0.0,
        (300.0, 0.0),
        task_s=10.0,
        budget_s=1800.0,
        sun_elevation_deg=50.0,
        sun_azimuth_deg=90.0,  # due east
    )
    ctrl = MissionController(plan, camera=downward_camera(), rng=np.random.default_rng(0))
    ctrl.step(0.0, state(0.0, 0.0, 0.0, 0.0), None)
    uav = state(1.0, 0.0, 0.0, 30.0)
    assert ctrl._glint_tilt_deg(uav, (0.0, 0.0)) == pytest.approx(20.0)  # (90 - 50) / 2 at nadir
    # 30 m / tan(50 deg) east of nadir the flat sea mirrors the sun: the heart of the glint
    east = 30.0 / np.tan(np.radians(50.0))
    assert ctrl._glint_tilt_deg(uav, (east, 0.0)) == pytest.approx(0.0, abs=1e-6)
    assert ctrl._glint_tilt_deg(uav, (-10.0, 0.0)) > 25.0  # the side away from the sun
    unknown = controller_inspecting((0.0, 0.0))
    assert unknown._glint_tilt_deg(uav, (east, 0.0)) == 90.0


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
    base = Params()
    params = dataclasses.replace(
        base, mission=dataclasses.replace(base.mission, inspect_value_margin=margin)
    )
    plan = MissionPlan(0.0, 0.0, (300.0, 0.0), task_s=10.0, budget_s=1800.0)
    ctrl = MissionController(plan, params, camera=downward_camera(), rng=np.random.default_rng(0))
    ctrl.book.queue = lambda t: sorted(queued, key=lambda c: -c.value)  # the book's order
    ctrl._next_after_rejection(300.0, (*uav_xy, 30.0))
    assert ctrl.phase is Phase.CLOSE_IN
    return ctrl._current.enu_m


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
