"""Navigation sensors: Gauss-Markov GPS bias, white noise, glitches, range finder, lat/lon."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saliency_landing.errors import ConfigError
from saliency_landing.geo import LocalFrame
from saliency_landing.sim.sensors import AsvSensors, SensorParams, UavSensors

FRAME = LocalFrame(38.6606, -9.2034)
EXACT = SensorParams(
    gps_noise_std_m=0.0,
    gps_bias_std_m=0.0,
    baro_noise_std_m=0.0,
    baro_bias_std_m=0.0,
    velocity_noise_std_mps=0.0,
    heading_noise_std_rad=0.0,
    attitude_noise_std_rad=0.0,
    range_noise_std_m=0.0,
    range_noise_fraction=0.0,
)


def measure(sensors, t=0.0, pos=(10.0, -20.0, 30.0), height=29.5, **kw):
    kw.setdefault("armed", True)
    kw.setdefault("landed", False)
    kw.setdefault("battery_fraction", 0.9)
    return sensors.measure(t, np.array(pos), np.array([1.0, 2.0, -0.5]), 0.7, height, **kw)


def test_exact_sensors_report_the_truth_and_its_latitude_longitude():
    s = UavSensors(FRAME, np.random.default_rng(0), EXACT)
    st = measure(s)
    assert st.position_enu_m.tolist() == [10.0, -20.0, 30.0]
    assert st.velocity_enu_mps.tolist() == [1.0, 2.0, -0.5]
    assert st.yaw_rad == pytest.approx(0.7) and st.altitude_agl_m == 29.5
    lat, lon = FRAME.enu_to_latlon(10.0, -20.0)
    assert (st.lat_deg, st.lon_deg) == (pytest.approx(float(lat)), pytest.approx(float(lon)))
    back = FRAME.latlon_to_enu(st.lat_deg, st.lon_deg)
    assert np.hypot(back[0] - 10.0, back[1] + 20.0) < 1e-3
    assert st.armed and not st.landed and st.battery_fraction == 0.9
    assert s.nav_error_enu == (0.0, 0.0, 0.0)


def test_glitch_moves_the_estimate_by_the_jump():
    s = UavSensors(
        FRAME,
        np.random.default_rng(0),
        EXACT,
        glitch=lambda t: (6.0, 0.0) if t >= 5 else (0.0, 0.0),
    )
    assert measure(s, t=4.0).position_enu_m.tolist() == [10.0, -20.0, 30.0]
    assert measure(s, t=5.0).position_enu_m.tolist() == [16.0, -20.0, 30.0]
    assert s.nav_error_enu == (6.0, 0.0, 0.0)


def test_gps_bias_is_gauss_markov_with_the_configured_std_and_correlation():
    params = SensorParams(
        gps_bias_std_m=0.7, gps_bias_tau_s=2.0, baro_bias_std_m=0.3, baro_bias_tau_s=2.0
    )
    s = UavSensors(FRAME, np.random.default_rng(1), params)
    dt = 0.5
    biases = []
    for _ in range(30000):
        s.advance(dt)
        biases.append(s.bias_enu)
    b = np.array(biases)
    assert b.std(axis=0) == pytest.approx([0.7, 0.7, 0.3], rel=0.05)
    assert np.abs(b.mean(axis=0)).max() < 0.05
    rho = [np.mean(b[1:, k] * b[:-1, k]) / np.var(b[:, k]) for k in range(3)]
    assert rho == pytest.approx([math.exp(-dt / 2.0)] * 3, abs=0.02)


def test_bias_statistics_do_not_depend_on_the_step():
    # Var(b(T) - b(0)) = 2 sigma^2 (1 - e^(-T/tau)) whether T is one step or twenty.
    params = SensorParams(gps_bias_std_m=0.7, gps_bias_tau_s=1.0)
    expected = 2 * 0.7**2 * (1 - math.exp(-1.0))
    for dt, n in ((0.05, 20), (1.0, 1)):
        changes = []
        for seed in range(3000):
            s = UavSensors(FRAME, np.random.default_rng(seed), params)
            b0 = s.bias_enu[0]
            for _ in range(n):
                s.advance(dt)
            changes.append(s.bias_enu[0] - b0)
        assert np.var(changes) == pytest.approx(expected, rel=0.08)


def test_white_noise_around_the_bias():
    params = SensorParams(gps_noise_std_m=0.3, gps_bias_tau_s=1e9, baro_noise_std_m=0.1)
    s = UavSensors(FRAME, np.random.default_rng(2), params)
    bias = s.bias_enu
    err = np.array([measure(s).position_enu_m - [10.0, -20.0, 30.0] for _ in range(5000)])
    assert err.mean(axis=0) == pytest.approx(bias, abs=0.02)
    assert err.std(axis=0) == pytest.approx([0.3, 0.3, 0.1], rel=0.05)


def test_range_finder_measures_to_the_surface_and_falls_back_to_baro_beyond_range():
    params = SensorParams(range_noise_std_m=0.02, range_noise_fraction=0.005, range_max_m=40.0)
    s = UavSensors(FRAME, np.random.default_rng(3), params)
    agl = np.array([measure(s, height=20.0).altitude_agl_m for _ in range(4000)])
    assert agl.mean() == pytest.approx(20.0, abs=0.005)
    assert agl.std() == pytest.approx(0.02 + 0.005 * 20.0, rel=0.05)
    far = measure(s, pos=(0.0, 0.0, 60.0), height=60.0)
    assert far.altitude_agl_m == far.position_enu_m[2]  # the baro altitude above the datum


def test_asv_sensors_report_the_helipad_position_and_deck_attitude():
    s = AsvSensors(FRAME, np.random.default_rng(0), EXACT)
    st = s.measure(3.0, (40.0, 50.0), 1.2, (0.3, 0.4), roll_rad=0.05, pitch_rad=-0.02)
    e, n = FRAME.latlon_to_enu(st.lat_deg, st.lon_deg)
    assert np.hypot(e - 40.0, n - 50.0) < 1e-3
    assert (st.heading_rad, st.roll_rad, st.pitch_rad) == (pytest.approx(1.2), 0.05, -0.02)
    assert st.velocity_enu_mps.tolist() == [0.3, 0.4] and st.time_s == 3.0


def test_same_seed_same_measurements():
    a = UavSensors(FRAME, np.random.default_rng(9))
    b = UavSensors(FRAME, np.random.default_rng(9))
    for _ in range(20):
        a.advance(0.1)
        b.advance(0.1)
        sa, sb = measure(a), measure(b)
        assert sa.position_enu_m.tolist() == sb.position_enu_m.tolist()
        assert (sa.lat_deg, sa.altitude_agl_m) == (sb.lat_deg, sb.altitude_agl_m)


def test_bad_params_are_named():
    with pytest.raises(ConfigError, match=r"^gps_bias_tau_s = 0: must be > 0$"):
        SensorParams(gps_bias_tau_s=0)
    with pytest.raises(ConfigError, match=r"^range_noise_fraction = -0.01: must be >= 0$"):
        SensorParams(range_noise_fraction=-0.01)
