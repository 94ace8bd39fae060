"""What counts as a success, and a campaign's aggregate, on hand-computed lines."""

from __future__ import annotations

import math

import pytest

from saliency_landing.metrics import aggregate, is_success, paired_comparison, paired_times


def _line(index, outcome, landed_on=None, err=None, ttf=None, sites=None, det=(0, 0)):
    return {
        "index": index,
        "outcome": outcome,
        "landed_on": landed_on,
        "landing_error_m": err,
        "time_to_find_s": ttf,
        "sites_visited": sites,
        "detector": {"frames": det[0], "hits": det[1]},
    }


@pytest.mark.parametrize(
    ("outcome", "landed_on", "success"),
    [
        ("landed", "target", True),
        ("landed", "decoy", False),
        ("landed", "water", False),
        ("landed", None, False),
        ("aborted", None, False),
        ("timeout", None, False),
        ("crashed", "target", False),
        ("error", None, False),
    ],
)
def test_only_a_landing_on_the_target_is_a_success(outcome, landed_on, success):
    assert is_success({"outcome": outcome, "landed_on": landed_on}) is success


def test_a_line_without_an_outcome_is_no_success():
    assert is_success({}) is False
    assert is_success({"landed_on": "target"}) is False


def test_aggregate_on_known_inputs():
    lines = [
        _line(0, "landed", "target", 0.2, 100.0, 4, (10, 9)),
        _line(1, "landed", "target", 0.4, 200.0, 6, (10, 10)),
        _line(2, "landed", "target", 1.0, 300.0, 8, (5, 4)),
        _line(3, "landed", "decoy", 40.0, None, 20, (0, 0)),
        _line(4, "landed", "water", 3.0, 1000.0, 12, (5, 0)),
        _line(5, "aborted", None, None, None, 30),
        _line(6, "timeout", None, None, None, 40),
        {"index": 7, "outcome": "error", "error": "RuntimeError: x", "traceback": "..."},
    ]
    got = aggregate(lines, wall_times={0: 1.5, 1: 2.5, 7: 1.0, 99: 100.0})
    assert list(got) == [
        "missions",
        "success_rate",
        "decoy_landings",
        "water_landings",
        "aborted",
        "timeouts",
        "errors",
        "landing_error_m",
        "sites_visited",
        "time_to_find_s",
        "touchdown_speed_mps",
        "detector_rate",
        "wall_time_s",
    ]
    assert got["missions"] == 8
    assert got["success_rate"] == 3 / 8
    assert (got["decoy_landings"], got["water_landings"]) == (1, 1)
    assert (got["aborted"], got["timeouts"], got["errors"]) == (1, 1, 1)
    # target landings only: errors 0.2, 0.4, 1.0 -> median 0.4, p95 = 0.4 + 0.9 * 0.6
    assert got["landing_error_m"]["median"] == pytest.approx(0.4)
    assert got["landing_error_m"]["p95"] == pytest.approx(0.94)
    assert got["landing_error_m"]["max"] == 1.0
    # found missions: 100, 200, 300, 1000 -> median 250, p95 at rank 2.85: 300 + 0.85 * 700
    assert got["time_to_find_s"]["median"] == pytest.approx(250.0)
    assert got["time_to_find_s"]["p95"] == pytest.approx(895.0)
    # missions that ran: 4, 6, 8, 20, 12, 30, 40 -> median 12, p95 at rank 5.7: 30 + 0.7 * 10
    assert got["sites_visited"]["median"] == pytest.approx(12.0)
    assert got["sites_visited"]["p95"] == pytest.approx(37.0)
    # hits / frames over the missions that ran: (9 + 10 + 4 + 0) / (10 + 10 + 5 + 5)
    assert got["detector_rate"] == pytest.approx(23 / 30)
    # wall times of the lines' indices 0, 1 and 7 (index 99 is no line of these)
    assert got["wall_time_s"] == pytest.approx(5.0)


def test_touchdown_speeds_over_every_contact():
    lines = [_line(k, "landed", "target", 0.1, 10.0, 1) for k in range(4)]
    for line, sink in zip(lines, (0.2, 0.4, 0.6, 2.0), strict=True):
        line["touchdown"] = {"impact_speed_mps": sink}
    lines.append(
        {**_line(4, "crashed", "water", None, None, 9), "touchdown": {"impact_speed_mps": 5.0}}
    )
    lines.append(_line(5, "aborted", None, None, None, 3))  # never touched down
    got = aggregate(lines)["touchdown_speed_mps"]
    # 0.2, 0.4, 0.6, 2.0, 5.0: median 0.6; p99 at rank 3.96: 2.0 + 0.96 * 3.0
    assert got["median"] == pytest.approx(0.6)
    assert got["p99"] == pytest.approx(4.88)
    assert got["max"] == 5.0


def test_aggregate_of_nothing_found():
    got = aggregate([_line(0, "timeout"), _line(1, "aborted")])
    assert got["success_rate"] == 0.0
    assert got["time_to_find_s"] == {"median": None, "p95": None}
    assert got["landing_error_m"] == {"median": None, "p95": None, "max": None}
    assert got["detector_rate"] is None
    assert got["wall_time_s"] == 0.0


def test_aggregate_of_no_missions():
    got = aggregate([])
    assert got["missions"] == 0 and got["success_rate"] is None
    assert got["sites_visited"] == {"median": None, "p95": None}


def test_non_finite_values_are_left_out_of_the_statistics():
    lines = [
        _line(0, "landed", "target", 0.5, float("nan"), 3),
        _line(1, "landed", "target", float("inf"), 50.0, 5),
    ]
    got = aggregate(lines)
    assert got["time_to_find_s"]["median"] == 50.0
    assert got["landing_error_m"]["median"] == 0.5


# --------------------------------------------------------------------------- paired comparison


def _timed(index, ttf, outcome="landed", seed=None):
    return {
        "index": index,
        "seed": index if seed is None else seed,
        "outcome": outcome,
        "time_to_find_s": ttf,
    }


def test_paired_times_pair_by_index_and_seed_and_count_never_as_slowest():
    a = [_timed(2, 30.0), _timed(0, 10.0), _timed(1, None), _timed(5, 7.0)]
    b = [_timed(0, 12.0), _timed(1, 20.0), _timed(2, 5.0, outcome="error"), _timed(5, 7.0, seed=9)]
    ta, tb = paired_times(a, b)
    # Mission 5 has another seed under B: not a pair. Ordered by index.
    assert ta.tolist() == [10.0, math.inf, 30.0]
    assert tb.tolist() == [12.0, 20.0, math.inf]


def test_paired_comparison_counts_and_medians_by_hand():
    times_a = [10.0, 20.0, 30.0, 40.0, None]
    times_b = [15.0, 20.0, 25.0, 60.0, 50.0]
    a = [_timed(i, t) for i, t in enumerate(times_a)]
    b = [_timed(i, t) for i, t in enumerate(times_b)]
    r = paired_comparison(a, b)
    assert (r["pairs"], r["both_found"]) == (5, 4)
    assert (r["a_faster"], r["b_faster"], r["tied"]) == (2, 2, 1)
    # Differences over the pairs both found: -5, 0, 5, -20 -> median -2.5.
    assert r["median_difference_s"] == pytest.approx(-2.5)
    # Medians over all pairs, never = slowest: A (10, 20, 30, 40, inf) -> 30; B -> 25.
    assert r["median_ratio"] == pytest.approx(30.0 / 25.0)
    lo, hi = r["median_difference_interval_s"]
    assert -20.0 <= lo <= r["median_difference_s"] <= hi <= 5.0
    assert 0.0 <= r["p_a_faster"] <= 1.0
    assert paired_comparison(a, b) == r  # the bootstrap is seeded


def test_paired_comparison_a_clearly_faster_and_swapped():
    a = [_timed(i, 100.0 + 3 * i) for i in range(40)]
    b = [_timed(i, 1.5 * (100.0 + 3 * i)) for i in range(40)]
    r = paired_comparison(a, b)
    assert (r["a_faster"], r["b_faster"]) == (40, 0)
    assert r["p_a_faster"] == 1.0
    assert r["median_ratio"] == pytest.approx(1 / 1.5)
    lo, hi = r["median_ratio_interval"]
    assert lo == pytest.approx(1 / 1.5) and hi == pytest.approx(1 / 1.5)
    assert r["median_difference_interval_s"][1] < 0
    s = paired_comparison(b, a)
    assert (s["a_faster"], s["p_a_faster"], s["median_ratio"]) == (0, 0.0, pytest.approx(1.5))


def test_paired_comparison_of_nothing_and_of_never_found():
    r = paired_comparison([], [])
    assert r["pairs"] == 0 and r["p_a_faster"] is None and r["median_ratio"] is None
    a = [_timed(i, None) for i in range(3)]
    b = [_timed(i, 50.0) for i in range(3)]
    r = paired_comparison(a, b)
    assert (r["b_faster"], r["both_found"]) == (3, 0)
    assert r["median_difference_s"] is None and r["median_ratio"] is None
    assert r["p_a_faster"] == 0.0
    with pytest.raises(ValueError, match="resamples = 5"):
        paired_comparison(a, b, resamples=5)


def test_paired_comparison_with_missions_neither_found_is_a_tie():
    a = [_timed(0, None), _timed(1, 10.0), _timed(2, 30.0)]
    b = [_timed(0, None), _timed(1, 20.0), _timed(2, 20.0)]
    r = paired_comparison(a, b)
    assert (r["a_faster"], r["b_faster"], r["tied"], r["both_found"]) == (1, 1, 1, 2)
    assert r["median_difference_s"] == pytest.approx(0.0)


def test_paired_times_since_the_search_leave_out_the_phases_before_it():
    phases = {"takeoff_learn": 30.0, "transit": 70.0, "task": 120.0, "return": 60.0}

    def line(i, ttf):
        return {"index": i, "seed": i, "outcome": "landed", "time_to_find_s": ttf,
                "phase_time_s": phases}  # fmt: skip

    a = [line(0, 400.0), line(1, 320.0), line(2, None)]
    b = [line(0, 500.0), line(1, 300.0), line(2, 900.0)]
    ta, tb = paired_times(a, b, since="search")
    assert list(ta) == [180.0, 100.0, math.inf] and list(tb) == [280.0, 80.0, 680.0]
    r = paired_comparison(a, b, since="search")
    assert r["median_ratio"] == pytest.approx(180.0 / 280.0)
    assert paired_comparison(a, b)["median_ratio"] == pytest.approx(400.0 / 500.0)
    with pytest.raises(ValueError, match="since = 'landing'"):
        paired_times(a, b, since="landing")
