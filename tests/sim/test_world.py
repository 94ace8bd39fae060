import itertools
import math

import numpy as np
import pytest

from saliency_landing.camera import CAM_FROM_DECK, zenith_rotation
from saliency_landing.interfaces.ports import Surface
from saliency_landing.sim.scenario import load_scenario
from saliency_landing.sim.world import (
    SEA_STATES,
    World,
    rotation_rpy,
    sea_state_params,
)


def test_target_follows_its_route_at_speed_then_holds():
    w = World(load_scenario("paper-moving-asv"), np.random.default_rng(0))
    direction = np.array([49.0, 50.0]) / math.hypot(49, 50)
    for t in (0.0, 20.0, 40.0):
        p = w.target_pose(t)
        assert (p.x, p.y) == (0.0, 0.0)
        np.testing.assert_array_equal(w.target_velocity(t), [0.0, 0.0])
    p = w.target_pose(90.0)  # 50 s after departure at 0.4 m/s
    np.testing.assert_allclose([p.x, p.y], 20.0 * direction, atol=1e-9)
    assert p.heading_rad == pytest.approx(math.atan2(50, 49))
    np.testing.assert_allclose(w.target_velocity(90.0), 0.4 * direction, atol=1e-12)
    assert w.target_arrival_s == pytest.approx(40 + math.hypot(49, 50) / 0.4)
    p = w.target_pose(w.target_arrival_s + 100)
    assert (p.x, p.y) == (49.0, 50.0)
    np.testing.assert_array_equal(w.target_velocity(w.target_arrival_s + 1), [0.0, 0.0])
    # The heading before departure is along the first leg: no turn on departure.
    assert w.target_pose(0.0).heading_rad == pytest.approx(math.atan2(50, 49))


def test_velocity_is_the_derivative_of_position(make_world):
    w = make_world(target={"route": [[0, 0], [10, 0], [10, 10]], "speed_mps": 1.0})
    for t in (3.0, 14.0, 17.5):
        a, b = w.target_pose(t - 1e-4), w.target_pose(t + 1e-4)
        num = np.array([b.x - a.x, b.y - a.y]) / 2e-4
        np.testing.assert_allclose(w.target_velocity(t), num, atol=1e-6)


def test_heading_turns_smoothly_at_waypoints(make_world):
    w = make_world(target={"route": [[0, 0], [10, 0], [10, 10]], "speed_mps": 1.0})
    assert w.target_pose(5.0).heading_rad == pytest.approx(0.0)
    assert w.target_pose(10.0).heading_rad == pytest.approx(math.pi / 4)  # mid-turn
    assert w.target_pose(15.0).heading_rad == pytest.approx(math.pi / 2)
    p = w.target_pose(10.0)
    assert (p.x, p.y) == pytest.approx((10.0, 0.0))  # the path keeps to the waypoints
    headings = [w.target_pose(t).heading_rad for t in np.arange(8.0, 12.0, 0.05)]
    assert max(np.abs(np.diff(headings))) < 0.05  # no jump


def test_static_target_and_explicit_heading(make_world):
    w = make_world(target={"heading_deg": 90.0})
    p = w.target_pose(1000.0)
    assert (p.x, p.y, p.heading_rad) == (0.0, 0.0, pytest.approx(math.pi / 2))
    w = make_world(target={"route": [[0, 0], [5, 5]], "speed_mps": 0.0})
    assert w.target_pose(1000.0).x == 0.0


def test_deck_motion_grows_with_sea_state_and_is_deterministic(make_world):
    t = np.arange(0.0, 900.0, 0.25)
    stds = []
    for state in range(6):
        w = make_world(seed=3, surface={"sea_state": state})
        motion = np.array([w.deck_motion(x) for x in t])
        stds.append(motion.std(axis=0))
        sea = sea_state_params(state)
        expected = [sea.roll_std_rad, sea.pitch_std_rad, sea.heave_std_m]
        np.testing.assert_allclose(motion.std(axis=0), expected, rtol=0.2, atol=1e-12)
        again = make_world(seed=3, surface={"sea_state": state})
        assert [again.deck_motion(x) for x in (0.0, 12.3, 456.7)] == [
            w.deck_motion(x) for x in (0.0, 12.3, 456.7)
        ]
    stds = np.array(stds)
    assert np.all(stds[0] == 0) and np.all(np.diff(stds, axis=0) > 0)
    other = make_world(seed=4, surface={"sea_state": 3})
    assert other.deck_motion(12.3) != make_world(seed=3, surface={"sea_state": 3}).deck_motion(12.3)


def test_no_deck_motion_on_grass(make_world):
    w = make_world(surface={"kind": "grass", "sea_state": 5})
    assert all(w.deck_motion(t) == (0.0, 0.0, 0.0) for t in (0.0, 3.3, 100.0))


def test_rotation_convention():
    R = rotation_rpy(0.0, 0.0, 0.3)
    np.testing.assert_allclose(R @ [1, 0, 0], [math.cos(0.3), math.sin(0.3), 0], atol=1e-12)
    assert (rotation_rpy(0.0, 0.1, 0.0) @ [1, 0, 0])[2] < 0  # positive pitch: bow down
    assert (rotation_rpy(0.1, 0.0, 0.0) @ [0, 1, 0])[2] > 0  # positive roll: port up
    R = rotation_rpy(0.2, -0.3, 1.1)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    # A level deck's upward camera is camera.zenith_rotation of the heading.
    for h in (0.0, 0.7, -2.5):
        np.testing.assert_allclose(
            CAM_FROM_DECK @ rotation_rpy(0, 0, h).T, zenith_rotation(h), atol=1e-12
        )


def test_helipad_pose_includes_heave_and_tilt(make_world):
    w = make_world(surface={"sea_state": 4}, target={"deck_height_m": 0.5})
    for t in (0.0, 7.0, 33.3):
        centre, R = w.helipad_pose(t)
        roll, pitch, heave = w.deck_motion(t)
        pose = w.target_pose(t)
        np.testing.assert_allclose(centre, [pose.x, pose.y, 0.5 + heave])
        np.testing.assert_allclose(R, rotation_rpy(roll, pitch, pose.heading_rad))


def test_surface_under(make_world):
    w = make_world(
        surface={"sea_state": 3},
        target={"heading_deg": 90.0},  # bow to the north
        decoys=[
            {"kind": "asv", "position": [20, 0]},
            {"kind": "buoy", "position": [0, 20], "radius_m": 0.5},
        ],
    )
    t = 5.0
    centre, R = w.helipad_pose(t)
    hit = w.surface_under(t, 0.3, 0.4)
    assert hit.kind is Surface.TARGET and hit.helipad_offset_m == pytest.approx(0.5)
    # The deck height under a point is that of the tilted deck plane there.
    local = np.linalg.solve(R, np.array([0.3, 0.4, 0.0]) - [centre[0], centre[1], 0.0])
    deck_point = centre + R @ [local[0], local[1], 0.0]
    probe = w.surface_under(t, deck_point[0], deck_point[1])
    assert probe.height_m == pytest.approx(deck_point[2], abs=1e-9)
    # The bow tapers: 0.95 m to starboard of the bow's tip is water.
    assert w.surface_under(t, 0.95, 1.45).kind == "water"
    assert w.surface_under(t, 0.95, -1.45).kind == "target"  # a square stern
    assert w.surface_under(t, 1.2, 0.0).kind == "water"  # beyond the 2 m beam
    decoy = w.surface_under(t, 20.5, 0.2)
    assert (decoy.kind, decoy.decoy_index, decoy.helipad_offset_m) == ("decoy", 0, None)
    buoy = w.surface_under(t, 0.3, 20.3)
    assert (buoy.kind, buoy.decoy_index) == ("decoy", 1)
    # The buoy's top is the tilted plane through its top centre (0.6 m up, plus heave).
    top, Rb = w.decoy_pose3d(1, t)
    n = Rb[:, 2]
    plane_z = top[2] - (n[0] * (0.3 - top[0]) + n[1] * (20.3 - top[1])) / n[2]
    assert buoy.height_m == pytest.approx(plane_z, abs=1e-9)
    assert abs(top[2] - 0.6) < 4 * sea_state_params(3).heave_std_m
    assert w.surface_under(t, 0.0, 20.6).kind == "water"
    assert w.surface_under(t, 50.0, 50.0).height_m == 0.0
    ground = make_world(surface={"kind": "grass"}).surface_under(0.0, 30.0, 0.0)
    assert (ground.kind, ground.height_m) == (Surface.GROUND, 0.0)
    assert isinstance(ground.kind, Surface) and isinstance(decoy.kind, Surface)


def test_sea_state_table_is_physical():
    assert [s.state for s in SEA_STATES] == list(range(6))
    for a, b in itertools.pairwise(SEA_STATES):
        assert b.wind_mps > a.wind_mps and b.significant_height_m > a.significant_height_m
        assert b.slope_variance > a.slope_variance
        assert b.whitecap_fraction >= a.whitecap_fraction
    assert SEA_STATES[0].whitecap_fraction == 0.0
    assert SEA_STATES[5].slope_variance == pytest.approx(0.003 + 5.12e-3 * 12.5)
    assert SEA_STATES[5].whitecap_fraction == pytest.approx(3.84e-6 * 12.5**3.41)
    with pytest.raises(ValueError, match=r"state must be an integer in 0\.\.5, got 6"):
        sea_state_params(6)


def test_sun_direction_and_bad_time(make_world):
    w = make_world(surface={"sun_elevation_deg": 30.0, "sun_azimuth_deg": 90.0})
    np.testing.assert_allclose(
        w.sun_direction_enu, [math.cos(math.radians(30)), 0, 0.5], atol=1e-12
    )
    with pytest.raises(ValueError, match=r"t must be a finite number of seconds, got nan"):
        w.target_pose(float("nan"))
    with pytest.raises(ValueError, match=r"index must be a decoy index"):
        w.decoy_pose3d(0, 0.0)


def test_same_seed_same_world(make_world):
    a, b, c = make_world(seed=1), make_world(seed=1), make_world(seed=2)
    assert a.appearance_seed == b.appearance_seed != c.appearance_seed


def test_answers_cached_per_time_are_never_stale(make_world):
    # target_pose and the deck motion keep their last answer; interleaved times must give
    # what a fresh world gives at each time.
    kw = dict(seed=5, surface={"sea_state": 3}, target={"speed_mps": 1.0, "depart_after_s": 0})
    w = make_world(**kw)
    for t in (3.0, 7.5, 3.0, 3.0, 12.25, 7.5):
        fresh = make_world(**kw)
        assert w.target_pose(t) == fresh.target_pose(t)
        assert w.deck_motion(t) == fresh.deck_motion(t)
        c, R = w.helipad_pose(t)
        c0, R0 = fresh.helipad_pose(t)
        np.testing.assert_array_equal(c, c0)
        np.testing.assert_array_equal(R, R0)
        c[:] = 99.0  # the caller owns the arrays it gets
        np.testing.assert_array_equal(w.helipad_pose(t)[0], c0)


def test_surface_under_holds_at_the_hull_s_outermost_points(make_world):
    # The bounding-circle rejection must not drop the bow's corners (the farthest points of
    # the planform from the centre), and just beyond them is water.
    w = make_world(target={"route": [[0, 0]], "heading_deg": 30.0, "length_m": 3.0})
    t = 0.0
    pose = w.target_pose(t)
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    for bx, by in w.target_outline():
        for scale, kind in ((1.0 - 1e-9, "target"), (1.0 + 1e-6, "water")):
            x = pose.x + scale * (c * bx - s * by)
            y = pose.y + scale * (s * bx + c * by)
            assert w.surface_under(t, x, y).kind == kind
