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
