"""The drift prior of the global search (``prior = "drift"``): G_p from a drift model, the
looks' negative information, the footprint's probability of detection."""

import dataclasses
import math

import numpy as np
import pytest

from saliency_landing.config import SearchParams
from saliency_landing.errors import ConfigError
from saliency_landing.geo import GridSpec
from saliency_landing.search import DriftModel, Fix, Forecast, GlobalSearch, Route
from saliency_landing.search.prior import (
    DriftAware,
    DriftPrior,
    footprint_detection,
    footprint_extent_m,
)
from saliency_landing.search.utility import fusion_weights

GRID = GridSpec(30, 30, 25.0)


def drift_search(seed: int = 0, **params) -> GlobalSearch:
    p = SearchParams(cell_m=25.0, prior="drift", **params)
    return GlobalSearch(GRID, p, rng=np.random.default_rng(seed))


def peak(search: GlobalSearch) -> tuple[int, int]:
    gp = search.maps["G_p"]
    return tuple(int(v) for v in np.unravel_index(np.argmax(gp), gp.shape))


def test_a_footprint_of_one_cell_detects_there_alone_at_the_hit_rate():
    pod = footprint_detection(GRID, GRID.cell_to_enu(17, 12), extent_m=(25.0, 25.0), hit_rate=0.9)
    assert pod[17, 12] == pytest.approx(0.9)
    assert np.count_nonzero(pod > 1e-12) == 1


def test_the_footprint_overlap_is_the_covered_fraction_of_each_cell():
    # 33 m east x 25 m north at a cell centre: 4 m into each east-west neighbour
    pod = footprint_detection(GRID, GRID.cell_to_enu(15, 15), extent_m=(33.0, 25.0), hit_rate=1.0)
    assert pod[15, 15] == pytest.approx(1.0)
    assert pod[14, 15] == pytest.approx(4 / 25) and pod[16, 15] == pytest.approx(4 / 25)
    assert pod[15, 16] == pytest.approx(0.0)
    assert pod.sum() * 25.0**2 == pytest.approx(33.0 * 25.0)


def test_the_footprint_extent_turns_with_the_image_top():
    assert footprint_extent_m(33.0, 25.0, 0.0) == pytest.approx((25.0, 33.0))
    assert footprint_extent_m(33.0, 25.0, math.pi / 2) == pytest.approx((33.0, 25.0))


def test_bad_footprints_name_the_value():
    with pytest.raises(ValueError, match=r"extent_m = \(0.0, 25.0\): must be two finite"):
        footprint_detection(GRID, (0, 0), extent_m=(0.0, 25.0), hit_rate=1.0)
    with pytest.raises(ValueError, match=r"hit_rate = 1.5: must be a probability"):
        footprint_detection(GRID, (0, 0), extent_m=(25.0, 25.0), hit_rate=1.5)
    with pytest.raises(ValueError, match=r"north_m = -1.0: must be a finite length > 0"):
        drift_search().set_footprint(25.0, -1.0)


def test_g_p_follows_the_reported_velocity_to_the_present():
    s = drift_search()
    # 0.5 m/s east for 200 s since the report: 100 m, four cells east of (0, 0)
    s.report((0.0, 0.0), velocity_enu_mps=(0.5, 0.0), age_s=200.0)
    assert peak(s) == (19, 15)
    assert s.maps["G_p"].max() == pytest.approx(1.0)
    for _ in range(100):  # 50 s more: 25 m, one cell further
        s.step(0.5, uav_enu_m=(0.0, 0.0))
    assert peak(s) == (20, 15)


def test_g_p_is_where_the_uav_meets_a_shared_route():
    s = drift_search()
    s.report((0.0, 0.0), age_s=0.0)
    # north 100 m, then east: after 250 s at 0.8 m/s, 200 m along it: (100, 100)
    route = Route(((0.0, 0.0), (0.0, 100.0), (300.0, 100.0)), 0.8, speed_sigma=0.05)
    assert s.share(route=route)
    for _ in range(500):
        s.step(0.5, uav_enu_m=(0.0, 0.0))
    assert s.prior.model.mode == "route"
    # the UAV at home, 5 m/s, meets it at x = 100 + 0.8 t, |(x, 100)| = 5 t: x = 125.7 m
    t = 0.0
    for _ in range(20):
        t = math.hypot(100.0 + 0.8 * t, 100.0) / 5.0
    assert 100.0 + 0.8 * t == pytest.approx(125.7, abs=0.05)
    assert peak(s) == GRID.enu_to_cell(100.0 + 0.8 * t, 100.0) == (20, 19)


def test_the_uav_chasing_or_meeting_the_asv_flies_to_where_they_meet():
    p = SearchParams(cell_m=25.0, prior="drift")
    prior = DriftPrior(GRID, p, rng=np.random.default_rng(0))
    prior.report(np.zeros(2), (1.0, 0.0), 0.0)  # 1 m/s east, just reported at home
    now = prior.model.probability_map(0.0, GRID)
    assert np.unravel_index(np.argmax(now), now.shape) == (15, 15)
    # from 300 m west, chasing at 5 m/s: x = 1 t = -300 + 5 t, met at 75 m (cell 18)
    behind = prior.arrival_map(0.0, (-300.0, 0.0), speed_mps=5.0, dwell_s=20.0)
    # from 300 m east, head-on: x = t = 300 - 5 t, met at 50 m (cell 17)
    ahead = prior.arrival_map(0.0, (300.0, 0.0), speed_mps=5.0, dwell_s=20.0)
    assert np.unravel_index(np.argmax(behind), GRID.shape) == (18, 15)
    assert np.unravel_index(np.argmax(ahead), GRID.shape) == (17, 15)
    assert behind.max() == ahead.max() == 1.0


def test_a_look_is_weighed_by_its_flight_and_dwell():
    p = SearchParams(cell_m=25.0, prior="drift")
    prior = DriftPrior(GRID, p, rng=np.random.default_rng(0))
    prior.report(np.zeros(2), (0.0, 0.0), -600.0)  # +-0.1 m/s for 600 s: a cloud of cells
    uav = (200.0, 100.0)
    long, short = (prior.arrival_map(0.0, uav, speed_mps=5.0, dwell_s=d) for d in (200.0, 20.0))
    x, y = GRID.cell_centres()
    flight = np.hypot(x - uav[0], y - uav[1]) / 5.0
    seen = long > 1e-3
    assert seen.sum() > 9
    # the same meetings, divided by (flight + dwell): short / long ~ (flight + 200) / (flight + 20)
    ratio = short[seen] / long[seen] * (flight[seen] + 20.0) / (flight[seen] + 200.0)
    assert ratio == pytest.approx(np.full(ratio.shape, ratio[0]), rel=1e-9)


def test_sharing_again_what_is_known_changes_nothing_and_a_new_plan_keeps_the_looks():
    forecast = Forecast(current_mps=(0.25, 0.0), current_sigma_mps=0.02, wind_sigma_mps=0.0)
    seen = {}
    for look in (False, True):
        s = drift_search()
        s.report((0.0, 0.0), age_s=200.0)
        s.set_reliable_views(True)
        s.share(forecast=forecast)
        model = s.prior.model
        assert s.share(forecast=forecast) and s.prior.model is model
        if look:  # 0.25 m/s east for 200 s: the cloud's cell (17, 15), seen clear
            s.visit(GRID.cell_to_enu(17, 15))
        s.share(forecast=dataclasses.replace(forecast, current_sigma_mps=0.03))
        assert s.prior.model is not model
        seen[look] = s.prior.model.probability_map(s.elapsed_s, GRID)[17, 15]
    p, h = seen[False], SearchParams().detection_hit_rate  # the same particles: Bayes, exactly
    assert p > 0.5 and seen[True] == pytest.approx(p * (1 - h) / (1 - p * h), rel=1e-9)


def test_a_forecast_is_preferred_to_one_velocity_sample():
    s = drift_search()
    s.report((0.0, 0.0), velocity_enu_mps=(0.0, 0.5), age_s=0.0)
    s.share(forecast=Forecast(current_mps=(0.25, 0.0), current_sigma_mps=0.01, wind_sigma_mps=0))
    for _ in range(400):  # 200 s at 0.25 m/s east
        s.step(0.5, uav_enu_m=(0.0, 0.0))
    assert s.prior.model.mode == "adrift" and peak(s) == (17, 15)


def test_a_look_that_finds_nothing_lowers_its_cell_by_the_hit_rate():
    s = drift_search(prior_max_drift_m=10.0)  # the position alone: a small disk round it
    s.report((0.0, 0.0), age_s=600.0)
    s.set_reliable_views(True)  # clear of the glint
    before = s.prior.model.probability_map(s.elapsed_s, GRID)[15, 15]
    assert before > 0.5
    s.visit(GRID.cell_to_enu(15, 15))
    after = s.prior.model.probability_map(s.elapsed_s, GRID)
    # Bayes: p' = p (1 - h) / (1 - p h)
    h = s.params.detection_hit_rate
    assert after[15, 15] == pytest.approx(before * (1 - h) / (1 - before * h))
    assert s.maps["G_l"][15, 15] == 0.0  # kept for the sighted-cell rule, not in eq. (1)


def test_in_the_glint_a_look_removes_less():
    seen = {}
    for reliable in (True, False):
        s = drift_search(prior_max_drift_m=10.0)
        s.report((0.0, 0.0), age_s=600.0)
        s.set_reliable_views(reliable)
        p = s.prior.model.probability_map(s.elapsed_s, GRID)[15, 15]
        removed = s.prior.look(s.elapsed_s, (0.0, 0.0), glint=not reliable)
        seen[reliable] = removed / p
    h, g = SearchParams().detection_hit_rate, SearchParams().glint_detection_factor
    assert seen[True] == pytest.approx(h) and seen[False] == pytest.approx(h * g)


def test_the_lowered_weights_move_with_the_particles():
    s = drift_search()
    # 0.25 +- 0.1 m/s east, 200 s ago: the cloud round (50, 0) m, cell (17, 15)
    s.report((0.0, 0.0), velocity_enu_mps=(0.25, 0.0), age_s=200.0)
    s.set_reliable_views(True)
    assert peak(s) == (17, 15)
    s.visit(GRID.cell_to_enu(17, 15))  # looked at and clear
    assert peak(s) != (17, 15)
    for _ in range(200):  # 100 s on: the particles at x = 75 m were all in cell 17 then
        s.step(0.5, uav_enu_m=(0.0, 0.0))
    pm = s.prior.model.probability_map(s.elapsed_s, GRID)
    fix = Fix(-200.0, (0.0, 0.0), velocity_mps=(0.25, 0.0))
    fresh = DriftModel(fix, particles=16000, seed=1).probability_map(s.elapsed_s, GRID)
    assert pm[18, 15] < 0.2 * fresh[18, 15]


def test_the_drift_prior_drops_g_l_from_eq_1_and_the_paper_keeps_it():
    w_paper, _ = fusion_weights(SearchParams(), False)
    w_drift, _ = fusion_weights(SearchParams(prior="drift"), False)
    assert w_paper[2] == pytest.approx(0.4 / 4) and w_drift[2] == 0.0
    assert w_drift[[0, 1, 3]] == pytest.approx(w_paper[[0, 1, 3]])


def test_the_paper_prior_takes_no_plan():
    s = GlobalSearch(GRID, SearchParams(cell_m=25.0, prior="paper"), rng=np.random.default_rng(0))
    assert s.prior is None
    assert not s.share(forecast=Forecast())
    assert isinstance(s, DriftAware)


def test_same_seed_same_maps():
    maps = []
    for _ in range(2):
        s = drift_search(seed=4)
        s.report((30.0, 10.0), velocity_enu_mps=(0.1, 0.2), age_s=50.0)
        s.visit((30.0, 10.0))
        maps.append(s.maps["G_p"])
    assert np.array_equal(*maps)


def test_bad_inputs_name_the_value():
    with pytest.raises(ValueError, match=r"age_s = -1.0: must be a finite number >= 0"):
        drift_search().report((0.0, 0.0), age_s=-1.0)
    with pytest.raises(ValueError, match=r"route = 3: must be a Route or None"):
        drift_search().share(route=3)
    with pytest.raises(ConfigError, match=r'prior = \'drift\': needs pulse = "impulse"'):
        SearchParams(prior="drift", pulse="euler", report_memory="decay")


def test_an_isotropic_drift_stops_within_max_drift_any_distance_alike():
    model = DriftModel(
        Fix(0.0, (0.0, 0.0), position_sigma_m=0.0),
        max_speed_mps=1.0,
        max_drift_m=100.0,
        diffusion_m2_s=0.0,
        particles=20000,
        seed=3,
    )
    r = np.hypot(*model.positions(10_000.0).T)  # long after every particle has stopped
    assert r.max() <= 100.0 + 1e-9
    assert np.median(r) == pytest.approx(50.0, rel=0.03)  # uniform in distance
    with pytest.raises(ValueError, match=r"max_drift_m = 0: must be a number > 0"):
        DriftModel(Fix(0.0, (0.0, 0.0)), max_drift_m=0)


def _fly(s: GlobalSearch, reports, plan=None) -> list[tuple[int, int]]:
    """Reports, then 12 vantage points flown and looked at (visit), G_p at each: the cells."""
    for xy, v, age in reports:
        s.report(xy, velocity_enu_mps=v, age_s=age)
    if plan is not None:
        s.share(forecast=plan)
    cells = []
    for _ in range(12):
        vp = s.next_vantage_point()
        cells.append(vp.cell)
        for _ in range(40):
            s.step(0.5, uav_enu_m=vp.enu_m)
        s.visit(vp.enu_m)
    return cells


def auto_and(prior: str, seed: int = 7):
    return [
        GlobalSearch(GRID, SearchParams(cell_m=25.0, prior=p), rng=np.random.default_rng(seed))
        for p in ("auto", prior)
    ]


def test_auto_with_the_position_alone_is_the_paper_bit_for_bit():
    # takeoff reports of an ASV at rest: its speed is the velocity's noise (0.05 m/s per axis)
    reports = [((3.0, -2.0), (0.04, -0.06), 0.0), ((40.0, 20.0), None, 30.0)]
    auto, paper = auto_and("paper")
    assert _fly(auto, reports) == _fly(paper, reports)
    assert auto.prior is None
    for name in ("G_p", "G_l", "Psi"):
        assert np.array_equal(auto.maps[name], paper.maps[name])
    assert np.array_equal(auto.weights, paper.weights)


def test_auto_takes_the_drift_model_from_a_meaningful_speed():
    p = SearchParams().prior_auto_min_speed_mps
    for speed, drift in ((0.9 * p, False), (1.1 * p, True)):
        auto, _ = auto_and("paper")
        auto.report((0.0, 0.0), velocity_enu_mps=(0.0, speed), age_s=100.0)
        assert (auto.prior is not None) == drift
        assert (auto.weights[2] == 0.0) == drift  # G_l out of eq. (1) with the drift model
    assert auto.prior.model.mode == "dead-reckoning"


def test_auto_with_a_shared_forecast_flies_as_the_drift_prior():
    reports = [((10.0, 5.0), None, 300.0)]
    plan = Forecast(current_mps=(0.2, 0.1), wind_mps=(4.0, 0.0))
    auto, drift = auto_and("drift")
    assert _fly(auto, reports, plan) == _fly(drift, reports, plan)
    assert auto.prior.model.mode == "adrift"
    assert np.array_equal(auto.maps["G_p"], drift.maps["G_p"])


def test_auto_starts_the_drift_model_from_the_looks_made_before():
    auto, drift = auto_and("drift")
    _, unseen = auto_and("drift")
    for s in (auto, drift, unseen):
        s.report((0.0, 0.0), age_s=200.0)
        s.set_reliable_views(True)
    for s in (auto, drift):  # 0.25 m/s east for 200 s: the cloud's cell, seen clear
        s.visit(GRID.cell_to_enu(17, 15))
    assert auto.prior is None and auto.share(route=None, forecast=None) is False
    plan = Forecast(current_mps=(0.25, 0.0), current_sigma_mps=0.02, wind_sigma_mps=0.0)
    pm = {}
    for name, s in (("auto", auto), ("drift", drift), ("unseen", unseen)):
        assert s.share(forecast=plan)
        pm[name] = s.prior.model.probability_map(s.elapsed_s, GRID)
    assert np.array_equal(pm["auto"], pm["drift"])
    p, h = pm["unseen"][17, 15], SearchParams().detection_hit_rate
    assert p > 0.5 and pm["auto"][17, 15] == pytest.approx(p * (1 - h) / (1 - p * h), rel=1e-9)


def test_auto_with_euler_pulses_stays_the_paper_prior():
    params = SearchParams(cell_m=25.0, prior="auto", pulse="euler", report_memory="decay")
    s = GlobalSearch(GRID, params, rng=np.random.default_rng(0))
    assert not s.share(forecast=Forecast())
    s.report((0.0, 0.0), velocity_enu_mps=(1.0, 0.0))
    assert s.prior is None


def _adrift_west(**params) -> GlobalSearch:
    """Adrift at 0.25 m/s west for 200 s since the report: the ASV is 50 m west of it."""
    s = drift_search(**params)
    s.report((0.0, 0.0), velocity_enu_mps=None, age_s=0.0)
    s.share(forecast=Forecast(current_mps=(-0.25, 0.0), current_sigma_mps=0.02, wind_sigma_mps=0))
    for _ in range(400):
        s.step(0.5, uav_enu_m=(0.0, 0.0))
    return s


def test_a_sighting_where_the_asv_cannot_have_drifted_does_not_count():
    s = _adrift_west()
    before = s.maps["G_p"].copy()
    assert not s.sighting((150.0, 50.0))  # six cells upstream: no particle is near
    assert s.sightings_unsupported == 1 and s.sightings_applied == 0
    np.testing.assert_array_equal(s.maps["G_p"], before)
    assert s.sighting((-50.0, 0.0))  # where the current has taken it
    assert s.sightings_applied == 1 and s.maps["G_p"][13, 15] == pytest.approx(1.0)


def test_with_support_zero_or_the_paper_prior_every_sighting_counts():
    assert _adrift_west(prior_sighting_support=0.0).sighting((150.0, 50.0))
    paper = GlobalSearch(GRID, SearchParams(cell_m=25.0), rng=np.random.default_rng(0))
    paper.report((0.0, 0.0), age_s=0.0)
    assert paper.sighting((150.0, 50.0)) and paper.sightings_unsupported == 0


def test_support_counts_the_particles_whatever_the_looks_found():
    s = _adrift_west()
    near = s.prior.support(s.elapsed_s, (-50.0, 0.0), 50.0)
    assert near > 0.9  # the cloud is some 10 m wide about 50 m west
    for _ in range(5):  # looks there find nothing: the weights fall, the particles stay
        s.prior.look(s.elapsed_s, (-50.0, 0.0), glint=False)
    assert s.prior.support(s.elapsed_s, (-50.0, 0.0), 50.0) == near
    assert s.prior.support(s.elapsed_s, (150.0, 50.0), 50.0) == 0.0


def test_the_return_flies_to_where_the_drift_model_expects_the_asv():
    s = _adrift_west()
    # where the UAV, waiting at (0, 0), meets the ASV: 50 m west, in the cell centred there
    np.testing.assert_allclose(s.return_point(), [-50.0, 0.0], atol=3.0)
    s.share(forecast=Forecast(current_mps=(-0.3, 0.0), current_sigma_mps=0.02, wind_sigma_mps=0))
    # 60 m west by now, met at 60 x 5 / (5 - 0.3) = 63.8 m: not a cell's centre
    np.testing.assert_allclose(s.return_point(), [-63.8, 0.0], atol=2.0)
    p = SearchParams(cell_m=25.0, prior="paper")
    paper = GlobalSearch(GRID, p, rng=np.random.default_rng(0))
    paper.report((0.0, 0.0), velocity_enu_mps=(0.25, 0.0), age_s=0.0)
    assert paper.return_point() is None  # the paper's return: the last known position
