"""The companion's state history: the state sample nearest a frame's time."""

from __future__ import annotations

import numpy as np

from saliency_landing.companion import StateHistory
from saliency_landing.interfaces.ports import VehicleState


def _state(t: float) -> VehicleState:
    return VehicleState(t, np.array([t, 0.0, 5.0]), np.zeros(3), 0.0, 0.0, 0.0, 5.0)


def test_the_nearest_sample_to_a_frame_time_is_chosen():
    history = StateHistory(span_s=1.0)
    assert history.nearest(3.0) is None
    for t in (0.0, 0.05, 0.10, 0.15, 0.20):
        history.add(_state(t))
    history.add(_state(0.12))  # older than the newest: not kept
    assert history.nearest(0.07).time_s == 0.05
    assert history.nearest(0.08).time_s == 0.10
    assert history.nearest(-5.0).time_s == 0.0
    assert history.nearest(9.0).time_s == 0.20
    assert history.latest.time_s == 0.20


def test_samples_older_than_the_span_are_dropped():
    history = StateHistory(span_s=0.1)
    for t in (0.0, 0.05, 0.10, 0.15, 0.20):
        history.add(_state(t))
    assert history.nearest(0.0).time_s == 0.10
