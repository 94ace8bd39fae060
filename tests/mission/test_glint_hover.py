"""Hovering beside a vantage point, on the sun's side, when the glint covers the nadir."""

import dataclasses
import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import Params
from saliency_landing.mission.controller import MissionController, MissionPlan


def controller(radius_deg: float, *, sun=(50.0, 135.0), hover_deg: float = 6.0, **more):
    """A controller whose glint radius is ``radius_deg`` (not learned) under the sun ``sun``
    (elevation, compass azimuth in degrees; None: unknown); ``more`` mission parameters."""
    el, az = sun if sun is not None else (None, None)
    plan = MissionPlan(0.0, 0.0, (300.0, 0.0), 10.0, 1800.0, 5.0, el, az)
    base = Params()
    mission = dataclasses.replace(
        base.mission,
        glint_learn=False,
        glint_tilt_deg=radius_deg,
        glint_hover_deg=hover_deg,
        **more,
    )
    params = dataclasses.replace(base, mission=mission)
    return MissionController(plan, params, camera=downward_camera(), rng=np.random.default_rng(0))


@pytest.mark.parametrize("radius_deg", [26.0, 27.0])
def test_the_hover_is_sunward_and_sees_the_vantage_point_out_of_the_glint(radius_deg):
    ctrl = controller(radius_deg)
    offset = ctrl._sunward_offset()
    # towards the sun's compass bearing 135 deg: south-east
    assert offset / np.linalg.norm(offset) == pytest.approx([math.sqrt(0.5), -math.sqrt(0.5)])
    vantage = np.array([50.0, -25.0])
    hover = (*(vantage + offset), ctrl.params.mission.a_h)
    assert ctrl.glint.tilt_deg(hover, vantage) >= radius_deg + 2.9  # out of it, with margin
    # straight above it, the vantage point is in the glint: the facet tilts 20 deg
    assert ctrl.glint.tilt_deg((*vantage, 30.0), vantage) == pytest.approx(20.0, abs=1e-6)
    assert np.linalg.norm(offset) <= 0.45 * ctrl.grid.cell_m


def test_no_offset_when_the_nadir_is_clear_or_nearly_the_sun_unknown_or_it_is_off():
    assert not np.any(controller(18.0)._sunward_offset())  # 2 x 18 < 40 deg of zenith angle
    assert not np.any(controller(20.0)._sunward_offset())  # its edge at the nadir
    assert not np.any(controller(21.0)._sunward_offset())  # 2 deg past it (glint_nadir_deg)
    # 4 deg past the nadir (sea state 2 with wind): its edge 2 m off, half the view in it
    assert controller(22.0)._nadir_in_glint() and np.any(controller(22.0)._sunward_offset())
    assert not controller(22.0, glint_nadir_deg=6.0)._nadir_in_glint()  # session 7's cut
    assert np.any(controller(23.5)._sunward_offset())  # 7 deg past it
    assert not np.any(controller(26.0, sun=None)._sunward_offset())
    assert not np.any(controller(26.0, hover_deg=-1.0)._sunward_offset())
    assert not np.any(controller(26.0, sun=(90.0, 0.0))._sunward_offset())  # overhead


def test_a_low_sun_and_a_wide_glint_keep_the_hover_inside_the_cell():
    ctrl = controller(60.0, sun=(20.0, 270.0))  # theta = 120 - 70 + 6 = 56 deg: 44 m
    offset = ctrl._sunward_offset()
    assert np.linalg.norm(offset) == pytest.approx(0.45 * ctrl.grid.cell_m)
    assert offset[0] < 0 and abs(offset[1]) < 1e-9  # due west
