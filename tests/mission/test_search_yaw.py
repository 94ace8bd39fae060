"""The heading held at the search altitude (``[mission] search_yaw``): along the grid's axes,
and with "sun" the footprint's long side along the sun's axis."""

import math

import numpy as np
import pytest
from mission_helpers import controller, hover_state

from saliency_landing.mission.glint import grid_yaw
from saliency_landing.mission.phases import PerceptionDebug, Phase
from saliency_landing.mission.states.takeoff import TakeoffLearn


def _long_side_along_sun(ctx, yaw: float, azimuth_deg: float) -> bool:
    a = math.radians(azimuth_deg)
    sun = np.array([math.sin(a), math.cos(a)])  # compass bearing to ENU
    uv = ctx.camera.ground_to_pixel(np.array([[0.0, 0.0], 10 * sun]), altitude_m=30.0, yaw_rad=yaw)
    du, dv = np.abs(uv[1] - uv[0])
    return du > dv


@pytest.mark.parametrize("azimuth", [0.0, 90.0, 135.0, 200.0, 260.0, 330.0])
@pytest.mark.parametrize("takeoff_deg", [0.0, 30.0, 100.0, -170.0])
def test_sun_yaw_is_a_grid_axis_with_the_long_side_along_the_sun(azimuth, takeoff_deg):
    ctx = controller(12.0, sun=(50.0, azimuth)).context
    takeoff = math.radians(takeoff_deg)
    yaw = grid_yaw(takeoff, ctx.sun.xy)
    quarters = yaw / (math.pi / 2)
    assert quarters == pytest.approx(round(quarters), abs=1e-9)
    if azimuth % 90 != 45:  # on the diagonal both axes are as good
        assert _long_side_along_sun(ctx, yaw, azimuth)
    # of the two headings that do it, the nearer: never more than a quarter turn (+ the snap)
    assert abs(math.remainder(yaw - takeoff, 2 * math.pi)) <= math.pi / 2 + math.pi / 4 + 1e-9
    grid = grid_yaw(takeoff)
    assert abs(math.remainder(grid - takeoff, 2 * math.pi)) <= math.pi / 4 + 1e-9


def test_grid_yaw_by_hand():
    q = math.pi / 2
    assert grid_yaw(math.radians(30.0)) == 0.0  # the nearest axis
    assert grid_yaw(math.radians(50.0)) == pytest.approx(q)
    assert abs(grid_yaw(math.radians(-170.0))) == pytest.approx(math.pi)
    # the sun due east: u along east is yaw 90 deg or -90 deg; from 30 deg the nearer is 90
    assert grid_yaw(math.radians(30.0), np.array([0.6, 0.0])) == pytest.approx(q)
    assert grid_yaw(math.radians(-60.0), np.array([0.6, 0.0])) == pytest.approx(-q)
    # the sun due north: u along north is yaw 180 deg or 0
    assert grid_yaw(math.radians(30.0), np.array([0.0, 0.6])) == pytest.approx(0.0)


def test_a_sun_on_the_diagonal_turns_the_same_way_whatever_its_last_bits():
    # paper-moving-asv's sun (135 deg): both axes see as much; the tie must not depend on
    # how atan2 rounds on one machine or another (campaign workers, Dask)
    ctx = controller(12.0, sun=(50.0, 135.0)).context
    yaw = grid_yaw(0.0, ctx.sun.xy)
    assert _long_side_along_sun(ctx, yaw, 90.0)  # the long side east-west
    s = ctx.sun.xy.copy()
    for eps in (1e-12, -1e-12):
        assert grid_yaw(0.0, s + np.array([eps, -eps])) == yaw


def _clear_share(ctx, yaw: float, margin_px: float = 30.0) -> float:
    """Share of a cell's points (1 m apart) that some hover at its centre or its 8
    neighbours' (25 m cells, at a_h) sees whole in the image (``margin_px`` in from the
    border: a hull's half length) and out of the glint."""
    cell = ctx.grid.cell_m
    g = np.arange(-cell / 2, cell / 2 + 0.01, 1.0)
    pts = np.array([(x, y) for x in g for y in g])
    cam = ctx.camera
    seen = np.zeros(len(pts), bool)
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            uav = np.array([cell * i, cell * j])
            uv = cam.ground_to_pixel(pts, altitude_m=30.0, position_enu=uav, yaw_rad=yaw)
            whole = (uv >= margin_px).all(axis=1) & (uv[:, 0] < cam.width - margin_px)
            whole &= uv[:, 1] < cam.height - margin_px
            st = hover_state(uav, yaw)
            tilt = np.array([ctx.glint_tilt_deg(st, p) for p in pts])
            seen |= whole & (tilt >= ctx.glint.radius_deg)
    return float(seen.mean())


@pytest.mark.parametrize(("elevation", "radius"), [(50.0, 15.0), (60.0, 12.0), (50.0, 18.0)])
def test_the_long_side_along_the_sun_sees_more_of_the_grid_clear(elevation, radius):
    # the sun due east over a clear nadir: beyond the hover's glint on the sun's side, a
    # cell is seen clear only from the next vantage point sunward, if the footprint reaches
    ctx = controller(radius, sun=(elevation, 90.0)).context
    assert not ctx.nadir_in_glint()
    short = _clear_share(ctx, 0.0)  # the image's short side along east
    long = _clear_share(ctx, grid_yaw(0.0, ctx.sun.xy))
    # Without the glint both headings see the same share (the cells tile either way). With
    # it, the sunward neighbour's view reaches 25 m - 15.0 m (the long side's usable half,
    # 290 px) into the cell instead of 25 m - 10.8 m (the short side's, 210 px: not at all):
    # a strip of 3 columns by 22 rows (66 of the cell's 676 points), 20 of them, near the
    # sun's axis, hidden by the glint from every other hover. The regression caught: a
    # heading with the short side along the sun, which gains nothing.
    bare = controller(radius, sun=None).context
    assert _clear_share(bare, 0.0) == _clear_share(bare, 0.5 * math.pi)
    assert 10 / 676 <= long - short <= 66 / 676


@pytest.mark.parametrize(
    ("mode", "expected_deg"), [("takeoff", 30.0), ("grid", 0.0), ("sun", 90.0)]
)
def test_reaching_the_search_altitude_turns_to_the_chosen_heading(mode, expected_deg):
    ctx = controller(12.0, sun=(50.0, 90.0), search_yaw=mode).context
    ctx.yaw_rad = math.radians(30.0)
    TakeoffLearn().step(ctx, 30.0, hover_state((0.0, 0.0), ctx.yaw_rad), None, PerceptionDebug())
    assert ctx.phase is Phase.TRANSIT
    assert math.degrees(ctx.yaw_rad) == pytest.approx(expected_deg)
    assert ctx.search_yaw == ctx.yaw_rad
