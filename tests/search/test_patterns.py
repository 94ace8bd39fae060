import itertools
import math
import typing

import numpy as np
import pytest

from saliency_landing.config import SearchParams
from saliency_landing.geo import GridSpec, LocalFrame
from saliency_landing.search import (
    STRATEGIES,
    ExpandingSquareSearch,
    GlobalSearch,
    HoverSearch,
    LawnmowerSearch,
    expanding_square_cells,
    lawnmower_cells,
    make_search,
    rollout,
)

GRID = GridSpec()
ORIGINS = [(15, 15), (0, 0), (29, 7), (3, 29)]


def _legs(cells):
    """Split a cell path into straight legs: [(direction, length), ...] with unit steps."""
    steps = np.diff(np.asarray(cells), axis=0)
    legs = []
    for step in map(tuple, steps):
        if legs and legs[-1][0] == step:
            legs[-1][1] += 1
        else:
            legs.append([step, 1])
    return [(tuple(int(v) for v in d), n) for d, n in legs]


def _covers_every_cell_once(cells, grid):
    as_set = {tuple(c) for c in cells.tolist()}
    everything = {(i, j) for i in range(grid.n) for j in range(grid.m)}
    return len(cells) == grid.n * grid.m and as_set == everything


# --------------------------------------------------------------------------- expanding square


def test_expanding_square_legs_are_1_1_2_2_3_3_with_right_turns():
    cells = expanding_square_cells(GRID, (15, 15))
    assert tuple(cells[0]) == (15, 15)  # starts at the datum
    # Inside the grid (rings up to 14 cells from the centre) the spiral is unbroken.
    inner = cells[: 29 * 29]
    legs = _legs(inner)
    assert [n for _, n in legs[:-1]] == [k // 2 + 1 for k in range(len(legs) - 1)]
    headings = [d for d, _ in legs]
    assert headings[:4] == [(0, 1), (1, 0), (0, -1), (-1, 0)]  # north, east, south, west
    for a, b in itertools.pairwise(headings):
        assert a[0] * b[1] - a[1] * b[0] == -1  # every turn is 90 degrees clockwise
    assert all(max(abs(int(i) - 15), abs(int(j) - 15)) <= 14 for i, j in inner)


@pytest.mark.parametrize("origin", ORIGINS)
def test_expanding_square_covers_the_grid_without_gaps(origin):
    cells = expanding_square_cells(GRID, origin)
    assert tuple(cells[0]) == origin
    assert _covers_every_cell_once(cells, GRID)
    # It grows outward: a cell's ring (Chebyshev distance to the datum) never decreases.
    rings = np.max(np.abs(cells - np.array(origin)), axis=1)
    assert np.all(np.diff(rings) >= 0)


def test_expanding_square_on_a_small_rectangle():
    grid = GridSpec(7, 4, 10.0)
    cells = expanding_square_cells(grid, (1, 1))
    assert _covers_every_cell_once(cells, grid)
    assert [tuple(c) for c in cells[:9]] == [
        (1, 1), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0), (0, 0), (0, 1), (0, 2),
    ]  # fmt: skip


# --------------------------------------------------------------------------- lawnmower


@pytest.mark.parametrize("origin", ORIGINS)
def test_lawnmower_covers_the_grid_without_gaps(origin):
    cells = lawnmower_cells(GRID, origin)
    assert tuple(cells[0]) == origin
    assert _covers_every_cell_once(cells, GRID)


def test_lawnmower_is_a_boustrophedon_of_east_west_lanes():
    n = GRID.n
    cells = lawnmower_cells(GRID, (15, 15))
    steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    jumps = np.flatnonzero(steps != 1)
    assert len(jumps) == 1  # one transit, from the north edge back to the first lane
    north, south = cells[: jumps[0] + 1], cells[jumps[0] + 1 :]
    # North part: east along lane 15 from the origin, then full lanes, one cell apart,
    # turning at the edges with alternating direction.
    legs = _legs(north)
    assert legs[0] == ((1, 0), n - 1 - 15)
    assert legs[1:] == [((0, 1), 1), ((-1, 0), n - 1), ((0, 1), 1), ((1, 0), n - 1)] * 7
    # South part: west along the rest of lane 15, then the lanes below.
    assert tuple(south[0]) == (14, 15)
    legs = _legs(south)
    assert legs[0] == ((-1, 0), 14)
    body = [((0, -1), 1), ((1, 0), n - 1), ((0, -1), 1), ((-1, 0), n - 1)]
    assert legs[1:] == (body * 8)[: len(legs) - 1] and len(legs) - 1 == 30
    # Every turn is at the grid's east or west edge.
    for k in range(1, len(cells) - 1):
        d_in, d_out = cells[k] - cells[k - 1], cells[k + 1] - cells[k]
        if d_in[1] == 0 and d_out[1] != 0 and steps[k] == 1:
            assert cells[k][0] in (0, n - 1)


# --------------------------------------------------------------------------- the strategy interface


@pytest.mark.parametrize("cls", [LawnmowerSearch, ExpandingSquareSearch, HoverSearch])
def test_patterns_start_at_home_and_restart_at_each_report(cls):
    s = cls(GRID, rng=np.random.default_rng(0))
    assert s.last_known_cell == (15, 15) and s.next_vantage_point().cell == (15, 15)
    assert s.maps == {}
    assert math.isnan(s.next_vantage_point().utility)
    assert s.report(GRID.cell_to_enu(4, 21)) is True
    assert s.next_vantage_point().cell == (4, 21) == s.last_known_cell
    assert tuple(s.pattern[0]) == (4, 21)
    assert s.report((900.0, 0.0)) is False and s.reports_ignored == 1  # outside: ignored
    assert s.next_vantage_point().cell == (4, 21)


def test_a_visit_of_the_current_cell_advances_the_pattern():
    s = ExpandingSquareSearch(GRID, rng=np.random.default_rng(0))
    expected = [tuple(c) for c in s.pattern[:6]]
    got = []
    for _ in range(6):
        vp = s.next_vantage_point()
        assert s.next_vantage_point().cell == vp.cell  # asking twice changes nothing
        s.step(0.1, uav_enu_m=vp.enu_m)
        assert s.visit(GRID.cell_to_enu(0, 0)) is True  # searching elsewhere: no progress
        assert s.next_vantage_point().cell == vp.cell
        s.visit(vp.enu_m)
        got.append(vp.cell)
    assert got == expected
    assert s.visit((0.0, 5000.0)) is False


@pytest.mark.parametrize("strategy", ["lawnmower", "expanding-square", "hover"])
def test_flying_over_cells_or_sightings_do_not_change_a_pattern(strategy):
    s = make_search(strategy, GRID, rng=np.random.default_rng(0))
    first = s.next_vantage_point().cell
    for cell in [first, *map(tuple, s.pattern[1:4])]:
        assert s.overfly(GRID.cell_to_enu(*cell)) is True
        assert s.sighting(GRID.cell_to_enu(*cell)) is False
    assert s.next_vantage_point().cell == first and s.visits == 0
    assert s.last_known_cell == GRID.home_cell
    assert s.overfly((0.0, 5000.0)) is False


def test_a_finished_pattern_starts_a_new_lap_and_never_leaves_the_grid():
    grid = GridSpec(4, 3, 30.0)
    s = LawnmowerSearch(grid, rng=np.random.default_rng(0))
    seen = []
    for _ in range(2 * 12 + 1):
        vp = s.next_vantage_point()
        assert grid.has_cell(*vp.cell)
        seen.append(vp.cell)
        s.visit(vp.enu_m)
    assert s.laps == 2 and seen[:12] == seen[12:24] and seen[24] == seen[0]


def test_hover_stays_at_the_last_known_position():
    s = HoverSearch(GRID, rng=np.random.default_rng(0))
    s.report(GRID.cell_to_enu(9, 9))
    for _ in range(5):
        vp = s.next_vantage_point()
        assert vp.cell == (9, 9)
        s.visit(vp.enu_m)


def test_rollout_flies_the_pattern_in_order():
    frame = LocalFrame(38.6606, -9.2034)
    s = ExpandingSquareSearch(GRID, rng=np.random.default_rng(0), frame=frame)
    run = rollout(s, start_enu_m=(0.0, 0.0), n_sites=20, dwell_s=5.0, speed_mps=5.0)
    assert run.cells == [tuple(c) for c in expanding_square_cells(GRID, (15, 15))[:20]]
    assert run.distance_m == pytest.approx(19 * 30.0)  # 19 one-cell hops
    # 6 s of flight per hop (and a tick to arrive at the first), 5 s of search at each site.
    assert np.diff(run.arrival_times_s) == pytest.approx(np.full(19, 6.0 + 5.0), abs=0.11)
    vp = run.vantage_points[3]
    assert (vp.lat_deg, vp.lon_deg) == pytest.approx(frame.enu_to_latlon(*vp.enu_m), abs=1e-12)
    target = (13, 17)  # on the spiral's 9th leg: 2 cells west, 2 north of the datum
    order = [tuple(c) for c in expanding_square_cells(GRID, (15, 15))].index(target)
    assert order == (1 + 1 + 2 + 2 + 3 + 3 + 4 + 4) + 4  # index 0 is the datum; legs 1-8; leg 9
    found = rollout(
        ExpandingSquareSearch(GRID, rng=np.random.default_rng(0)),
        start_enu_m=(0.0, 0.0),
        n_sites=100,
        found=lambda vp, t: vp.cell == target,
    )
    assert found.found_at == len(found.vantage_points) - 1 == order


def test_make_search_by_name():
    params = SearchParams()
    kinds = {
        "utility": GlobalSearch,
        "lawnmower": LawnmowerSearch,
        "expanding-square": ExpandingSquareSearch,
        "hover": HoverSearch,
    }
    for name, cls in kinds.items():
        s = make_search(name, GRID, params, rng=np.random.default_rng(0))
        assert type(s) is cls and s.name == name
    # The parameter file's choices are exactly the strategies make_search builds.
    hint = typing.get_type_hints(SearchParams)["strategy"]
    assert typing.get_args(hint) == STRATEGIES == tuple(kinds)
    assert SearchParams().strategy == "utility"
    with pytest.raises(ValueError) as info:
        make_search("spiral", GRID, params, rng=np.random.default_rng(0))
    assert str(info.value) == (
        "strategy = 'spiral': must be one of 'utility', 'lawnmower', 'expanding-square', 'hover'"
    )


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_name_builds_a_search_of_that_name(strategy):
    s = make_search(strategy, GRID, SearchParams(), rng=np.random.default_rng(0))
    assert s.name == strategy


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: lawnmower_cells(GRID, (30, 0)),
            "origin must be a cell of the 30x30 grid, got (30, 0)",
        ),
        (lambda: HoverSearch(GRID, rng=None), "rng must be a numpy.random.Generator, got None"),
        (
            lambda: HoverSearch(GRID, rng=np.random.default_rng(0)).step(-1.0, uav_enu_m=(0, 0)),
            "dt_s = -1.0: must be a finite number > 0",
        ),
        (
            lambda: LawnmowerSearch(GRID, rng=np.random.default_rng(0)).report((math.nan, 0.0)),
            "enu_m must be finite, got (nan, 0.0)",
        ),
        (
            lambda: rollout(
                HoverSearch(GRID, rng=np.random.default_rng(0)), start_enu_m=(0, 0), n_sites=0
            ),
            "n_sites must be an integer >= 1, got 0",
        ),
    ],
)
def test_bad_inputs(call, message):
    with pytest.raises(ValueError) as info:
        call()
    assert str(info.value) == message


# --------------------------------------------------------------------------- predicted datum

SMALL = GridSpec(11, 11, 10.0)  # cells of 10 m, home cell (5, 5) at the ENU origin


def _square(datum):
    params = SearchParams(
        grid_n=11, grid_m=11, cell_m=10.0, strategy="expanding-square", datum=datum
    )
    return ExpandingSquareSearch(SMALL, params, rng=np.random.default_rng(0))


def _advance(search, seconds):
    for _ in range(round(seconds / 0.5)):
        search.step(0.5, uav_enu_m=(0.0, 0.0))


def test_the_predicted_datum_moves_with_the_reported_velocity():
    s = _square("predicted")
    assert s.report((0.0, 0.0), velocity_enu_mps=(0.5, 0.0), age_s=0.0)
    _advance(s, 40.0)  # 20 m east
    np.testing.assert_allclose(s.datum_enu(), (20.0, 0.0), atol=1e-9)
    assert s.next_vantage_point().cell == (7, 5)  # the square starts at the datum's cell
    s.visit(s.next_vantage_point().enu_m)
    assert s.next_vantage_point().cell == (7, 6)  # first leg north of the datum
    _advance(s, 20.0)  # the centre moved on 10 m: the same leg, one cell east
    assert s.next_vantage_point().cell == (8, 6)
    assert s.last_known_cell == (8, 5)
    np.testing.assert_allclose(s.return_point(), (30.0, 0.0), atol=1e-9)  # IAMSAR: to the datum


def test_a_report_s_age_is_drift_already_done_and_no_velocity_is_no_drift():
    s = _square("predicted")
    _advance(s, 10.0)
    s.report((-20.0, 0.0), velocity_enu_mps=(0.0, 0.5), age_s=30.0)  # 15 m north by now
    np.testing.assert_allclose(s.datum_enu(), (-20.0, 15.0), atol=1e-9)
    s.report((-20.0, 0.0))
    _advance(s, 100.0)
    np.testing.assert_allclose(s.datum_enu(), (-20.0, 0.0))


def test_the_last_known_datum_ignores_the_velocity():
    s = _square("last-known")
    s.report((0.0, 0.0), velocity_enu_mps=(0.5, 0.0))
    _advance(s, 40.0)
    assert s.next_vantage_point().cell == (5, 5)
    np.testing.assert_allclose(s.datum_enu(), (0.0, 0.0))
    assert s.return_point() is None and _square("predicted").return_point() is None


def test_a_predicted_square_skips_cells_off_the_grid():
    s = _square("predicted")
    s.report((50.0, 50.0), velocity_enu_mps=(0.0, 0.0))  # the grid's north-east corner cell
    seen = []
    for _ in range(SMALL.n * SMALL.m):
        cell = s.next_vantage_point().cell
        assert 0 <= cell[0] < 11 and 0 <= cell[1] < 11
        seen.append(cell)
        s.visit(s.next_vantage_point().enu_m)
    assert seen[0] == (10, 10) and len(set(seen)) == 11 * 11


@pytest.mark.parametrize("age", [-1.0, math.inf, "3"])
def test_a_bad_report_age_names_it(age):
    with pytest.raises(ValueError, match="age_s = "):
        _square("predicted").report((0.0, 0.0), age_s=age)
