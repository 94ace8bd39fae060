"""Sweeping a vantage point's cell along the sun's axis when the glint covers the nadir."""

import dataclasses
import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import Params
from saliency_landing.interfaces.ports import VehicleState
from saliency_landing.mission.controller import (
    MissionController,
    MissionPlan,
    PerceptionDebug,
    Phase,
)


def controller(radius_deg: float, *, sun=(50.0, 135.0), **mission):
    """A controller whose glint radius is ``radius_deg`` (not learned) under the sun ``sun``
    (elevation, compass azimuth in degrees; None: unknown)."""
    el, az = sun if sun is not None else (None, None)
    plan = MissionPlan(0.0, 0.0, (300.0, 0.0), 10.0, 1800.0, 5.0, el, az)
    base = Params()
    mp = dataclasses.replace(base.mission, glint_learn=False, glint_tilt_deg=radius_deg, **mission)
    ctrl = MissionController(
        plan,
        dataclasses.replace(base, mission=mp),
        camera=downward_camera(),
        rng=np.random.default_rng(0),
    )
    ctrl.pad_z0 = 0.0
    return ctrl


def state(xy, yaw_rad: float = 0.0, z: float = 30.0) -> VehicleState:
    return VehicleState(
        time_s=0.0,
        position_enu_m=np.array([xy[0], xy[1], z]),
        velocity_enu_mps=np.zeros(3),
        yaw_rad=yaw_rad,
        lat_deg=0.0,
        lon_deg=0.0,
        altitude_agl_m=z,
    )


def clear_cover(ctrl, uav_path, yaw_rad: float, baseline_m: float) -> float:
    """Fraction of a 25 m cell centred on the origin that some >= 3 positions of
    ``uav_path`` at least ``baseline_m`` apart see well in view and out of the glint."""
    g = np.arange(-12.0, 12.5, 1.0)
    pts = np.array([(x, y) for x in g for y in g])
    seen = []
    for uav in uav_path:
        st = state(uav, yaw_rad)
        tilt = np.array([ctrl._glint_tilt_deg(st, p) for p in pts])
        seen.append(ctrl._well_in_view(st, pts) & (tilt >= ctrl.glint.radius_deg))
    seen = np.array(seen)
    path = np.asarray(uav_path)
    ok = 0
    for j in range(len(pts)):
        idx = np.nonzero(seen[:, j])[0]
        if len(idx) >= 3 and math.hypot(*np.ptp(path[idx], axis=0)) >= baseline_m:
            ok += 1
    return ok / len(pts)


@pytest.mark.parametrize("azimuth", [135.0, 180.0])
def test_the_sweep_runs_away_from_the_sun_and_sees_most_of_the_cell_clear(azimuth):
    ctrl = controller(26.0, sun=(50.0, azimuth))
    start, end, yaw = ctrl._glint_sweep()
    a = math.radians(azimuth)
    sun = np.array([math.sin(a), math.cos(a)])  # compass bearing to ENU
    # both ends on the sun's axis through the vantage point, one on either side of it
    for p in (start, end):
        assert sun[0] * p[1] - sun[1] * p[0] == pytest.approx(0.0, abs=1e-9)
    assert start @ sun > 0 > end @ sun
    # the footprint's long side (the image's u axis) lies along the sweep
    uv = ctrl.camera.ground_to_pixel(np.array([[0.0, 0.0], 10 * sun]), altitude_m=30.0, yaw_rad=yaw)
    du, dv = np.abs(uv[1] - uv[0])
    assert dv < 1e-6 * du
    path = [start + (end - start) * k / 80 for k in range(81)]  # 10 Hz at 4 m/s or so
    swept = clear_cover(ctrl, path, yaw, ctrl.params.mission.glint_sweep_baseline_m)
    hover = clear_cover(ctrl, [ctrl._sunward_offset()] * 3, ctrl._search_yaw, 0.0)
    # a hover sees a fifth to a quarter of its cell clear; the sweep about three times that
    assert swept >= 0.65 and swept >= 2.5 * hover


def test_no_sweep_when_the_nadir_is_clear_the_sun_unknown_or_it_is_off():
    assert controller(18.0)._glint_sweep() is None  # 2 x 18 < 40 deg of zenith angle
    assert controller(26.0, sun=None)._glint_sweep() is None
    assert controller(26.0, glint_sweep=False)._glint_sweep() is None
    assert controller(26.0)._glint_sweep() is not None


def test_a_vantage_point_in_the_glint_is_swept_then_searched_from_the_sweeps_end(monkeypatch):
    ctrl = controller(26.0)
    ctrl.phase = Phase.GLOBAL_SEARCH
    visits = []
    monkeypatch.setattr(ctrl.search, "visit", lambda enu: visits.append(np.array(enu)) or True)
    monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, **k: None)
    frame = np.zeros((480, 640, 3), np.uint8)
    ctrl._do_global_search(100.0, state((0.0, 0.0)), frame, PerceptionDebug())
    event = [e for e in ctrl._events if e.get("event") == "vantage_point"][-1]
    cell, start = np.array(event["enu_m"]), np.array(event["hover_enu_m"])
    end = np.array(event["sweep_to_enu_m"])
    offsets = ctrl._glint_sweep()[:2]
    ends = sorted((cell + o for o in offsets), key=lambda p: np.hypot(*p))  # the UAV is at 0
    assert start == pytest.approx(ends[0], abs=0.01) and end == pytest.approx(ends[1], abs=0.01)
    assert ctrl.book.min_baseline_m == ctrl.params.mission.glint_sweep_baseline_m
    assert ctrl.yaw_rad != ctrl._search_yaw
    # the sweep starts outside the cell, on the way, without stopping
    moving = dataclasses.replace(state(start), velocity_enu_mps=np.array([5.0, 0.0, 0.0]))
    ctrl._do_global_search(110.0, moving, frame, PerceptionDebug())
    assert ctrl.phase is Phase.LOCAL_SEARCH and ctrl._hop_state == "sweeping"
    assert len(visits) == 1 and visits[0] == pytest.approx(cell)  # the cell, not the start
    assert ctrl.vantage_points[-1]["cell"] == event["cell"]
    cmd = ctrl._do_local_search(110.1, moving, frame, PerceptionDebug())
    assert cmd.position_enu_m[:2] == pytest.approx(end, abs=0.01)
    t = 118.0
    while ctrl.phase is Phase.LOCAL_SEARCH and t < 130.0:
        ctrl._do_local_search(t, state(end), frame, PerceptionDebug())
        t += 0.1
    assert ctrl.phase is Phase.GLOBAL_SEARCH and ctrl._hop_state == "done"


def test_out_of_the_glint_the_vantage_point_is_hovered_with_the_usual_baseline():
    ctrl = controller(18.0)
    ctrl.phase = Phase.GLOBAL_SEARCH
    ctrl._do_global_search(100.0, state((0.0, 0.0)), None, PerceptionDebug())
    event = [e for e in ctrl._events if e.get("event") == "vantage_point"][-1]
    assert "sweep_to_enu_m" not in event and event["hover_enu_m"] == event["enu_m"]
    assert ctrl.book.min_baseline_m == ctrl.params.mission.confirm_baseline_m
    assert ctrl.yaw_rad == ctrl._search_yaw


def _sweep_then_choose(ctrl, monkeypatch):
    """Sweep the first vantage point's cell (the UAV ends at the sweep's end), then choose
    the next: returns the swept cell, the sweep's end, the positions the search was given
    while the UAV searched there, and the next cell."""
    ctrl.phase = Phase.GLOBAL_SEARCH
    monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, **k: None)
    frame = np.zeros((480, 640, 3), np.uint8)
    ctrl._do_global_search(100.0, state((0.0, 0.0)), frame, PerceptionDebug())
    first = [e for e in ctrl._events if e.get("event") == "vantage_point"][-1]
    end = np.array(first["sweep_to_enu_m"])
    ctrl._arrive_at_site(101.0, ctrl._vantage_enu, "test", cell_enu=ctrl._cell_enu)
    given = []
    step = ctrl.search.step
    monkeypatch.setattr(
        ctrl.search,
        "step",
        lambda dt, uav_enu_m: given.append(np.array(uav_enu_m)) or step(dt, uav_enu_m=uav_enu_m),
    )
    t = 102.0
    while ctrl.phase is Phase.LOCAL_SEARCH and t < 130.0:
        ctrl.step(t, state(end), frame)
        t += 0.1
    assert ctrl.phase is Phase.GLOBAL_SEARCH
    ctrl.step(t, state(end), frame)  # chooses the next vantage point
    nxt = [e for e in ctrl._events if e.get("event") == "vantage_point"][-1]
    ctrl.step(t + 0.1, state(end), frame)
    return np.array(first["cell"]), end, given, np.array(nxt["cell"])


def test_after_a_sweep_the_next_vantage_point_is_chosen_from_the_swept_cell(monkeypatch):
    ctrl = controller(26.0)
    cell, end, given, nxt = _sweep_then_choose(ctrl, monkeypatch)
    centre = np.array(ctrl.grid.cell_to_enu(*cell))
    assert np.hypot(*(end - centre)) > 0.35 * ctrl.grid.cell_m  # the sweep ends off the cell
    # while the UAV searched the cell, and when the next point was chosen: the cell's centre
    assert all(g == pytest.approx(centre) for g in given[:-1])
    assert given[-1] == pytest.approx(end)  # then it flies: G_v follows the UAV again
    assert ctrl.search.reliable_views  # the calm spiral's weights, though in the glint
    # the spiral goes on beside the swept cell (from the sweep's end: the diagonal (16, 14))
    assert np.abs(nxt - cell).sum() == 1


def test_the_paper_weights_and_the_uav_centred_proximity_in_the_glint_on_request(monkeypatch):
    ctrl = controller(26.0, glint_search_weights="paper", sweep_proximity_at_cell=False)
    _, end, given, _ = _sweep_then_choose(ctrl, monkeypatch)
    assert all(g == pytest.approx(end) for g in given)
    assert not ctrl.search.reliable_views
