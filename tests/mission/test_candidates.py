import numpy as np
import pytest

from saliency_landing.mission.candidates import CandidateBook


def _fly(book, object_of_uav, *, frames=20, speed=5.0, dt=0.1, value=0.6, start=(0.0, 0.0)):
    """The UAV flies east; ``object_of_uav(uav)`` gives where the object appears on the surface."""
    for k in range(frames):
        uav = np.array([start[0] + speed * dt * k, start[1]])
        book.observe(k * dt, object_of_uav(uav), value, uav, "en-route")


def test_a_world_fixed_object_seen_from_a_moving_uav_is_confirmed():
    rng = np.random.default_rng(0)
    book = CandidateBook()
    _fly(book, lambda uav: np.array([30.0, 10.0]) + rng.normal(0, 0.5, 2))
    queue = book.queue(2.0)
    assert len(queue) == 1
    np.testing.assert_allclose(queue[0].enu_m, [30.0, 10.0], atol=0.6)
    assert queue[0].observations == 20


def test_a_camera_fixed_artefact_is_never_confirmed():
    # sun glint sits at a fixed offset from the camera: it moves with the UAV
    book = CandidateBook()
    _fly(book, lambda uav: uav + np.array([8.0, -5.0]))
    assert book.queue(2.0) == []


def test_a_hovering_uav_cannot_confirm_anything():
    book = CandidateBook()
    _fly(book, lambda uav: np.array([30.0, 10.0]), speed=0.0)
    assert book.queue(2.0) == []  # no baseline: a camera-fixed artefact would look the same


def test_rejected_positions_are_skipped_until_forgotten():
    book = CandidateBook(reject_radius_m=6.0, reject_memory_s=100.0)
    book.reject(0.0, (30.0, 10.0))
    assert book.observe(1.0, (33.0, 12.0), 0.7, (0.0, 0.0), "site") is None
    assert book.is_rejected(99.0, (33.0, 12.0))
    assert not book.is_rejected(101.0, (33.0, 12.0))
    assert not book.is_rejected(50.0, (40.0, 10.0))


def test_a_soft_rejection_is_forgotten_sooner():
    book = CandidateBook(reject_radius_m=6.0, reject_memory_s=600.0)
    book.reject(0.0, (30.0, 10.0), memory_s=60.0)  # not re-found: maybe a missed frame
    book.reject(0.0, (-30.0, 10.0))  # the detector's decision
    assert book.is_rejected(59.0, (30.0, 10.0)) and not book.is_rejected(61.0, (30.0, 10.0))
    assert book.is_rejected(599.0, (-30.0, 10.0))
    with pytest.raises(ValueError, match="memory_s must be a finite number >= 0, got -1"):
        book.reject(0.0, (0.0, 0.0), memory_s=-1)


def test_queue_is_best_value_first_and_take_removes():
    book = CandidateBook()
    _fly(book, lambda uav: np.array([30.0, 10.0]), value=0.5)
    _fly(book, lambda uav: np.array([-20.0, 40.0]), value=0.9)
    queue = book.queue(2.0)
    assert [round(float(c.value), 2) for c in queue] == [0.9, 0.5]
    book.take(queue[0])
    assert [round(float(c.value), 2) for c in book.queue(2.0)] == [0.5]


@pytest.mark.parametrize(
    ("name", "kwargs"),
    [("merge_radius_m", {"merge_radius_m": -1.0}), ("min_observations", {"min_observations": 0})],
)
def test_bad_settings_name_the_argument(name, kwargs):
    with pytest.raises(ValueError, match=name):
        CandidateBook(**kwargs)


def test_persistence_counts_frames_that_saw_a_track_over_frames_that_had_it_in_view():
    book = CandidateBook()
    for k in range(10):
        book.new_frame()
        if k % 2 == 0 or k == 1:  # seen in frames 0, 1, 2, 4, 6, 8
            book.observe(float(k), (10.0, 0.0), 0.6, (float(k), 0.0), "site")
            # a second object on the same track in the same frame is still one frame
            book.observe(float(k), (10.5, 0.0), 0.6, (float(k), 0.0), "site")
        book.mark_in_view(lambda enu: np.ones(len(enu), bool))
    (track,) = book.tracks
    assert track.frames_seen == 6 and track.frames_in_view == 10
    assert track.persistence == pytest.approx(0.6)
    assert book.queue(10.0)[0].persistence == pytest.approx(0.6)


def test_only_clear_views_confirm_a_track():
    book = CandidateBook(min_observations=3, min_baseline_m=4.0)
    for k in range(6):  # seen from 0..10 m, but always cut by the image border
        book.observe(float(k), (10.0, 0.0), 0.6, (2.0 * k, 0.0), "site", clear=False)
    assert book.queue(6.0) == []
    for k in range(3):
        book.observe(6.0 + k, (10.0, 0.0), 0.6, (10.0 - 2.0 * k, 0.0), "site")
    assert len(book.queue(9.0)) == 1


def test_a_track_seen_well_from_one_place_waits_for_a_later_baseline():
    book = CandidateBook(min_baseline_m=10.0, track_timeout_s=15.0, track_memory_s=600.0)
    for k in range(5):  # a hover: clear views, no baseline
        book.observe(float(k), (10.0, 0.0), 0.6, (0.0, 0.0), "site")
    book.observe(4.0, (40.0, 0.0), 0.6, (0.0, 0.0), "site")  # one glimpse elsewhere
    book.expire(100.0)
    assert [tuple(tr.enu_m) for tr in book.tracks] == [(10.0, 0.0)]
    for k in range(3):  # the second pass, 12 m away
        book.observe(200.0 + k, (10.0, 0.0), 0.6, (12.0, 0.0), "site")
    assert len(book.queue(203.0)) == 1
    book.expire(900.0)
    assert book.tracks  # confirmed tracks stay


def test_a_strong_track_confirms_without_clear_views_only_when_asked_and_persistent():
    def seen(book, frames, every=1):
        for k in range(frames):
            book.new_frame()
            if k % every == 0:
                book.observe(0.1 * k, (10.0, 0.0), 0.6, (0.5 * k, 0.0), "site", clear=False)
            book.mark_in_view(lambda enu: np.ones(len(enu), bool))

    off = CandidateBook(min_observations=3, min_baseline_m=4.0)
    seen(off, 40)
    assert off.queue(4.0) == []  # the default: no clear view, no candidate
    strong = CandidateBook(min_observations=3, min_baseline_m=4.0, strong_observations=30)
    seen(strong, 29)
    assert strong.queue(3.0) == []  # not yet enough frames
    seen(strong, 2)
    assert len(strong.queue(3.2)) == 1
    flicker = CandidateBook(min_observations=3, min_baseline_m=4.0, strong_observations=30)
    seen(flicker, 120, every=2)  # 60 frames, but in only half of those with it in view
    assert flicker.queue(12.0) == []


def _watch_boat(
    book, *, velocity, frames=60, dt=0.1, noise=0.4, seed=0, uav_speed=1.0, t0=0.0, at=(20.0, 10.0)
):
    """A UAV drifting east at ``uav_speed`` watches a boat under way at ``velocity``."""
    rng = np.random.default_rng(seed)
    v = np.asarray(velocity, dtype=float)
    for k in range(frames):
        t = t0 + k * dt
        uav = np.array([uav_speed * t, 0.0])
        boat = np.asarray(at, dtype=float) + v * t
        book.observe(t, boat + rng.normal(0, noise, 2), 0.7, uav, "site")


def test_a_boat_under_way_is_one_moving_track_and_its_candidate_leads_it():
    book = CandidateBook(max_speed_mps=3.0)
    _watch_boat(book, velocity=(0.0, 0.8), frames=150)  # 15 s: 12 m, four merge radii
    assert len(book.tracks) == 1
    (c,) = book.queue(15.0)
    np.testing.assert_allclose(c.velocity_mps, [0.0, 0.8], atol=0.1)
    # where it is when last seen, and where it will be 20 s later
    np.testing.assert_allclose(c.enu_m, [20.0, 10.0 + 0.8 * 14.9], atol=0.5)
    np.testing.assert_allclose(c.at(34.9), [20.0, 10.0 + 0.8 * 34.9], atol=1.5)
    assert np.allclose(c.at(14.9 + 1000.0), c.at(14.9 + 120.0))  # extrapolated 120 s at most


def test_without_motion_tracking_the_same_boat_breaks_into_tracks_left_behind():
    book = CandidateBook()  # max_speed_mps = 0: every object held still, as before
    _watch_boat(book, velocity=(0.0, 0.8), frames=150)
    assert len(book.tracks) >= 2
    assert all(tr.velocity_mps is None for tr in book.tracks)


def test_still_objects_and_camera_fixed_artefacts_do_not_move():
    book = CandidateBook(max_speed_mps=3.0)
    _watch_boat(book, velocity=(0.0, 0.0), frames=150, noise=0.5)
    (tr,) = book.tracks
    assert tr.velocity_mps is None  # the noise's fit explains little of its scatter
    # glint moving with a UAV at 1 m/s: a speed a boat could have, but the UAV's own
    book = CandidateBook(max_speed_mps=3.0)
    for k in range(100):
        uav = np.array([0.1 * k, 0.0])
        book.observe(0.1 * k, uav + np.array([6.0, -4.0]), 0.7, uav, "site")
    assert all(tr.velocity_mps is None for tr in book.tracks)
    assert book.queue(10.0) == []


def test_a_course_faster_than_a_boat_is_not_motion():
    book = CandidateBook(max_speed_mps=3.0, merge_radius_m=50.0)
    _watch_boat(book, velocity=(6.0, 0.0), frames=40, uav_speed=0.0)
    assert all(tr.velocity_mps is None for tr in book.tracks)


def test_take_removes_the_moving_track_behind_the_candidate():
    book = CandidateBook(max_speed_mps=3.0)
    _watch_boat(book, velocity=(0.5, 0.0), frames=100)
    _watch_boat(book, velocity=(0.0, 0.0), frames=100, seed=1, t0=0.05, at=(-20.0, 30.0))
    queue = book.queue(10.0)
    assert len(queue) == 2
    moving = next(c for c in queue if c.velocity_mps is not None)
    book.take(moving)
    assert [tr.velocity_mps for tr in book.tracks] == [None]


@pytest.mark.parametrize("name", ["max_speed_mps", "min_speed_mps", "min_motion_span_s"])
def test_bad_motion_settings_name_the_argument(name):
    with pytest.raises(ValueError, match=name):
        CandidateBook(**{name: float("nan")})
