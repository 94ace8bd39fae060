"""Faults: GPS glitches, gust spikes, windows, frame drops and corruption at their rates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saliency_landing.sim.faults import FaultInjector, FrameFault, corrupt_frame
from saliency_landing.sim.scenario import Faults


def injector(faults: Faults, seed=0, **kw) -> FaultInjector:
    ss = np.random.SeedSequence(seed).spawn(3)
    rngs = [np.random.default_rng(s) for s in ss]
    return FaultInjector(faults, rngs[0], frame_rngs={"down": rngs[1], "up": rngs[2]}, **kw)


def test_gps_glitch_jumps_by_its_size_for_its_duration():
    f = injector(Faults(gps_glitch_at_s=(10.0, 50.0), gps_glitch_m=6.0, gps_glitch_duration_s=5.0))
    assert f.gps_glitch_offset(9.99) == (0.0, 0.0)
    first = f.gps_glitch_offset(10.0)
    assert math.hypot(*first) == pytest.approx(6.0)
    assert f.gps_glitch_offset(14.99) == first
    assert f.gps_glitch_offset(15.0) == (0.0, 0.0)
    second = f.gps_glitch_offset(52.0)
    assert math.hypot(*second) == pytest.approx(6.0)
    assert second != first  # independent random directions


def test_gust_spike_is_a_one_minus_cosine_pulse():
    f = injector(Faults(gust_spike_at_s=(20.0,), gust_spike_mps=8.0), gust_spike_duration_s=4.0)
    assert f.gust_spike(19.9) == (0.0, 0.0) and f.gust_spike(24.0) == (0.0, 0.0)
    assert math.hypot(*f.gust_spike(22.0)) == pytest.approx(8.0)
    assert math.hypot(*f.gust_spike(21.0)) == pytest.approx(4.0)
    d1, d2 = f.gust_spike(21.0), f.gust_spike(22.0)
    assert d1[0] * d2[1] - d1[1] * d2[0] == pytest.approx(0.0, abs=1e-12)  # one direction


def test_blackout_and_occlusion_windows():
    f = injector(Faults(blackout=((5.0, 8.0),), marker_occlusion=((1.0, 2.0), (3.0, 4.0))))
    assert [f.in_blackout(t) for t in (4.9, 5.0, 7.9, 8.0)] == [False, True, True, False]
    assert [f.marker_occluded(t) for t in (0.5, 1.5, 2.5, 3.5, 4.5)] == [
        False,
        True,
        False,
        True,
        False,
    ]


def test_frame_faults_happen_at_the_configured_rates():
    f = injector(Faults(frame_drop_rate=0.1, frame_corrupt_rate=0.3), seed=5)
    n = 20000
    kinds = [f.frame_fault("down", (480, 640, 3)) for _ in range(n)]
    counts = {
        k: sum(1 for x in kinds if x is not None and x.kind == k)
        for k in ("dropped", "black", "saturated", "torn")
    }
    clean = sum(1 for x in kinds if x is None)

    def near(count, p):
        return abs(count - n * p) <= 4 * math.sqrt(n * p * (1 - p))

    assert near(counts["dropped"], 0.1)
    assert near(clean, 0.6)
    for k in ("black", "saturated", "torn"):
        assert near(counts[k], 0.1)
    torn = [x for x in kinds if x is not None and x.kind == "torn"]
    assert all(1 <= x.tear_row < 480 and 1 <= x.tear_shift_px <= 320 for x in torn)


def test_no_faults_means_clean_frames():
    f = injector(Faults())
    frame = np.full((4, 5, 3), 7, np.uint8)
    for _ in range(100):
        out, fault = f.apply_frame_faults("down", frame)
        assert fault is None and out is frame


def test_corruptions():
    rng = np.random.default_rng(1)
    frame = rng.integers(0, 60, size=(48, 64, 3), dtype=np.uint8)
    frame[0, 0] = 128
    assert corrupt_frame(frame, FrameFault("dropped")) is None
    assert not corrupt_frame(frame, FrameFault("black")).any()
    sat = corrupt_frame(frame, FrameFault("saturated"))
    assert sat[0, 0].tolist() == [255, 255, 255]
    assert np.array_equal(sat.astype(int), np.minimum(frame.astype(int) * 4 + 60, 255))
    torn = corrupt_frame(frame, FrameFault("torn", tear_row=20, tear_shift_px=9))
    assert np.array_equal(torn[:20], frame[:20])
    assert np.array_equal(torn[20:, 9:], frame[20:, :-9])
    assert torn.dtype == np.uint8 and frame[0, 0, 0] == 128  # input untouched


def test_cameras_draw_from_independent_streams():
    faults = Faults(frame_drop_rate=0.5)
    a, b = injector(faults, seed=2), injector(faults, seed=2)
    for _ in range(50):
        a.frame_fault("up", (10, 10, 3))  # extra up-camera frames in run a
    da = [a.frame_fault("down", (10, 10, 3)) for _ in range(100)]
    db = [b.frame_fault("down", (10, 10, 3)) for _ in range(100)]
    assert [x and x.kind for x in da] == [x and x.kind for x in db]


def test_unknown_camera_is_named():
    with pytest.raises(ValueError, match=r"camera = 'side': no frame Generator"):
        injector(Faults()).frame_fault("side", (1, 1, 3))
