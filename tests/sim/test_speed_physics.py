"""The per-step physics' shortcuts give the values of the plain computation, bit for bit."""

from __future__ import annotations

import dataclasses
import itertools
import math
import pickle

import numpy as np
import pytest

from saliency_landing.geo import LocalFrame
from saliency_landing.interfaces.ports import AsvState, VehicleState
from saliency_landing.sim.dynamics import NormalStream, WindModel, wrap_angle
from saliency_landing.sim.scenario import load_scenario
from saliency_landing.sim.sensors import AsvSensors, SensorParams, UavSensors
from saliency_landing.sim.world import World, rotation_rpy

FRAME = LocalFrame(38.6606, -9.2034)
DT = 1.0 / 30.0


def test_normal_stream_hands_out_the_generators_single_draws_in_order():
    stream = NormalStream(np.random.default_rng(4), block=7)
    ref = np.random.default_rng(4)
    for k in [3, 5, 2, 7, 11, 1, 3] * 40:  # across block ends, and k above the block
        want = ref.standard_normal(k).tolist()
        assert stream.take(k) == want


def test_uav_sensors_follow_the_gauss_markov_model_drawn_one_step_at_a_time():
    prm = SensorParams()
    s = UavSensors(FRAME, np.random.default_rng(11), prm)
    ref = np.random.default_rng(11)
    b0 = ref.standard_normal(3)
    sig = (prm.gps_bias_std_m, prm.gps_bias_std_m, prm.baro_bias_std_m)
    tau = (prm.gps_bias_tau_s, prm.gps_bias_tau_s, prm.baro_bias_tau_s)
    bias = [float(b0[k]) * sig[k] for k in range(3)]
    noise = (prm.gps_noise_std_m, prm.gps_noise_std_m, prm.baro_noise_std_m)
    truth = [12.0, -7.0, 25.0]
    for step in range(1, 2600):  # over one block of draws (2048)
        s.advance(DT)
        n = ref.standard_normal(3)
        for k in range(3):
            phi = math.exp(-DT / tau[k])
            bias[k] = bias[k] * phi + sig[k] * math.sqrt(1.0 - phi * phi) * float(n[k])
        st = s.measure(step * DT, truth, (1.0, 2.0, -0.5), 0.3, 24.5, armed=True, landed=False,
                       battery_fraction=0.5)  # fmt: skip
        e = ref.standard_normal(3)
        m = ref.standard_normal(5)
        want = [truth[k] + (bias[k] + noise[k] * float(e[k])) for k in range(3)]
        assert st.position_enu_m.tolist() == want
        assert st.velocity_enu_mps[0] == 1.0 + prm.velocity_noise_std_mps * float(m[0])
        assert st.yaw_rad == wrap_angle(0.3 + prm.heading_noise_std_rad * float(m[3]))
        sigma = prm.range_noise_std_m + prm.range_noise_fraction * 24.5
        assert st.altitude_agl_m == max(0.0, 24.5 + sigma * float(m[4]))


def test_reported_latitude_longitude_are_those_of_the_estimate():
    s = UavSensors(FRAME, np.random.default_rng(2))
    st = s.measure(1.0, (300.0, -450.0, 30.0), (0.0, 0.0, 0.0), 0.0, 29.0, armed=True,
                   landed=False, battery_fraction=1.0)  # fmt: skip
    x, y = st.position_enu_m[:2].tolist()
    lat, lon = FRAME.enu_to_latlon(x, y)
    assert isinstance(st, VehicleState)
    assert (st.lon_deg, st.lat_deg) == (float(lon), float(lat))
    assert f"lat_deg={float(lat)!r}" in repr(st)
    again = pickle.loads(pickle.dumps(st))
    assert (again.lat_deg, again.lon_deg) == (float(lat), float(lon))
    moved = dataclasses.replace(st, yaw_rad=1.0)
    assert (moved.lat_deg, moved.lon_deg, moved.yaw_rad) == (float(lat), float(lon), 1.0)


def test_asv_latitude_longitude_are_those_of_the_estimated_helipad():
    exact = SensorParams(gps_noise_std_m=0.0, gps_bias_std_m=0.0)
    st = AsvSensors(FRAME, np.random.default_rng(0), exact).measure(
        2.0, (40.0, 50.0), 1.2, (0.3, 0.4)
    )
    lat, lon = FRAME.enu_to_latlon(40.0, 50.0)
    assert isinstance(st, AsvState)
    assert (st.lat_deg, st.lon_deg) == (float(lat), float(lon))


def test_a_non_finite_estimate_is_refused_when_measured():
    s = UavSensors(FRAME, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"^position estimate must be finite"):
        s.measure(0.0, (math.nan, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 1.0, armed=True,
                  landed=False, battery_fraction=1.0)  # fmt: skip


def test_wind_gusts_follow_the_exact_ou_update_drawn_one_step_at_a_time():
    sigma, tau = 1.5, 4.0
    wind = WindModel((2.0, -1.0), sigma, tau, np.random.default_rng(7))
    ref = np.random.default_rng(7)
    g = (ref.standard_normal(2) * sigma).tolist()
    phi = math.exp(-DT / tau)
    q = sigma * math.sqrt(max(0.0, 1.0 - phi * phi))
    for _ in range(2600):
        wind.advance(DT)
        n = ref.standard_normal(2)
        g = [g[0] * phi + q * float(n[0]), g[1] * phi + q * float(n[1])]
        assert wind.velocity(0.0) == (2.0 + g[0], -1.0 + g[1])


@pytest.fixture(scope="module")
def world():
    return World(load_scenario("paper-moving-asv"), np.random.default_rng(3))


def test_helipad_pose_is_the_deck_motion_on_the_target_pose_and_safe_to_modify(world):
    for t in (0.0, 37.5, 120.25, 300.0):
        centre, R = world.helipad_pose(t)
        pose = world.target_pose(t)
        roll, pitch, heave = world.deck_motion(t)
        deck = world.scenario.target.deck_height_m
        assert centre.tolist() == [pose.x, pose.y, deck + heave]
        assert R.tolist() == rotation_rpy(roll, pitch, pose.heading_rad).tolist()
        centre[:] = 0.0
        R[:] = 0.0
        again, R2 = world.helipad_pose(t)
        assert again.tolist() == [pose.x, pose.y, deck + heave]
        assert R2.tolist() == rotation_rpy(roll, pitch, pose.heading_rad).tolist()


def test_target_velocity_is_the_speed_along_the_current_leg(world):
    route = np.asarray(world.scenario.target.route, dtype=np.float64)
    speed = world.target_speed_mps
    seen = 0
    for t in np.arange(0.0, world.scenario.duration_s, 7.0):
        v = world.target_velocity(float(t))
        if not np.any(v):
            continue
        pose = world.target_pose(float(t))
        # the leg it is on: the segment whose line the pose lies on
        for a, b in itertools.pairwise(route):
            d = (b - a) / np.hypot(*(b - a))
            off = np.array([pose.x, pose.y]) - a
            if abs(off[0] * d[1] - off[1] * d[0]) < 1e-6 and -1e-6 <= off @ d <= np.hypot(*(b - a)):
                assert v.tolist() == pytest.approx([speed * d[0], speed * d[1]], abs=1e-12)
                seen += 1
                break
    assert seen > 3


def test_decoy_poses_are_fresh_lists(world):
    poses = world.decoy_poses(5.0)
    n = len(poses)
    poses.clear()
    assert len(world.decoy_poses(6.0)) == n == len(world.scenario.decoys)
