"""What the mission tells the global search beyond vantage points (cells flown over,
helipad-like objects seen but not confirmed: positive information, eq. 4; objects the
detector rejected: negative), and how it gets a second look (confirmation hops, retried
inspections)."""

import numpy as np
import pytest
from mission_helpers import BLACK, cruising_state, events, feedback_context, inspecting

from saliency_landing.interfaces.ports import EventKind
from saliency_landing.mission import inspection, looking, motion, sites
from saliency_landing.mission.phases import PerceptionDebug, Phase
from saliency_landing.mission.states.global_search import GlobalSearch
from saliency_landing.mission.states.local_search import LocalSearch
from saliency_landing.mission.states.transit import Return, Task
from saliency_landing.perception.objects import SalientObject

LOOK = looking.look_for_objects  # the real one, while tests stub it in the local search


def test_a_cell_centre_passed_over_at_search_height_counts_as_searched_once():
    ctx = feedback_context()
    cx, cy = ctx.grid.cell_to_enu(17, 15)  # two cells east of home
    looking.overfly(ctx, cruising_state(cx - 8.0, cy))  # too far from the centre
    assert ctx.search.overflights == 0
    looking.overfly(ctx, cruising_state(cx - 4.0, cy + 3.0))
    looking.overfly(ctx, cruising_state(cx, cy))  # the same pass: once
    assert ctx.search.overflights == 1
    assert ctx.search.maps["G_l"][17, 15] == 0.0 and ctx.search.visits == 0
    looking.overfly(ctx, cruising_state(cx, cy, z=15.0))  # below search height (an inspection)
    nx, ny = ctx.grid.cell_to_enu(18, 15)
    looking.overfly(ctx, cruising_state(nx, ny, z=15.0))
    assert ctx.search.overflights == 1


def test_no_overflight_when_the_glint_covers_the_nadir_or_it_is_off():
    for ctx in (feedback_context(26.0), feedback_context(overfly_radius_m=0.0)):
        looking.overfly(ctx, cruising_state(*ctx.grid.cell_to_enu(17, 15)))
        assert ctx.search.overflights == 0


def _see(ctx, monkeypatch, views, object_enu=(60.0, 40.0), box=(300, 220, 40, 40), phi=0.9):
    """Let the mission look once from each UAV position of ``views``, seeing one
    helipad-like object at ``object_enu`` (its box ``box`` in the image, ``phi`` like the
    recalled box)."""
    obj = SalientObject(box, (320.0, 240.0), 1600, 0.8, phi, 0.8, 0.5)
    monkeypatch.setattr(looking, "objects_in_view", lambda ctx, image, alt, debug: [obj])
    monkeypatch.setattr(motion, "ground_point", lambda ctx, st, px, h: np.array(object_enu))
    for k, xy in enumerate(views):
        LOOK(ctx, float(k), cruising_state(*xy), BLACK, PerceptionDebug(), source="en-route")
    return events(ctx, EventKind.SIGHTING)


def test_an_object_seen_clear_but_on_a_short_pass_is_a_sighting_for_the_search(monkeypatch):
    ctx = feedback_context()
    sightings = _see(ctx, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])  # 4 m baseline
    assert len(sightings) == 1 and sightings[0]["enu_m"] == [60.0, 40.0]
    assert ctx.search.sightings_applied == 1
    assert not ctx.book.queue(10.0)  # not confirmed: no inspection from here
    cell = ctx.grid.enu_to_cell(60.0, 40.0)
    assert ctx.search.maps["G_p"][cell] == 1.0


def test_no_sighting_for_a_confirmed_object_an_unclear_one_or_with_sightings_off(monkeypatch):
    confirmed = feedback_context()
    long_pass = [(64.0, 30.0 + 5 * k) for k in range(5)]  # 20 m: confirmed at once
    assert not _see(confirmed, monkeypatch, long_pass) and confirmed.book.queue(10.0)
    cut = feedback_context()  # a box on the image border, unlike the helipad's: never clear
    assert not _see(
        cut, monkeypatch, [(55.0 + k, 40.0) for k in range(5)], box=(0, 220, 40, 40), phi=0.3
    )
    off = feedback_context(search={"sighting_sigma": 0.0})
    assert not _see(off, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
    assert off.search.sightings_applied == 0


def test_no_sighting_in_the_glint(monkeypatch):
    ctx = feedback_context(26.0)  # the object right under the UAV: in the glint
    assert not _see(ctx, monkeypatch, [(60.0 + 0.5 * k, 40.0) for k in range(5)])


@pytest.mark.parametrize("weights", ["paper", "calm"])
def test_the_search_is_told_its_views_are_reliable_unless_the_glint_covers_the_nadir(weights):
    for radius_deg, clear in ((18.0, True), (21.0, True), (22.0, False), (26.0, False)):
        # glint_search_weights = "calm": the calm spiral's weights even in the glint
        reliable = clear or weights == "calm"
        ctx = feedback_context(
            radius_deg, search={"calm_w_a": 0.0001}, glint_search_weights=weights
        )
        assert ctx.nadir_in_glint() is (not clear)
        GlobalSearch().step(ctx, 0.0, cruising_state(0.0, 0.0), None, PerceptionDebug())
        assert ctx.search.reliable_views is reliable
        w_a = ctx.search.weights[3] * 4
        p = ctx.params.search
        assert w_a == pytest.approx(p.calm_w_a if reliable else p.w_a)


def _local_search(ctx, monkeypatch, xy, frames):
    """Run the local search at the vantage point ``xy`` for ``frames`` ticks with a frame,
    the UAV held at its hold point; returns the commanded positions."""
    monkeypatch.setattr(looking, "look_for_objects", lambda *a, **k: None)
    sites.arrive_at_site(ctx, 100.0, np.array(xy, dtype=float), "test")
    out = []
    for k in range(frames):
        if ctx.phase is not Phase.LOCAL_SEARCH:
            break
        hold = ctx.site.vantage_enu.copy()
        cmd = LocalSearch().step(
            ctx, 101.0 + 0.2 * k, cruising_state(*hold), BLACK, PerceptionDebug()
        )
        out.append(cmd.position_enu_m[:2].copy())
    return out


def test_an_object_short_of_its_baseline_gets_one_confirmation_hop_towards_it(monkeypatch):
    ctx = feedback_context(confirm_hop_m=10.0)
    _see(ctx, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])  # seen clear, 4 m baseline
    (track,) = ctx.book.tracks
    track.last_s = 100.5  # seen in this vantage point's frames
    holds = _local_search(ctx, monkeypatch, (50.0, 40.0), 12)
    hops = events(ctx, EventKind.CONFIRM_HOP)
    assert len(hops) == 1 and ctx.log.hops == 1
    assert hops[0]["to_enu_m"] == [60.0, 40.0]  # 10 m from the hover, straight at it
    assert any(np.allclose(h, (60.0, 40.0)) for h in holds)
    assert ctx.phase is Phase.GLOBAL_SEARCH  # three frames at the hop's end, then on


def test_no_confirmation_hop_when_off_stale_over_the_allowance_or_in_the_glint(monkeypatch):
    cases = {
        "off": (feedback_context(confirm_hop_m=0.0), 100.5, 0),
        "stale": (feedback_context(confirm_hop_m=10.0), 80.0, 0),  # not seen at this point
        "allowance": (feedback_context(confirm_hop_m=10.0), 100.5, 3),  # > 2 + 0.25 x 1 site
        "glint": (feedback_context(26.0, confirm_hop_m=10.0), 100.5, 0),  # the nadir in the glint
    }
    for name, (ctx, last_s, hops) in cases.items():
        _see(ctx, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
        ctx.book.tracks[0].last_s = last_s
        ctx.book.tracks[0].clear_observations = 5  # in the glint too: only the gate stops it
        ctx.log.hops = hops
        _local_search(ctx, monkeypatch, (50.0, 40.0), 8)
        assert not events(ctx, EventKind.CONFIRM_HOP), name
        assert ctx.phase is Phase.GLOBAL_SEARCH, name


def test_a_soft_rejection_is_retried_then_holds_and_becomes_a_sighting():
    ctx = feedback_context(soft_retries=1, soft_reject_sighting=True)
    first = inspecting(ctx)
    inspection.finish_inspection(ctx, 210.0, False, "wandered off", soft=True)
    assert not ctx.book.is_rejected(211.0, first.enu_m)  # not yet: once more
    inspection.next_after_rejection(ctx, 215.0, (60.0, 40.0, 30.0))  # after the climb
    assert ctx.inspection.current is not None and ctx.inspection.current.retries == 1
    assert np.array_equal(ctx.inspection.current.enu_m, first.enu_m)
    inspection.finish_inspection(ctx, 230.0, False, "wandered off", soft=True)
    assert ctx.book.is_rejected(231.0, first.enu_m)  # the retry is spent
    assert ctx.search.sightings_applied == 1  # the search should come back later
    assert [e["event"] for e in events(ctx, EventKind.RETRY, EventKind.REJECTED)] == [
        "retry",
        "rejected",
    ]
    rough = feedback_context(26.0, soft_retries=1)  # the glint covers the nadir: no retry
    inspecting(rough)
    inspection.finish_inspection(rough, 210.0, False, "wandered off", soft=True)
    assert rough.book.is_rejected(211.0, (60.0, 40.0)) and rough.inspection.retry is None
    plain = feedback_context(soft_retries=0, soft_reject_sighting=False)  # the rejection is all
    inspecting(plain)
    inspection.finish_inspection(plain, 210.0, False, "wandered off", soft=True)
    assert plain.book.is_rejected(211.0, (60.0, 40.0)) and plain.search.sightings_applied == 0


def test_a_detector_rejection_rules_out_the_objects_sightings():
    ctx = feedback_context(soft_retries=1)
    cell = ctx.grid.enu_to_cell(60.0, 40.0)
    ctx.search.sighting((60.0, 40.0))
    assert ctx.search.maps["G_p"][cell] == 1.0
    inspecting(ctx)
    inspection.finish_inspection(ctx, 210.0, False, "not the helipad", hits=0, frames=25)
    assert ctx.search.maps["G_p"][cell] == 0.0  # ruled out, not retried
    assert ctx.book.is_rejected(211.0, (60.0, 40.0)) and ctx.inspection.retry is None


def test_after_a_detector_rejection_the_objects_cell_is_the_next_vantage_point():
    for ruled_out_cell, expect in ((True, True), (False, False)):
        ctx = feedback_context(search={"search_ruled_out_cell": ruled_out_cell})
        cell = ctx.grid.enu_to_cell(60.0, 40.0)
        ctx.search.sighting((60.0, 40.0))
        inspecting(ctx)
        inspection.finish_inspection(ctx, 210.0, False, "not the helipad", hits=0, frames=25)
        # after the climb: nothing else queued
        inspection.next_after_rejection(ctx, 215.0, (60.0, 40.0, 30.0))
        assert ctx.phase is Phase.GLOBAL_SEARCH
        GlobalSearch().step(ctx, 215.1, cruising_state(60.0, 40.0), None, PerceptionDebug())
        chosen = [e["cell"] for e in events(ctx, EventKind.VANTAGE_POINT)]
        assert (chosen == [list(cell)]) is expect, (ruled_out_cell, chosen)


def test_a_hop_that_cannot_get_there_ends_in_time(monkeypatch):
    ctx = feedback_context(confirm_hop_m=10.0)
    _see(ctx, monkeypatch, [(55.0 + k, 40.0) for k in range(5)])
    ctx.book.tracks[0].last_s = 100.5
    monkeypatch.setattr(looking, "look_for_objects", lambda *a, **k: None)
    sites.arrive_at_site(ctx, 100.0, np.array([50.0, 40.0]), "test")
    stuck = cruising_state(50.0, 40.0)  # held back (a gust): never nearer the hop's end
    local = LocalSearch()
    t = 101.0
    while ctx.site.hop is None or ctx.site.hop.value != "flying":
        local.step(ctx, t, stuck, BLACK, PerceptionDebug())
        t += 0.2
    started = t
    while ctx.phase is Phase.LOCAL_SEARCH and t < started + 60.0:
        local.step(ctx, t, stuck, BLACK, PerceptionDebug())
        t += 0.2
    assert ctx.phase is Phase.GLOBAL_SEARCH
    assert 11.0 <= t - started <= 13.0  # 5 s + 3 x 10 m / 5 m/s, then three frames


def test_the_return_looks_for_objects_within_return_look_m_of_the_last_known_position(
    monkeypatch,
):
    looked = []
    for look_m in (None, 90.0):
        ctx = feedback_context() if look_m is None else feedback_context(return_look_m=look_m)
        calls = []
        monkeypatch.setattr(
            looking, "look_for_objects", lambda *a, calls=calls, **k: calls.append(1)
        )
        # 150 m out on the way back, 300 m out, and 80 m out
        for x in (150.0, 300.0, 80.0):
            Return().step(ctx, 0.0, cruising_state(x, 0.0), BLACK, PerceptionDebug())
        looked.append(len(calls))
    # the default (160 m) looks at 150 m and 80 m, not 300 m; 90 m only at 80 m
    assert looked == [2, 1]


def test_the_camera_learns_the_glint_at_the_task_site_only_with_glint_learn_task():
    def task_camera(ctx, frames):
        ctx.phase, ctx.phase_start_s = Phase.TASK, 0.0
        ctx.glint.frames = frames
        return Task().step(ctx, 1.0, cruising_state(300.0, 0.0), None, PerceptionDebug()).camera_on

    on = feedback_context(glint_learn=True, glint_learn_task=True)
    assert task_camera(on, 0) and task_camera(on, on.glint.min_frames - 1)
    assert not task_camera(on, on.glint.min_frames)  # learned: the camera goes off
    for off in (
        feedback_context(glint_learn=True),
        feedback_context(glint_learn=False, glint_learn_task=True),
    ):
        assert not task_camera(off, 0)


def _at_the_datum(ctx, monkeypatch, frames=40):
    """Fly the return's arrival at the last known position (home), then its local search
    for up to ``frames`` ticks, the UAV at its hold point; returns the commanded positions."""
    monkeypatch.setattr(looking, "look_for_objects", lambda *a, **k: None)
    Return().step(ctx, 100.0, cruising_state(0.0, 0.0), None, PerceptionDebug())
    assert ctx.phase is Phase.LOCAL_SEARCH and ctx.log.sites_visited == 1
    holds = []
    for k in range(frames):
        if ctx.phase is not Phase.LOCAL_SEARCH:
            break
        hold = ctx.site.vantage_enu.copy()
        LocalSearch().step(ctx, 101.0 + 0.2 * k, cruising_state(*hold), BLACK, PerceptionDebug())
        holds.append(hold)
    return holds


def test_at_the_last_known_position_the_sun_side_hidden_by_the_glint_is_looked_at_once(
    monkeypatch,
):
    ctx = feedback_context()  # 18 deg, sun 50 deg up: the glint starts 4 deg sunward of the nadir
    holds = _at_the_datum(ctx, monkeypatch)
    (look,) = events(ctx, EventKind.DATUM_LOOK)
    # the cell reaches c/2 (|s_x| + |s_y|) along the sun's axis; 30 m tan(4 deg) of it is clear
    s = np.array([np.sin(np.radians(135.0)), np.cos(np.radians(135.0))])
    hidden = 0.5 * ctx.grid.cell_m * np.abs(s).sum() - 30.0 * np.tan(np.radians(4.0))
    assert look["hidden_m"] == pytest.approx(hidden, abs=0.01)
    assert look["to_enu_m"] == pytest.approx(list(hidden * s), abs=0.01)
    assert any(np.allclose(h, hidden * s) for h in holds)  # the site's frames are taken there
    assert ctx.phase is Phase.GLOBAL_SEARCH
    # the next site is an ordinary vantage point: no look there
    _local_search(ctx, monkeypatch, (25.0, 0.0), 12)
    assert len(events(ctx, EventKind.DATUM_LOOK)) == 1 and ctx.phase is Phase.GLOBAL_SEARCH


def test_no_datum_look_when_off_in_the_glint_where_little_is_hidden_or_at_other_sites(
    monkeypatch,
):
    cases = {
        "off": feedback_context(datum_glint_look=False),
        "nadir in the glint": feedback_context(26.0),  # hovers beside the point instead
        "glint far off": feedback_context(5.0),  # clear 30 m tan(40 - 10 deg) = 17 m sunward
    }
    for name, ctx in cases.items():
        _at_the_datum(ctx, monkeypatch)
        assert not events(ctx, EventKind.DATUM_LOOK), name
        assert ctx.phase is Phase.GLOBAL_SEARCH, name
    vantage = feedback_context()  # a vantage point of the search, not the last known position
    _local_search(vantage, monkeypatch, (0.0, 0.0), 12)
    assert not events(vantage, EventKind.DATUM_LOOK) and vantage.phase is Phase.GLOBAL_SEARCH
