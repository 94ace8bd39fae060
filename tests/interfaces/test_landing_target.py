"""LANDING_TARGET in each autopilot's form: closed forms and round trips through the converters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from saliency_landing.interfaces.mavlink import Flavour
from saliency_landing.interfaces.mavlink.landing_target import (
    MAV_FRAME_BODY_FRD,
    MAV_FRAME_LOCAL_NED,
    ardupilot_target,
    landing_target_for,
    px4_target,
    relative_enu_from_target,
)


def test_ardupilot_body_frd_closed_form():
    # the UAV 1 m east of and 5 m above the deck camera, heading east, level:
    # the target is 1 m behind it (forward = east) and 5 m below
    target = ardupilot_target([1.0, 0.0, 5.0], (0.0, 0.0, math.pi / 2))
    assert target.frame == MAV_FRAME_BODY_FRD
    np.testing.assert_allclose(target.xyz_m, [-1.0, 0.0, 5.0], atol=1e-12)
    assert target.distance_m == pytest.approx(math.sqrt(26.0))
    args = target.encode_args(123, 7)
    assert (args[0], args[1], args[2], args[-1], args[-2]) == (123, 7, 12, 1, 2)


def test_ardupilot_rolled_uav_sees_the_target_off_its_axis():
    # rolled right by 90 degrees, the right wing (body y) points down: the target below is +y
    target = ardupilot_target([0.0, 0.0, 4.0], (math.pi / 2, 0.0, 0.0))
    np.testing.assert_allclose(target.xyz_m, [0.0, 4.0, 0.0], atol=1e-12)


def test_px4_local_ned_closed_form():
    target = px4_target([1.0, 2.0, 5.0], [10.0, 20.0, -5.0])
    assert target.frame == MAV_FRAME_LOCAL_NED
    # target = UAV + (-2 north, -1 east, +5 down)
    np.testing.assert_allclose(target.xyz_m, [8.0, 19.0, 0.0], atol=1e-12)
    assert target.distance_m == pytest.approx(math.sqrt(30.0))


def test_zero_distance_is_refused():
    with pytest.raises(ValueError, match=r"relative_enu_m = \[0, 0, 0\]: the target needs"):
        ardupilot_target([0.0, 0.0, 0.0], (0.0, 0.0, 0.0))


finite = st.floats(-50.0, 50.0, allow_nan=False)
rel = arrays(np.float64, (3,), elements=finite).filter(lambda v: np.linalg.norm(v) > 1e-3)
pos = arrays(np.float64, (3,), elements=st.floats(-1e3, 1e3, allow_nan=False))
angles = st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-3.1, 3.1))


@given(rel, pos, angles, st.floats(-0.05, 0.05), st.sampled_from(list(Flavour)))
def test_targets_round_trip_to_the_relative_pose(r, uav_ned, rpy, c, flavour):
    target = landing_target_for(
        flavour, r, uav_position_ned_m=uav_ned, attitude_rpy_rad=rpy, convergence_rad=c
    )
    back = relative_enu_from_target(
        target.frame,
        target.xyz_m,
        uav_position_ned_m=uav_ned,
        attitude_rpy_rad=rpy,
        convergence_rad=c,
    )
    np.testing.assert_allclose(back, r, atol=1e-9 * (1 + np.abs(uav_ned).max()))
    assert target.distance_m == pytest.approx(float(np.linalg.norm(r)))
