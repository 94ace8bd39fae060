"""ENU <-> NED, FLU <-> FRD, yaw <-> heading: closed forms and round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from saliency_landing.interfaces.mavlink import frames
from saliency_landing.interfaces.mavlink.frames import LocalNedFrame

finite = st.floats(-1e4, 1e4, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
vec3 = arrays(np.float64, (3,), elements=finite)
vecs = arrays(np.float64, st.tuples(st.integers(1, 5), st.just(3)), elements=finite)


def test_closed_forms_without_convergence():
    np.testing.assert_array_equal(frames.enu_to_ned_vector([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_array_equal(frames.flu_to_frd([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    assert frames.yaw_enu_to_heading_ned(0.0) == pytest.approx(math.pi / 2)  # east
    assert frames.yaw_enu_to_heading_ned(math.pi / 2) == pytest.approx(0.0)  # north
    assert frames.heading_ned_to_yaw_enu(math.pi) == pytest.approx(-math.pi / 2)  # south


def test_convergence_turns_grid_north_east_of_true_north():
    c = math.radians(0.8)
    ned = frames.enu_to_ned_vector([0.0, 1.0, 0.0], convergence_rad=c)
    np.testing.assert_allclose(ned, [math.cos(c), math.sin(c), 0.0], atol=1e-15)
    # a vehicle heading true north has grid-ENU yaw pi/2 + c (geo.convergence_rad)
    assert frames.heading_ned_to_yaw_enu(0.0, convergence_rad=c) == pytest.approx(math.pi / 2 + c)


@given(vecs, angle)
def test_vectors_round_trip(v, c):
    back = frames.ned_to_enu_vector(
        frames.enu_to_ned_vector(v, convergence_rad=c), convergence_rad=c
    )
    np.testing.assert_allclose(back, v, atol=1e-9 * (1 + np.abs(v).max()))
    np.testing.assert_array_equal(frames.frd_to_flu(frames.flu_to_frd(v)), v)


@given(vec3, vec3, angle)
def test_positions_round_trip_through_a_local_frame(p, origin, c):
    frame = LocalNedFrame(origin, c)
    back = frame.ned_to_enu_position(frame.enu_to_ned_position(p))
    np.testing.assert_allclose(back, p, atol=1e-8 * (1 + np.abs(p).max() + np.abs(origin).max()))
    np.testing.assert_allclose(frame.enu_to_ned_position([0, 0, 0]), origin, atol=1e-12)


@given(angle, angle)
def test_yaw_round_trips_modulo_two_pi(yaw, c):
    back = frames.heading_ned_to_yaw_enu(
        frames.yaw_enu_to_heading_ned(yaw, convergence_rad=c), convergence_rad=c
    )
    assert math.isclose(frames.wrap_pi(back - yaw), 0.0, abs_tol=1e-9)


@given(st.floats(-3.0, 3.0), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1))
def test_euler_quaternion_round_trip(roll, pitch, yaw):
    r, p, y = frames.quaternion_to_euler(frames.euler_to_quaternion(roll, pitch, yaw))
    np.testing.assert_allclose(
        frames.body_frd_to_ned_matrix(r, p, y),
        frames.body_frd_to_ned_matrix(roll, pitch, yaw),
        atol=1e-9,
    )


def test_body_forward_at_heading_east_points_east():
    m = frames.body_frd_to_ned_matrix(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(m @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    q = frames.euler_to_quaternion(0.0, 0.0, math.pi / 2)
    np.testing.assert_allclose(q, [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])


def test_bad_shapes_are_named():
    with pytest.raises(
        ValueError, match=r"vector_enu must have shape \(3,\) or \(N, 3\), got \(2,\)"
    ):
        frames.enu_to_ned_vector([1.0, 2.0])
