"""Hovering beside a vantage point, on the sun's side, when the glint covers the nadir."""

import math

import numpy as np
import pytest
from mission_helpers import context, state


def ctx_for(radius_deg: float, *, sun=(50.0, 135.0), hover_deg: float = 6.0, **more):
    """A context whose glint radius is ``radius_deg`` (not learned) under the sun ``sun``
    (elevation, compass azimuth in degrees; None: unknown); ``more`` mission parameters."""
    return context(radius_deg, sun=sun, glint_hover_deg=hover_deg, **more)


@pytest.mark.parametrize("radius_deg", [26.0, 27.0])
def test_the_hover_is_sunward_and_sees_the_vantage_point_out_of_the_glint(radius_deg):
    ctx = ctx_for(radius_deg)
    offset = ctx.sunward_offset()
    # towards the sun's compass bearing 135 deg: south-east
    assert offset / np.linalg.norm(offset) == pytest.approx([math.sqrt(0.5), -math.sqrt(0.5)])
    # theta = 2 R - Z + 6 deg = 2 R - 34 deg from the nadir at 30 m
    assert np.linalg.norm(offset) == pytest.approx(
        30.0 * math.tan(math.radians(2 * radius_deg - 34))
    )
    vantage = np.array([50.0, -25.0])
    hover = state(*(vantage + offset), ctx.params.mission.a_h)
    assert ctx.glint_tilt_deg(hover, vantage) >= radius_deg + 2.9  # out of it, with margin
    # straight above it, the vantage point is in the glint: the facet tilts 20 deg
    assert ctx.glint_tilt_deg(state(*vantage, 30.0), vantage) == pytest.approx(20.0, abs=1e-6)
    assert np.linalg.norm(offset) <= 0.45 * ctx.grid.cell_m


def test_no_offset_when_the_nadir_is_clear_or_nearly_the_sun_unknown_or_it_is_off():
    assert not np.any(ctx_for(18.0).sunward_offset())  # 2 x 18 < 40 deg of zenith angle
    assert not np.any(ctx_for(20.0).sunward_offset())  # its edge at the nadir
    assert not np.any(ctx_for(21.0).sunward_offset())  # 2 deg past it (glint_nadir_deg)
    # 4 deg past the nadir (sea state 2 with wind): its edge 2 m off, half the view in it
    assert ctx_for(22.0).nadir_in_glint() and np.any(ctx_for(22.0).sunward_offset())
    assert not ctx_for(22.0, glint_nadir_deg=6.0).nadir_in_glint()  # a wider tolerance
    assert np.any(ctx_for(23.5).sunward_offset())  # 7 deg past it
    assert not np.any(ctx_for(26.0, sun=None).sunward_offset())
    assert not np.any(ctx_for(26.0, hover_deg=-1.0).sunward_offset())
    assert not np.any(ctx_for(26.0, sun=(90.0, 0.0)).sunward_offset())  # overhead


def test_a_low_sun_and_a_wide_glint_keep_the_hover_inside_the_cell():
    ctx = ctx_for(60.0, sun=(20.0, 270.0))  # theta = 120 - 70 + 6 = 56 deg: 44 m
    offset = ctx.sunward_offset()
    assert np.linalg.norm(offset) == pytest.approx(0.45 * ctx.grid.cell_m)
    assert offset[0] < 0 and abs(offset[1]) < 1e-9  # due west
