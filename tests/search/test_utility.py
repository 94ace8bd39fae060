import copy
import itertools
import math
import pickle

import numpy as np
import pytest

from saliency_landing.config import SearchParams
from saliency_landing.errors import ConfigError
from saliency_landing.geo import GridSpec, LocalFrame
from saliency_landing.search import GlobalSearch, VantagePoint, rollout
from saliency_landing.search.utility import fusion_weights

GRID = GridSpec()  # the paper's 30 x 30 cells of 30 m, home at cell (15, 15)
HOME = GRID.home_cell
#: tau = 0.2 s, kappa/phi for one Euler step, reports decaying as in eq. (4)
LITERAL = SearchParams(tau_s=0.2, pulse="euler", report_memory="decay")
DECAY = SearchParams(report_memory="decay")  # eq. (4) as written: the reports' G_p decays
#: eq. (4)-(5) as written, with one tau (720 s), and sightings through G_p alone
EQ45 = SearchParams(report_memory="decay", visit_tau_s=0.0, search_sighted_cell=False)
CALM = SearchParams(calm_w_a=0.0001, calm_proximity_sigma=2.0)  # calm weights, G_v 2 cells
#: the paper's search throughout: no calm weights, no sightings or ruling out
PAPER = SearchParams(calm_w_a=0.03, calm_proximity_sigma=0.0, sighting_sigma=0.0)


def _search(params=None, seed=0, grid=GRID, frame=None):
    return GlobalSearch(grid, params, rng=np.random.default_rng(seed), frame=frame)


def _enu(cell):
    return np.array(GRID.cell_to_enu(*cell))


def _cheb(a, b):
    return max(abs(a[0] - b[0]), abs(a[1] - b[1]))


# ------------------------------------------------------------------------- eq. (3)-(6) analytically


def test_initial_maps():
    s = _search()
    maps = s.maps
    assert set(maps) == {"G_v", "G_a", "G_p", "G_l", "Psi"}
    assert np.all(maps["G_p"] == 0.0) and np.all(maps["G_l"] == 1.0)
    assert maps["G_v"][HOME] == 1.0  # the UAV takes off from home
    assert np.all((maps["G_a"] >= 0) & (maps["G_a"] < 1))
    assert s.last_known_cell == HOME


def test_proximity_is_a_gaussian_around_the_uav():
    s = _search()
    s.step(0.1, uav_enu_m=(45.0, -30.0, 30.0))  # cell coordinates (16.5, 14), z ignored
    assert s.uav_cell == (16.5, 14.0)
    gv = s.maps["G_v"]
    two_s2 = 2 * 6.0**2
    assert gv[16, 14] == pytest.approx(math.exp(-0.25 / two_s2), rel=1e-12)
    assert gv[17, 14] == gv[16, 14]  # symmetric about x = 16.5
    assert gv[20, 10] == pytest.approx(math.exp(-(3.5**2 + 4**2) / two_s2), rel=1e-12)


def test_the_proximity_kernel_can_be_narrower_than_the_report_kernel():
    s = _search(SearchParams(proximity_sigma=2.0, report_memory="decay"))
    s.report(_enu(HOME))
    s.step(0.1, uav_enu_m=_enu((18, 15)))
    gv, gp = s.maps["G_v"], s.maps["G_p"]
    assert gv[18, 17] == pytest.approx(math.exp(-4 / (2 * 2.0**2)), rel=1e-12)
    assert gv[19, 16] == pytest.approx(math.exp(-2 / (2 * 2.0**2)), rel=1e-12)
    r = 0.1 / 720.0
    assert gp[15, 17] == pytest.approx((1 - r) * math.exp(-4 / (2 * 6.0**2)), rel=1e-12)
    # 0 means sigma_v, as in eq. (3)
    t = _search(SearchParams(proximity_sigma=0.0))
    t.step(0.1, uav_enu_m=_enu((18, 15)))
    assert t.maps["G_v"][18, 17] == pytest.approx(math.exp(-4 / (2 * 6.0**2)), rel=1e-12)


def test_reliable_views_switch_to_the_calm_weights_and_back():
    p = CALM  # the paper's weights; calm: w_a 1e-4, G_v 2 cells wide
    s = _search(p, seed=2)
    s.step(0.1, uav_enu_m=_enu((18, 15)))
    paper = s.maps
    assert paper["G_v"][18, 17] == pytest.approx(math.exp(-4 / (2 * 6.0**2)), rel=1e-12)
    s.set_reliable_views(True)
    calm = s.maps
    assert calm["G_v"][18, 17] == pytest.approx(math.exp(-4 / (2 * 2.0**2)), rel=1e-12)
    w = np.array([p.w_v, p.w_p, p.w_l + p.w_a - p.calm_w_a, p.calm_w_a]) / 4
    expect = sum(wk * calm[k] for wk, k in zip(w, ("G_v", "G_p", "G_l", "G_a"), strict=True))
    np.testing.assert_allclose(calm["Psi"], expect, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(calm["G_a"], paper["G_a"])  # the same draws
    s.set_reliable_views(False)
    np.testing.assert_array_equal(s.maps["Psi"], paper["Psi"])
    # calm_w_a above w_a is capped at w_a; calm = configured keeps the paper's search
    same = _search(PAPER, seed=2)
    same.step(0.1, uav_enu_m=_enu((18, 15)))
    same.set_reliable_views(True)
    np.testing.assert_array_equal(same.maps["Psi"], paper["Psi"])


def test_fusion_weights_are_eq1_over_k_and_the_calm_weights_move_w_a_to_w_l():
    p = SearchParams(calm_w_a=0.01, calm_proximity_sigma=2.0, proximity_sigma=0.0)
    w, inv = fusion_weights(p, reliable_views=False)
    np.testing.assert_array_equal(w, np.array([p.w_v, p.w_p, p.w_l, p.w_a]) / 4)
    assert inv == 1 / (2 * p.sigma_v**2)  # proximity_sigma = 0: sigma_v (eq. 3)
    w, inv = fusion_weights(p, reliable_views=True)
    np.testing.assert_allclose(w * 4, [p.w_v, p.w_p, p.w_l + p.w_a - 0.01, 0.01], rtol=1e-15)
    assert w.sum() == pytest.approx(0.25, rel=1e-15) and inv == 1 / (2 * 2.0**2)
    s = _search(p)
    s.set_reliable_views(True)
    np.testing.assert_array_equal(s.weights, w)


def test_calm_search_spirals_out_in_one_cell_hops_without_holes():
    s = _search(CALM, seed=1)
    s.set_reliable_views(True)
    s.report((0.0, 0.0))
    run = rollout(s, start_enu_m=(0.0, 0.0), n_sites=25, dwell_s=2.0)
    cells = run.cells
    steps = [math.dist(a, b) for a, b in itertools.pairwise(cells)]
    assert np.mean(steps) < 1.2 and max(steps) <= 2.0  # mostly 1-cell hops, never a jump
    assert _near_home(2.0) <= set(cells)  # the 13 cells within 2 of home, and no repeats
    assert len(set(cells)) == len(cells)


@pytest.mark.parametrize("pulse", ["impulse", "euler"])
def test_position_memory_decays_with_tau(pulse):
    tau, dt = (720.0, 0.1) if pulse == "impulse" else (0.2, 0.002)
    r = dt / tau
    s = _search(SearchParams(tau_s=tau, pulse=pulse, report_memory="decay"))
    d = (20, 9)
    assert s.report(_enu(d)) is True
    uav = _enu((0, 0))
    s.step(dt, uav_enu_m=uav)
    # kappa = 1 acts at once (impulse) or as one Euler step towards the kernel (euler).
    peak = (1 - r) if pulse == "impulse" else r
    gp = s.maps["G_p"]
    assert gp[d] == pytest.approx(peak, rel=1e-12)
    kernel = math.exp(-(3**2 + 4**2) / (2 * 6.0**2))
    assert gp[23, 13] == pytest.approx(peak * kernel, rel=1e-12)
    for _ in range(10):
        s.step(dt, uav_enu_m=uav)
    assert s.maps["G_p"][d] == pytest.approx(peak * (1 - r) ** 10, rel=1e-12)
    # The Euler steps approximate exp(-t / tau): one tau later, 1/e of the peak.
    k = round(tau / dt)
    for _ in range(k - 10):
        s.step(dt, uav_enu_m=uav)
    assert s.maps["G_p"][d] / peak == pytest.approx(math.exp(-1), rel=0.01)


def test_a_sighting_raises_g_p_with_its_own_narrow_kernel_and_keeps_the_last_known_cell():
    s = _search(SearchParams(sighting_sigma=1.5))
    assert s.report(_enu(HOME)) is True
    d = (18, 11)
    assert s.sighting(_enu(d)) is True
    gp = s.maps["G_p"]
    assert gp[d] == 1.0
    # Two cells off the sighting: the max of its kernel (sigma 1.5) and home's (sigma_v 6).
    near = math.exp(-4 / (2 * 1.5**2))
    home = math.exp(-((18 - 15) ** 2 + (13 - 15) ** 2) / (2 * 6.0**2))
    assert gp[18, 13] == pytest.approx(max(near, home), rel=1e-12)
    assert s.last_known_cell == HOME and s.sightings_applied == 1 and s.reports_applied == 1
    # Five minutes later, over home's neighbour (17, 15): the sighting two cells north of
    # it is the next vantage point, though cells nearer home and the UAV are unsearched.
    t = _search(SearchParams(sighting_sigma=1.0), seed=4)
    t.report(_enu(HOME))
    uav = _enu((17, 15))
    for _ in range(3000):
        t.step(0.1, uav_enu_m=uav)
    t.visit(_enu(HOME))
    t.visit(uav)
    assert t.next_vantage_point().cell != (17, 17)
    t.sighting(_enu((17, 17)))
    assert t.next_vantage_point().cell == (17, 17)
    # Once searched, it drops like any visited cell.
    t.visit(_enu((17, 17)))
    assert t.next_vantage_point().cell != (17, 17)


def test_sightings_off_or_outside_the_grid_leave_the_maps_alone():
    off = _search(SearchParams(sighting_sigma=0.0))
    before = off.maps["G_p"].copy()
    assert off.sighting(_enu((3, 4))) is False
    np.testing.assert_array_equal(off.maps["G_p"], before)
    on = _search(SearchParams(sighting_sigma=1.0))
    assert on.sighting((0.0, 5000.0)) is False and on.sightings_applied == 0
    assert _search(PAPER).sighting(_enu((3, 4))) is False
    assert _search().sighting(_enu((3, 4))) is True  # on by default
    with pytest.raises(ConfigError, match="sighting_sigma"):
        SearchParams(sighting_sigma=-1.0)


def test_an_overflown_cell_drops_like_a_visited_one_and_is_counted_apart():
    a, b = _search(seed=3), _search(seed=3)
    c = (12, 19)
    assert a.overfly(_enu(c)) is True and b.visit(_enu(c)) is True
    assert a.maps["G_l"][c] == 0.0
    for _ in range(50):
        a.step(0.1, uav_enu_m=_enu(c))
        b.step(0.1, uav_enu_m=_enu(c))
    np.testing.assert_array_equal(a.maps["G_l"], b.maps["G_l"])
    assert a.next_vantage_point().cell == b.next_vantage_point().cell
    assert (a.overflights, a.visits) == (1, 0) and (b.overflights, b.visits) == (0, 1)
    assert a.overfly((0.0, -466.0)) is False and a.overflights == 1  # outside the grid


@pytest.mark.parametrize("pulse", ["impulse", "euler"])
def test_visited_cell_drops_then_recovers_with_tau(pulse):
    tau, dt = (720.0, 0.1) if pulse == "impulse" else (0.2, 0.002)
    r = dt / tau
    s = _search(SearchParams(tau_s=tau, pulse=pulse, report_memory="decay", visit_tau_s=0.0))
    c = (7, 22)
    assert s.visit(_enu(c)) is True
    if pulse == "impulse":
        assert s.maps["G_l"][c] == 0.0  # the drop is immediate
    s.step(dt, uav_enu_m=_enu(c))
    after = s.maps["G_l"]
    low = r if pulse == "impulse" else 1 - r  # 0 -> r, or 1 -> 1 - r under phi = 1
    assert after[c] == pytest.approx(low, rel=1e-12)
    assert np.all(np.delete(after.ravel(), c[0] * 30 + c[1]) == 1.0)  # no other cell moves
    for _ in range(10):
        s.step(dt, uav_enu_m=_enu(c))
    # 1 - G_l shrinks by (1 - dt/tau) per step: recovery towards 1.
    assert 1 - s.maps["G_l"][c] == pytest.approx((1 - low) * (1 - r) ** 10, rel=1e-9)
    for _ in range(round(tau / dt) - 10):
        s.step(dt, uav_enu_m=_enu(c))
    assert (1 - s.maps["G_l"][c]) / (1 - low) == pytest.approx(math.exp(-1), rel=0.01)


def test_reports_combine_by_maximum():
    s = _search(DECAY)
    s.report(_enu((10, 10)))
    s.step(360.0, uav_enu_m=(0.0, 0.0))  # half a tau in one (stable) Euler step
    s.report(_enu((14, 10)))
    gp = s.maps["G_p"]
    assert gp[10, 10] == pytest.approx(max(0.5, math.exp(-16 / 72)), rel=1e-12)
    assert gp[14, 10] == 1.0
    assert s.last_known_cell == (14, 10)


def test_utility_is_eq1_and_the_vantage_point_its_argmax():
    frame = LocalFrame(38.6606, -9.2034)
    s = _search(frame=frame)
    s.report(_enu((3, 4)))
    s.visit(_enu((3, 4)))
    s.step(0.1, uav_enu_m=(100.0, 50.0))
    maps = s.maps
    p = s.params
    expected = (
        p.w_v * maps["G_v"] + p.w_p * maps["G_p"] + p.w_l * maps["G_l"] + p.w_a * maps["G_a"]
    ) / 4
    np.testing.assert_allclose(maps["Psi"], expected, rtol=1e-12, atol=0)
    vp = s.next_vantage_point()
    assert isinstance(vp, VantagePoint)
    assert vp.cell == np.unravel_index(np.argmax(expected), expected.shape)
    assert vp.utility == pytest.approx(expected.max(), rel=1e-12)
    assert np.array_equal(vp.enu_m, _enu(vp.cell))
    lat, lon = frame.enu_to_latlon(*vp.enu_m)
    assert (vp.lat_deg, vp.lon_deg) == pytest.approx((lat, lon), abs=1e-12)
    assert math.isnan(_search().next_vantage_point().lat_deg)  # no frame, no lat/lon


# --------------------------------------------------------------------------- behaviour (defaults)


def _noise_radius(w_attract, level, w_noise=0.03, sigma=6.0):
    """Cells r within which G_a can still beat a Gaussian peak of height ``level``:
    w_attract level (1 - exp(-r^2 / 2 sigma^2)) < w_noise."""
    return sigma * math.sqrt(-2 * math.log(1 - w_noise / (w_attract * level)))


def test_report_draws_the_next_vantage_point_to_its_cell_while_remembered():
    d = (20, 24)
    uav = _enu((2, 2))  # far from d: G_v is ~1e-5 there
    # Without G_a the argmax is exactly the reported cell.
    exact = _search(SearchParams(w_v=0.1, w_p=0.5, w_l=0.4, w_a=0.0))
    exact.step(0.1, uav_enu_m=uav)
    exact.report(_enu(d))
    assert exact.next_vantage_point().cell == d
    for seed in range(10):
        s = _search(DECAY, seed=seed)
        s.step(0.1, uav_enu_m=uav)
        s.report(_enu(d))
        assert _cheb(s.next_vantage_point().cell, d) <= 1  # that cell or a neighbour
        for _ in range(360):  # half a tau later: G_p(d) = 0.61, still the strongest pull
            s.step(1.0, uav_enu_m=uav)
        level = s.maps["G_p"][d]
        assert level == pytest.approx(math.exp(-0.5), rel=1e-3)
        assert math.dist(s.next_vantage_point().cell, d) < _noise_radius(0.47, level)
        # Forgotten after 5 tau: the proximity to the UAV wins instead.
        for _ in range(5 * 720 - 360):
            s.step(1.0, uav_enu_m=uav)
        assert math.dist(s.next_vantage_point().cell, (2, 2)) < _noise_radius(0.1, 1.0) + 0.1


def _search_from_home(params=None, seed=0, n_sites=40, dwell_s=20.0, dt_s=0.1):
    s = _search(params, seed)
    s.report((0.0, 0.0))  # the last report: the helipad at home, at takeoff
    return s, rollout(s, start_enu_m=(0.0, 0.0), n_sites=n_sites, dwell_s=dwell_s, dt_s=dt_s)


def _near_home(radius):
    return {
        (i, j) for i in range(GRID.n) for j in range(GRID.m) if math.dist((i, j), HOME) <= radius
    }


@pytest.mark.parametrize("seed", range(4))
def test_search_spreads_outward_from_the_last_known_position(seed):
    _, run = _search_from_home(EQ45, seed=seed)
    cells = run.cells
    dist = [math.dist(c, HOME) for c in cells]
    assert dist[0] < _noise_radius(0.47, 0.99)  # at (or next to) the last known position
    assert len(set(cells)) == len(cells)  # no cell visited twice in 40 sites (20 min)
    assert np.mean(dist[30:]) > np.mean(dist[10:20]) > np.mean(dist[:10])  # outward
    assert _near_home(2.0) <= set(cells)  # every cell within 2 cells of it was searched
    steps = [_cheb(a, b) for a, b in itertools.pairwise(cells)]
    assert np.median(steps) == 1  # from neighbour to neighbour: a spiral, not jumps


def test_forgetting_lets_the_search_come_back():
    s = _search(EQ45)
    s.report((0.0, 0.0))
    here = _enu(HOME)
    s.visit(here)
    s.step(0.1, uav_enu_m=here)
    assert s.next_vantage_point().cell != HOME  # just searched: avoided
    for _ in range(5 * 720):  # 5 tau later G_l is back to 0.993 and G_p to 0.007 ...
        s.step(1.0, uav_enu_m=here)
    s.report((0.0, 0.0))  # ... and a new report there brings the UAV back
    assert s.maps["G_l"][HOME] > 0.99
    assert math.dist(s.next_vantage_point().cell, HOME) < _noise_radius(0.47, 1.0)


def test_the_literal_reading_does_not_spread_outward():
    # tau = 0.2 s with kappa/phi acting for one 0.1 s step: visits and reports are
    # forgotten within a second, so the search random-walks around the UAV.
    for seed in range(4):
        _, paper = _search_from_home(EQ45, seed=seed)
        _, literal = _search_from_home(LITERAL, seed=seed)
        assert len(set(paper.cells)) == 40
        assert len(set(literal.cells)) < 35  # it comes back to cells it has just searched
        assert len(_near_home(2.0) & set(literal.cells)) < 10  # of the 13 it should cover


# --------------------------------------------------------------------------- determinism


def test_same_seed_same_vantage_points():
    _, a = _search_from_home(seed=7, n_sites=25)
    _, b = _search_from_home(seed=7, n_sites=25)
    assert a.cells == b.cells and a.arrival_times_s == b.arrival_times_s
    _, c = _search_from_home(seed=8, n_sites=25)
    assert c.cells != a.cells


def test_a_copied_or_pickled_search_continues_identically():
    original = _search(seed=5)
    original.report(_enu((18, 12)))
    for k in range(20):
        original.step(0.1, uav_enu_m=(1.0 * k, 0.0))
    clones = [copy.deepcopy(original), pickle.loads(pickle.dumps(original))]
    for search in [original, *clones]:
        search.visit(_enu((18, 12)))
        search.step(0.1, uav_enu_m=(30.0, 0.0))
    want = original.maps
    for clone in clones:
        assert clone.next_vantage_point().cell == original.next_vantage_point().cell
        for key in want:
            assert np.array_equal(clone.maps[key], want[key])
        assert clone.maps["G_l"][18, 12] < 1e-3  # the visit reached the clone's own maps


def test_different_seeds_differ_only_through_g_a():
    a, b = _search(seed=1), _search(seed=2)
    for s in (a, b):  # the same scripted inputs
        s.report(_enu((12, 17)))
        for k in range(30):
            s.step(0.1, uav_enu_m=(3.0 * k, -2.0 * k))
        s.visit(_enu((13, 17)))
        s.step(0.1, uav_enu_m=(90.0, -60.0))
    ma, mb = a.maps, b.maps
    for key in ("G_v", "G_p", "G_l"):
        assert np.array_equal(ma[key], mb[key])
    assert not np.array_equal(ma["G_a"], mb["G_a"])
    np.testing.assert_allclose(
        ma["Psi"] - mb["Psi"], 0.03 / 4 * (ma["G_a"] - mb["G_a"]), rtol=0, atol=1e-15
    )
    no_noise = SearchParams(w_v=0.1, w_p=0.5, w_l=0.4, w_a=0.0)
    _, x = _search_from_home(no_noise, seed=1, n_sites=15)
    _, y = _search_from_home(no_noise, seed=2, n_sites=15)
    assert x.cells == y.cells


# --------------------------------------------------------------------------- inputs


def test_reports_and_visits_outside_the_grid_are_ignored_and_counted():
    s = _search()
    before = s.maps
    assert s.report((2000.0, 0.0)) is False
    assert s.visit((0.0, -466.0)) is False
    assert s.reports_ignored == 1 and s.reports_applied == 0 and s.visits == 0
    after = s.maps
    for key in before:
        assert np.array_equal(before[key], after[key])
    assert s.last_known_cell == HOME
    s.step(0.1, uav_enu_m=(5000.0, 0.0))  # the UAV itself may be outside: no clamping
    assert s.uav_cell == (15 + 5000.0 / 30, 15.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda s: s.step(720.0, uav_enu_m=(0, 0)),
            "dt_s = 720.0: must be < tau_s = 720.0 for stable Euler steps",
        ),
        (lambda s: s.step(0.0, uav_enu_m=(0, 0)), "dt_s = 0.0: must be a finite number > 0"),
        (lambda s: s.step(-0.1, uav_enu_m=(0, 0)), "dt_s = -0.1: must be a finite number > 0"),
        (lambda s: s.step(math.nan, uav_enu_m=(0, 0)), "dt_s = nan: must be a finite number > 0"),
        (lambda s: s.step("0.1", uav_enu_m=(0, 0)), "dt_s = '0.1': must be a number of seconds"),
        (
            lambda s: s.step(0.1, uav_enu_m=(math.nan, 0.0)),
            "uav_enu_m must be finite, got (nan, 0.0)",
        ),
        (
            lambda s: s.step(0.1, uav_enu_m=(1.0,)),
            "uav_enu_m must have 2 or 3 components (x, y[, z]), got (1.0,)",
        ),
        (lambda s: s.report((0.0, math.inf)), "enu_m must be finite, got (0.0, inf)"),
        (lambda s: s.visit([math.nan, 1.0]), "enu_m must be finite, got [nan, 1.0]"),
        (lambda s: s.report("here"), "enu_m must be an ENU position (x, y) in metres, got 'here'"),
    ],
)
def test_bad_inputs_name_the_argument_and_value(call, message):
    s = _search()
    with pytest.raises(ValueError) as info:
        call(s)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("build", "error", "message"),
    [
        (lambda: SearchParams(w_v=0.2), ConfigError, "w_v + w_p + w_l + w_a = 1.1: must sum to 1"),
        (lambda: SearchParams(sigma_v=-1.0), ConfigError, "sigma_v = -1.0: must be > 0"),
        (lambda: SearchParams(tau_s=-5.0), ConfigError, "tau_s = -5.0: must be > 0"),
        (lambda: GridSpec(0, 30), ValueError, "n must be an integer >= 1, got 0"),
        (
            lambda: GlobalSearch(GRID, rng=0),
            ValueError,
            "rng must be a numpy.random.Generator, got 0",
        ),
        (
            lambda: GlobalSearch(GridSpec(10, 10), SearchParams(), rng=np.random.default_rng()),
            ValueError,
            "grid shape (10, 10) does not match params grid_n x grid_m = 30 x 30",
        ),
        (
            lambda: GlobalSearch(GRID, SearchParams(cell_m=25.0), rng=np.random.default_rng()),
            ValueError,
            "grid cell_m = 30.0 does not match params cell_m = 25.0",
        ),
        (
            lambda: GlobalSearch(GRID, rng=np.random.default_rng(), frame=(38.0, -9.0)),
            ValueError,
            "frame must be a LocalFrame or None, got (38.0, -9.0)",
        ),
    ],
)
def test_bad_parameters_name_the_parameter_and_value(build, error, message):
    with pytest.raises(error) as info:
        build()
    assert str(info.value).startswith(message)


# --------------------------------------------------------------------------- negative information


def test_ruling_out_an_object_removes_its_sighting_from_g_p_down_to_the_reports():
    s = _search(SearchParams(sighting_sigma=1.0, report_memory="decay"))
    s.report(_enu(HOME))
    d, e = (19, 16), (5, 24)  # a decoy's sightings, 4 cells from home and far out
    s.sighting(_enu(d))
    s.sighting(_enu(e))
    for _ in range(600):  # a minute on: both parts of G_p decay alike
        s.step(0.1, uav_enu_m=_enu(HOME))
    decay = (1 - 0.1 / 720.0) ** 600
    reports = s.kernel(HOME) * decay  # what the position report alone puts in G_p
    before = s.maps["G_p"]
    assert before[d] == pytest.approx(decay) and before[d] > reports[d]
    assert s.rule_out(_enu(d)) is True
    gp = s.maps["G_p"]
    # the sighting's cell and its neighbours: back to the report's kernel, not below
    for cell in (d, (20, 16), (18, 17)):
        assert gp[cell] == pytest.approx(reports[cell], rel=1e-12), cell
    np.testing.assert_allclose(gp[:, 20:], before[:, 20:], rtol=1e-12)  # the other one stays
    assert gp[e] == pytest.approx(decay)
    assert s.rule_out(_enu(e)) is True
    assert s.maps["G_p"][e] == pytest.approx(reports[e], rel=1e-12)  # ~0 that far out
    assert _search(PAPER).rule_out(_enu(d)) is False  # sightings off: nothing to rule out
    assert s.rule_out((0.0, 9000.0)) is False


def test_a_ruled_out_objects_cell_is_searched_next_unless_searched_lately():
    # a decoy sighted from the next cell, inspected and rejected: its cell lies a ring
    # further out than unsearched neighbours of the UAV's, so the argmax alone leaves it
    def searched_from(params):
        s = _search(params)
        s.set_reliable_views(True)  # the calm spiral
        s.report(_enu(HOME))
        for _ in range(3000):  # five minutes on: the report's part has decayed
            s.step(0.1, uav_enu_m=_enu(HOME))
        s.visit(_enu((18, 16)))  # the vantage point it was sighted from, G_v anchored there
        s.sighting(_enu(d))
        s.step(0.1, uav_enu_m=_enu((18, 16)))
        assert s.rule_out(_enu(d)) is True
        return s

    d = (19, 16)
    old = {"report_memory": "decay", "visit_tau_s": 0.0, "search_sighted_cell": False}
    off = searched_from(SearchParams(sighting_sigma=1.0, search_ruled_out_cell=False, **old))
    psi = off.maps["Psi"]
    assert psi[18, 17] > psi[d] and off.next_vantage_point().cell != d  # the argmax
    s = searched_from(SearchParams(sighting_sigma=1.0, **old))
    np.testing.assert_array_equal(s.maps["Psi"], psi)  # the maps are the same
    assert s.next_vantage_point().cell == d
    s.step(0.1, uav_enu_m=_enu((18, 17)))
    assert s.next_vantage_point().cell == d  # until it is searched
    s.visit(_enu(d))
    assert s.next_vantage_point().cell != d
    # a cell searched lately is not searched again for it
    s.sighting(_enu(d))
    assert s.rule_out(_enu(d)) is True and s.next_vantage_point().cell != d
    # flying over the cell counts as searching it
    over = _search(SearchParams(sighting_sigma=1.0, **old))
    over.sighting(_enu(d))
    over.rule_out(_enu(d))
    assert over.next_vantage_point().cell == d
    over.overfly(_enu(d))
    assert over.next_vantage_point().cell != d


def test_ruling_out_removes_the_sighting_round_its_cell_too_where_scaling_leaves_a_ring():
    d, e = (25, 16), (27, 16)  # two objects' sightings, two cells apart, 10 cells out
    runs = {}
    for mode in ("remove", "scale"):
        s = _search(SearchParams(sighting_sigma=1.0, rule_out=mode, report_memory="decay"))
        s.report(_enu(HOME))
        for _ in range(6000):  # ten minutes on: the report's part is low out there
            s.step(0.1, uav_enu_m=_enu(HOME))
        s.sighting(_enu(d))
        s.step(0.1, uav_enu_m=_enu(HOME))
        s.sighting(_enu(e))
        s.step(0.1, uav_enu_m=_enu(HOME))
        s.rule_out(_enu(d))
        runs[mode] = s
    k = math.exp(-0.5)  # a 1-cell kernel one cell off its centre
    late = 1 - 0.1 / 720.0
    # the takeoff report's kernel at (9, 1) cells from home, decayed over 6002 steps (eq. 4)
    report_24 = math.exp(-(9**2 + 1**2) / (2 * 6.0**2)) * late**6002
    removed, scaled = runs["remove"].maps["G_p"], runs["scale"].maps["G_p"]
    # west of d: nothing but d's sighting was there
    assert removed[24, 16] == pytest.approx(report_24, rel=1e-9)
    assert scaled[24, 16] == pytest.approx(k * late**2 * (1 - k), rel=1e-9)
    assert scaled[24, 16] > 0.2 > removed[24, 16]  # the ring round the rejected cell
    # between them: e's sighting is kept, only d's goes
    assert removed[26, 16] == pytest.approx(k * late, rel=1e-9)
    assert removed[e] == pytest.approx(late, rel=1e-9)
    assert runs["remove"].next_vantage_point().cell == d  # still searched next


# --------------------------------------------------------------------------- held reports


def test_held_reports_keep_their_kernel_while_sightings_and_eq4_decay():
    held, decayed = _search(), _search(DECAY)
    d = (5, 25)  # a sighting ten cells from home, out on both axes
    for s in (held, decayed):
        s.report(_enu(HOME))
        s.sighting(_enu(d))
        for _ in range(1440):  # 1440 s = 2 tau in 1 s steps
            s.step(1.0, uav_enu_m=_enu(HOME))
    k = held.kernel(HOME)
    late = (1 - 1.0 / 720.0) ** 1440
    np.testing.assert_allclose(held.maps["G_p"][:, :21], k[:, :21], rtol=1e-12)  # as reported
    assert held.maps["G_p"][d] == pytest.approx(late, rel=1e-9)  # the sighting decays
    assert late > k[d]  # still above the report's kernel there
    np.testing.assert_allclose(decayed.maps["G_p"][:, :21], late * k[:, :21], rtol=1e-9)
    # ruling the sighting out leaves the held kernel
    assert held.rule_out(_enu(d)) is True
    assert held.maps["G_p"][d] == pytest.approx(k[d], rel=1e-12)


def test_visits_recover_with_their_own_time_constant():
    s = _search(SearchParams(visit_tau_s=3600.0))
    c = (7, 22)
    s.visit(_enu(c))
    for _ in range(720):
        s.step(1.0, uav_enu_m=_enu(c))
    assert s.maps["G_l"][c] == pytest.approx(1 - (1 - 1 / 3600) ** 720, rel=1e-9)  # 0.18
    assert s.maps["G_l"][c] < 0.5 < 1 - math.exp(-1)  # where one tau_s would give 0.63
    with pytest.raises(ValueError, match=r"^dt_s = 0.5: must be < tau_s = 0.5 for stable"):
        _search(SearchParams(visit_tau_s=0.5)).step(0.5, uav_enu_m=_enu(c))
    with pytest.raises(ConfigError, match=r"^report_memory = 'hold': needs pulse"):
        SearchParams(pulse="euler")


def test_a_sighted_cell_is_searched_next_unless_searched_lately():
    s = _search()
    s.set_reliable_views(True)
    s.report(_enu(HOME))
    s.visit(_enu(HOME))
    s.step(0.1, uav_enu_m=_enu(HOME))
    far = (19, 17)  # 4.5 cells out: the calm spiral would come here after dozens of cells
    assert s.next_vantage_point().cell != far
    s.sighting(_enu(far))
    assert s.next_vantage_point().cell == far
    s.step(0.1, uav_enu_m=_enu((16, 15)))
    assert s.next_vantage_point().cell == far  # until it is searched
    s.visit(_enu(far))
    assert s.next_vantage_point().cell != far
    s.sighting(_enu(HOME))  # searched lately: G_p only
    assert s.next_vantage_point().cell != HOME
    off = _search(SearchParams(search_sighted_cell=False))
    off.set_reliable_views(True)
    off.report(_enu(HOME))
    off.sighting(_enu(far))
    assert off.next_vantage_point().cell != far


def _spiral_with_sightings(params, seed, n_sites=60):
    """The calm spiral from home after a 300 s task, a sighting near the UAV's vantage
    point at every third one (whitecaps: never inspected, never ruled out)."""
    s = _search(params, seed=seed)
    s.set_reliable_views(True)
    s.report(_enu(HOME))
    for _ in range(300):
        s.step(1.0, uav_enu_m=(200.0, 150.0))
    rng = np.random.default_rng(seed)
    uav, cells = _enu(HOME), [HOME]
    s.visit(uav)
    for site in range(n_sites):
        cell = s.next_vantage_point().cell
        dest = _enu(cell)
        hops = max(1, math.ceil(math.dist(uav, dest) / 5.0))
        for k in range(1, hops + 1):
            s.step(1.0, uav_enu_m=uav + (dest - uav) * k / hops)
        uav = dest
        s.visit(uav)
        cells.append(cell)
        for _ in range(8):
            s.step(1.0, uav_enu_m=uav)
        if site % 3 == 2:
            s.sighting(uav + rng.uniform(-45.0, 45.0, 2))
    return cells


def test_held_reports_keep_the_spiral_round_the_last_known_position_despite_sightings():
    # With eq. (4)'s decay the report's pull has faded by the time sightings come, and
    # each one draws the spiral off; held, the spiral closes its rings round home.
    ring3 = _near_home(3.0)  # 29 cells
    held = [len(ring3 - set(_spiral_with_sightings(None, seed))) for seed in range(6)]
    old = SearchParams(report_memory="decay", visit_tau_s=0.0, search_sighted_cell=False)
    decayed = [len(ring3 - set(_spiral_with_sightings(old, seed))) for seed in range(6)]
    assert max(held) == 0
    assert sum(decayed) > 0


def test_ruling_a_sighted_object_out_undoes_its_cells_turn():
    s = _search(SearchParams(search_ruled_out_cell=False))
    s.report(_enu(HOME))
    far = (19, 17)
    s.sighting(_enu(far))
    assert s.next_vantage_point().cell == far
    s.rule_out(_enu(far))
    assert s.next_vantage_point().cell != far  # the argmax again
