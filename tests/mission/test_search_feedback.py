"""What the mission tells the global search beyond vantage points (cells flown over,
helipad-like objects seen but not confirmed: positive information, eq. 4; objects the
detector rejected: negative), and how it gets a second look (confirmation hops, retried
inspections)."""

import dataclasses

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
from saliency_landing.perception.objects import SalientObject


def controller(radius_deg: float = 18.0, **mission):
    """A controller over a sea whose glint radius is ``radius_deg`` (sun at elevation 50):
    18 deg leaves the nadir clear, 26 deg covers it (the UAV then hovers beside points).
    Overflights are on (off by default); sightings, hops and retries are the defaults."""
    plan = MissionPlan(0.0, 0.0, (300.0, 0.0), 10.0, 1800.0, 5.0, 50.0, 135.0)
    base = Params()
    mission = {"overfly_radius_m": 6.0, "glint_learn": False, **mission}
    mp = dataclasses.replace(base.mission, glint_tilt_deg=radius_deg, **mission)
    search = dataclasses.replace(base.search, sighting_sigma=1.0)
    ctrl = MissionController(
        plan,
        dataclasses.replace(base, mission=mp, search=search),
        camera=downward_camera(),
        rng=np.random.default_rng(0),
    )
    ctrl.pad_z0 = 0.0
    return ctrl


def state(x: float, y: float, z: float = 30.0) -> VehicleState:
    return VehicleState(
        time_s=0.0,
        position_enu_m=np.array([x, y, z]),
        velocity_enu_mps=np.array([5.0, 0.0, 0.0]),
        yaw_rad=0.0,
        lat_deg=0.0,
        lon_deg=0.0,
        altitude_agl_m=z,
    )


def test_a_cell_centre_passed_over_at_search_height_counts_as_searched_once():
    ctrl = controller()
    cx, cy = ctrl.grid.cell_to_enu(17, 15)  # two cells east of home
    ctrl._overfly(state(cx - 8.0, cy))  # too far from the centre
    assert ctrl.search.overflights == 0
    ctrl._overfly(state(cx - 4.0, cy + 3.0))
    ctrl._overfly(state(cx, cy))  # the same pass: once
    assert ctrl.search.overflights == 1
    assert ctrl.search.maps["G_l"][17, 15] == 0.0 and ctrl.search.visits == 0
    ctrl._overfly(state(cx, cy, z=15.0))  # below search height (an inspection)
    nx, ny = ctrl.grid.cell_to_enu(18, 15)
    ctrl._overfly(state(nx, ny, z=15.0))
    assert ctrl.search.overflights == 1


def test_no_overflight_when_the_glint_covers_the_nadir_or_it_is_off():
    for ctrl in (controller(26.0), controller(overfly_radius_m=0.0)):
        ctrl._overfly(state(*ctrl.grid.cell_to_enu(17, 15)))
        assert ctrl.search.overflights == 0


def _see(ctrl, monkeypatch, views, object_enu=(60.0, 40.0), box=(300, 220, 40, 40), phi=0.9):
    """Let the controller look once from each UAV position of ``views``, seeing one
    helipad-like object at ``object_enu`` (its box ``box`` in the image, ``phi`` like the
    recalled box)."""
    obj = SalientObject(box, (320.0, 240.0), 1600, 0.8, phi, 0.8, 0.5)
    monkeypatch.setattr(ctrl, "_objects_in_view", lambda frame, alt, debug: [obj])
    monkeypatch.setattr(ctrl, "_ground_point", lambda st, px, h: np.array(object_enu))
    frame = np.zeros((480, 640, 3), np.uint8)
    for k, xy in enumerate(views):
        ctrl._look_for_objects(float(k), state(*xy), frame, PerceptionDebug(), source="en-route")
    return [e for e in ctrl._events if e.get("event") == "sighting"]


def test_an_object_seen_clear_but_on_a_short_pass_is_a_sighting_for_the_search(monkeypatch):
    ctrl = controller()
    sightings = _see(ctrl, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])  # 4 m baseline
    assert len(sightings) == 1 and sightings[0]["enu_m"] == [60.0, 40.0]
    assert ctrl.search.sightings_applied == 1
    assert not ctrl.book.queue(10.0)  # not confirmed: no inspection from here
    cell = ctrl.grid.enu_to_cell(60.0, 40.0)
    assert ctrl.search.maps["G_p"][cell] == 1.0


def test_no_sighting_for_a_confirmed_object_an_unclear_one_or_with_sightings_off(monkeypatch):
    confirmed = controller()
    long_pass = [(64.0, 30.0 + 5 * k) for k in range(5)]  # 20 m: confirmed at once
    assert not _see(confirmed, monkeypatch, long_pass) and confirmed.book.queue(10.0)
    cut = controller()  # a box on the image border, unlike the helipad's: never clear
    assert not _see(
        cut, monkeypatch, [(55.0 + k, 40.0) for k in range(5)], box=(0, 220, 40, 40), phi=0.3
    )
    off = controller()
    off.search.params = dataclasses.replace(off.search.params, sighting_sigma=0.0)
    assert not _see(off, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
    assert off.search.sightings_applied == 0


def test_no_sighting_in_the_glint(monkeypatch):
    ctrl = controller(26.0)  # the object right under the UAV: in the glint
    assert not _see(ctrl, monkeypatch, [(60.0 + 0.5 * k, 40.0) for k in range(5)])


@pytest.mark.parametrize("weights", ["paper", "calm"])
def test_the_search_is_told_its_views_are_reliable_unless_the_glint_covers_the_nadir(weights):
    for radius_deg, clear in ((18.0, True), (21.0, True), (22.0, False), (26.0, False)):
        # glint_search_weights = "calm": the calm spiral's weights even in the glint
        reliable = clear or weights == "calm"
        ctrl = controller(radius_deg, glint_search_weights=weights)
        calm = dataclasses.replace(ctrl.params.search, calm_w_a=0.0001)
        ctrl.params = dataclasses.replace(ctrl.params, search=calm)
        ctrl.search.params = calm
        assert ctrl._nadir_in_glint() is (not clear)
        ctrl._do_global_search(0.0, state(0.0, 0.0), None, PerceptionDebug())
        assert ctrl.search.reliable_views is reliable
        w_a = ctrl.search._weights[3] * 4
        p = ctrl.params.search
        assert w_a == pytest.approx(p.calm_w_a if reliable else p.w_a)


def _local_search(ctrl, monkeypatch, xy, frames):
    """Run the local search at the vantage point ``xy`` for ``frames`` ticks with a frame,
    the UAV held at its hold point; returns the commanded positions."""
    monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, **k: None)
    ctrl._arrive_at_site(100.0, np.array(xy, dtype=float), "test")
    frame = np.zeros((480, 640, 3), np.uint8)
    out = []
    for k in range(frames):
        if ctrl.phase is not Phase.LOCAL_SEARCH:
            break
        hold = ctrl._vantage_enu.copy()
        cmd = ctrl._do_local_search(101.0 + 0.2 * k, state(*hold), frame, PerceptionDebug())
        out.append(cmd.position_enu_m[:2].copy())
    return out


def test_an_object_short_of_its_baseline_gets_one_confirmation_hop_towards_it(monkeypatch):
    ctrl = controller(confirm_hop_m=10.0)
    _see(ctrl, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])  # seen clear, 4 m baseline
    (track,) = ctrl.book.tracks
    track.last_s = 100.5  # seen in this vantage point's frames
    holds = _local_search(ctrl, monkeypatch, (50.0, 40.0), 12)
    hops = [e for e in ctrl._events if e.get("event") == "confirm_hop"]
    assert len(hops) == 1 and ctrl.hops == 1
    assert hops[0]["to_enu_m"] == [60.0, 40.0]  # 10 m from the hover, straight at it
    assert any(np.allclose(h, (60.0, 40.0)) for h in holds)
    assert ctrl.phase is Phase.GLOBAL_SEARCH  # three frames at the hop's end, then on


def test_no_confirmation_hop_when_off_stale_over_the_allowance_or_in_the_glint(monkeypatch):
    cases = {
        "off": (controller(confirm_hop_m=0.0), 100.5, {}),
        "stale": (controller(confirm_hop_m=10.0), 80.0, {}),  # not seen at this point
        "allowance": (controller(confirm_hop_m=10.0), 100.5, {"hops": 3}),  # > 2 + 0.25 x 1 site
        "glint": (controller(26.0, confirm_hop_m=10.0), 100.5, {}),  # the nadir in the glint
    }
    for name, (ctrl, last_s, attrs) in cases.items():
        _see(ctrl, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
        ctrl.book.tracks[0].last_s = last_s
        ctrl.book.tracks[0].clear_observations = 5  # in the glint too: only the gate stops it
        for key, value in attrs.items():
            setattr(ctrl, key, value)
        _local_search(ctrl, monkeypatch, (50.0, 40.0), 8)
        assert not [e for e in ctrl._events if e.get("event") == "confirm_hop"], name
        assert ctrl.phase is Phase.GLOBAL_SEARCH, name


def _inspecting(ctrl, enu=(60.0, 40.0)):
    from saliency_landing.mission.candidates import Candidate

    ctrl._start_inspection(200.0, Candidate(np.array(enu), 0.8, 199.0, "site"))
    return ctrl._current


def test_a_soft_rejection_is_retried_then_holds_and_becomes_a_sighting():
    ctrl = controller(soft_retries=1, soft_reject_sighting=True)
    first = _inspecting(ctrl)
    ctrl._finish_inspection(210.0, False, "wandered off", soft=True)
    assert not ctrl.book.is_rejected(211.0, first.enu_m)  # not yet: once more
    ctrl._next_after_rejection(215.0, (60.0, 40.0, 30.0))  # after the climb
    assert ctrl._current is not None and ctrl._current.retries == 1
    assert np.array_equal(ctrl._current.enu_m, first.enu_m)
    ctrl._finish_inspection(230.0, False, "wandered off", soft=True)
    assert ctrl.book.is_rejected(231.0, first.enu_m)  # the retry is spent
    assert ctrl.search.sightings_applied == 1  # the search should come back later
    assert [e["event"] for e in ctrl._events if e.get("event") in ("retry", "rejected")] == [
        "retry",
        "rejected",
    ]
    rough = controller(26.0, soft_retries=1)  # the glint covers the nadir: no retry
    _inspecting(rough)
    rough._finish_inspection(210.0, False, "wandered off", soft=True)
    assert rough.book.is_rejected(211.0, (60.0, 40.0)) and rough._retry is None
    plain = controller(soft_retries=0, soft_reject_sighting=False)  # the rejection is all
    _inspecting(plain)
    plain._finish_inspection(210.0, False, "wandered off", soft=True)
    assert plain.book.is_rejected(211.0, (60.0, 40.0)) and plain.search.sightings_applied == 0


def test_a_detector_rejection_rules_out_the_objects_sightings():
    ctrl = controller(soft_retries=1)
    cell = ctrl.grid.enu_to_cell(60.0, 40.0)
    ctrl.search.sighting((60.0, 40.0))
    assert ctrl.search.maps["G_p"][cell] == 1.0
    _inspecting(ctrl)
    ctrl._finish_inspection(210.0, False, "not the helipad", hits=0, frames=25)
    assert ctrl.search.maps["G_p"][cell] == 0.0  # ruled out, not retried
    assert ctrl.book.is_rejected(211.0, (60.0, 40.0)) and ctrl._retry is None


def test_after_a_detector_rejection_the_objects_cell_is_the_next_vantage_point():
    for ruled_out_cell, expect in ((True, True), (False, False)):
        ctrl = controller()
        ctrl.search.params = dataclasses.replace(
            ctrl.search.params, search_ruled_out_cell=ruled_out_cell
        )
        cell = ctrl.grid.enu_to_cell(60.0, 40.0)
        ctrl.search.sighting((60.0, 40.0))
        _inspecting(ctrl)
        ctrl._finish_inspection(210.0, False, "not the helipad", hits=0, frames=25)
        # after the climb: nothing else queued
        ctrl._next_after_rejection(215.0, (60.0, 40.0, 30.0))
        assert ctrl.phase is Phase.GLOBAL_SEARCH
        ctrl._do_global_search(215.1, state(60.0, 40.0), None, PerceptionDebug())
        chosen = [e["cell"] for e in ctrl._events if e.get("event") == "vantage_point"]
        assert (chosen == [list(cell)]) is expect, (ruled_out_cell, chosen)


def test_a_hop_that_cannot_get_there_ends_in_time(monkeypatch):
    ctrl = controller(confirm_hop_m=10.0)
    _see(ctrl, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
    ctrl.book.tracks[0].last_s = 100.5
    monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, **k: None)
    ctrl._arrive_at_site(100.0, np.array([50.0, 40.0]), "test")
    frame = np.zeros((480, 640, 3), np.uint8)
    stuck = state(50.0, 40.0)  # held back (a gust): never nearer the hop's end
    t = 101.0
    while ctrl._hop_state != "flying":
        ctrl._do_local_search(t, stuck, frame, PerceptionDebug())
        t += 0.2
    started = t
    while ctrl.phase is Phase.LOCAL_SEARCH and t < started + 60.0:
        ctrl._do_local_search(t, stuck, frame, PerceptionDebug())
        t += 0.2
    assert ctrl.phase is Phase.GLOBAL_SEARCH
    assert 11.0 <= t - started <= 13.0  # 5 s + 3 x 10 m / 5 m/s, then three frames


def test_the_return_looks_for_objects_within_return_look_m_of_the_last_known_position(
    monkeypatch,
):
    looked = []
    frame = np.zeros((480, 640, 3), np.uint8)
    for look_m in (None, 90.0):
        ctrl = controller() if look_m is None else controller(return_look_m=look_m)
        calls = []
        monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, calls=calls, **k: calls.append(1))
        # 150 m out on the way back, 300 m out, and 80 m out
        for x in (150.0, 300.0, 80.0):
            ctrl._do_return(0.0, state(x, 0.0), frame, PerceptionDebug())
        looked.append(len(calls))
    # the default (160 m) looks at 150 m and 80 m, not 300 m; 90 m only at 80 m
    assert looked == [2, 1]


def test_the_camera_learns_the_glint_at_the_task_site_only_with_glint_learn_task():
    def task_camera(ctrl, frames):
        ctrl.phase, ctrl.phase_start_s = Phase.TASK, 0.0
        ctrl.glint.frames = frames
        return ctrl._do_task(1.0, state(300.0, 0.0), None, PerceptionDebug()).camera_on

    on = controller(glint_learn=True, glint_learn_task=True)
    assert task_camera(on, 0) and task_camera(on, on.glint.min_frames - 1)
    assert not task_camera(on, on.glint.min_frames)  # learned: the camera goes off
    for off in (controller(glint_learn=True), controller(glint_learn=False, glint_learn_task=True)):
        assert not task_camera(off, 0)


def _at_the_datum(ctrl, monkeypatch, frames=40):
    """Fly the return's arrival at the last known position (home), then its local search
    for up to ``frames`` ticks, the UAV at its hold point; returns the commanded positions."""
    monkeypatch.setattr(ctrl, "_look_for_objects", lambda *a, **k: None)
    frame = np.zeros((480, 640, 3), np.uint8)
    ctrl._do_return(100.0, state(0.0, 0.0), None, PerceptionDebug())
    assert ctrl.phase is Phase.LOCAL_SEARCH and ctrl.sites_visited == 1
    holds = []
    for k in range(frames):
        if ctrl.phase is not Phase.LOCAL_SEARCH:
            break
        hold = ctrl._vantage_enu.copy()
        ctrl._do_local_search(101.0 + 0.2 * k, state(*hold), frame, PerceptionDebug())
        holds.append(hold)
    return holds


def _datum_looks(ctrl):
    return [e for e in ctrl._events if e.get("event") == "datum_look"]


def test_at_the_last_known_position_the_sun_side_hidden_by_the_glint_is_looked_at_once(
    monkeypatch,
):
    ctrl = controller()  # 18 deg, sun 50 deg up: the glint starts 4 deg sunward of the nadir
    holds = _at_the_datum(ctrl, monkeypatch)
    (look,) = _datum_looks(ctrl)
    # the cell reaches c/2 (|s_x| + |s_y|) along the sun's axis; 30 m tan(4 deg) of it is clear
    s = np.array([np.sin(np.radians(135.0)), np.cos(np.radians(135.0))])
    hidden = 0.5 * ctrl.grid.cell_m * np.abs(s).sum() - 30.0 * np.tan(np.radians(4.0))
    assert look["hidden_m"] == pytest.approx(hidden, abs=0.01)
    assert look["to_enu_m"] == pytest.approx(list(hidden * s), abs=0.01)
    assert any(np.allclose(h, hidden * s) for h in holds)  # the site's frames are taken there
    assert ctrl.phase is Phase.GLOBAL_SEARCH
    # the next site is an ordinary vantage point: no look there
    _local_search(ctrl, monkeypatch, (25.0, 0.0), 12)
    assert len(_datum_looks(ctrl)) == 1 and ctrl.phase is Phase.GLOBAL_SEARCH


def test_no_datum_look_when_off_in_the_glint_where_little_is_hidden_or_at_other_sites(
    monkeypatch,
):
    cases = {
        "off": controller(datum_glint_look=False),
        "nadir in the glint": controller(26.0),  # hovers beside the point instead
        "glint far off": controller(5.0),  # clear 30 m tan(40 - 10 deg) = 17 m sunward
    }
    for name, ctrl in cases.items():
        _at_the_datum(ctrl, monkeypatch)
        assert not _datum_looks(ctrl), name
        assert ctrl.phase is Phase.GLOBAL_SEARCH, name
    vantage = controller()  # a vantage point of the search, not the last known position
    _local_search(vantage, monkeypatch, (0.0, 0.0), 12)
    assert not _datum_looks(vantage) and vantage.phase is Phase.GLOBAL_SEARCH
