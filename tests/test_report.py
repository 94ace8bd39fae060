"""Campaign figures and the statistics they plot."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from saliency_landing import report


@pytest.fixture(autouse=True)
def _matplotlib_home(tmp_path, monkeypatch):
    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "mpl"))
    monkeypatch.setenv("MPLBACKEND", "Agg")


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_empirical_cdf_drops_missing_values_and_can_level_off():
    x, y = report.empirical_cdf([30.0, None, 10.0, float("inf"), 20.0])
    np.testing.assert_array_equal(x, [10.0, 20.0, 30.0])
    np.testing.assert_allclose(y, [1 / 3, 2 / 3, 1.0])
    x, y = report.empirical_cdf([30.0, None, 10.0, 20.0], total=4)
    np.testing.assert_allclose(y, [0.25, 0.5, 0.75])  # one mission in four never found it
    with pytest.raises(ValueError, match=r"^total = 2: must be >= the 3 finite values$"):
        report.empirical_cdf([1.0, 2.0, 3.0], total=2)


def test_wilson_interval_reference_values():
    lo, hi = report.wilson_interval(8, 10)
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    lo, hi = report.wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    assert report.wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match=r"successes, n = \(5, 3\)"):
        report.wilson_interval(5, 3)


def test_wilson_interval_always_holds_the_rate():
    # 6/6, 21/21, 0/11 ...: rounding once put a bound 1e-16 past the rate, and the
    # success-rate figure's error bars (rate - low, high - rate) then failed to draw.
    for n in range(1, 120):
        for k in range(n + 1):
            lo, hi = report.wilson_interval(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert report.wilson_interval(6, 6)[1] == 1.0 and report.wilson_interval(0, 11)[0] == 0.0


def test_success_rate_figure_with_bins_all_won_or_all_lost(tmp_path):
    lines = [
        {"variation": {"sea_state": s}, "outcome": "landed", "landed_on": "target"}
        for s in [0] * 6 + [1] * 21
    ]
    lines += [{"variation": {"sea_state": 2}, "outcome": "aborted", "landed_on": None}] * 11
    path = report.success_rate_figure(
        lines,
        tmp_path / "s.png",
        key=lambda ln: ln["variation"]["sea_state"],
        xlabel="sea state",
        bins=None,
    )
    assert path is not None and path.stat().st_size > 0


def test_success_by_bin_counts_each_mission_once():
    values = [10.0, 35.0, 40.0, 60.0, 119.9, 120.0, 150.0]
    ok = [True, False, True, True, False, True, True]
    bins = report.success_by_bin(values, ok, [0, 40, 80, 120])
    assert [(b.low, b.high, b.missions, b.successes) for b in bins] == [
        (0.0, 40.0, 2, 1),
        (40.0, 80.0, 2, 2),
        (80.0, 120.0, 2, 1),  # 120 belongs to the last bin, 150 to none
    ]
    assert [b.rate for b in bins] == [0.5, 1.0, 0.5]
    with pytest.raises(ValueError, match=r"^edges = \[0, 0\]: must be >= 2 increasing values$"):
        report.success_by_bin([1.0], [True], [0, 0])


def test_success_by_value_and_variation_keys():
    groups = report.success_by_value([2, 0, 2, 1, 2], [True, True, False, False, True])
    assert [(g.low, g.missions, g.successes) for g in groups] == [
        (0.0, 1, 1),
        (1.0, 1, 0),
        (2.0, 3, 2),
    ]
    line = {"variation": {"target_drift_m": 73.2, "wind_mean_mps": [3.0, -4.0], "sea_state": 2}}
    assert report.drift_m(line) == 73.2
    assert report.wind_speed_mps(line) == 5.0
    assert report.wind_speed_mps({"variation": {"wind_mean_mps": -2.5}}) == 2.5
    assert report.sea_state(line) == 2
    assert report.drift_m({"variation": {}}) is None


def _lines(n, *, wind=True):
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        ok = rng.random() < 0.8
        variation = {"target_drift_m": float(rng.uniform(30, 120)), "sea_state": int(i % 4)}
        if wind:
            variation["wind_mean_mps"] = [float(rng.uniform(-4, 4)), float(rng.uniform(-4, 4))]
        out.append(
            {
                "index": i,
                "outcome": "landed" if ok else "timeout",
                "landed_on": "target" if ok else None,
                "landing_error_m": float(rng.uniform(0, 0.5)) if ok else None,
                "time_to_find_s": float(rng.uniform(50, 900)) if ok else None,
                "variation": variation,
            }
        )
    return out


def test_campaign_figures_are_written_for_the_drawn_variations(tmp_path):
    written = report.campaign_figures(_lines(40), tmp_path / "a")
    assert [p.name for p in written] == [
        "landing_error_cdf.png",
        "time_to_find_cdf.png",
        "success_by_drift.png",
        "success_by_wind.png",
        "success_by_sea_state.png",
    ]
    assert all(png_size(p) == (640, 400) for p in written)
    # a campaign whose scenario does not randomise the wind gets no wind figure
    names = [p.name for p in report.campaign_figures(_lines(10, wind=False), tmp_path / "b")]
    assert "success_by_wind.png" not in names and "success_by_drift.png" in names


def test_figures_of_campaigns_where_nothing_succeeded(tmp_path):
    lines = [{"index": 0, "outcome": "error"}, {"index": 1, "outcome": "timeout"}]
    written = report.campaign_figures(lines, tmp_path)
    assert [p.name for p in written] == ["landing_error_cdf.png", "time_to_find_cdf.png"]
    path = report.compare_cdf_figure({"hover": lines, "utility": _lines(5)}, tmp_path / "c.png")
    assert png_size(path) == (640, 400)
