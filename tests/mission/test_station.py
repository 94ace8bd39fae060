import functools
import math

import cv2
import numpy as np
import pytest

from saliency_landing.camera import upward_camera, zenith_rotation
from saliency_landing.config import MarkerParams
from saliency_landing.interfaces.ports import (
    AssistRequest,
    AsvPlan,
    AsvState,
    CurrentForecast,
    DeckMotionReport,
    Frame,
    PositionReport,
    RelativePoseReport,
)
from saliency_landing.mission.station import HelipadStation, camera_to_enu, world_from_deck
from saliency_landing.perception.marker import MarkerPoseEstimator

MARKER_M = 0.3
BACKGROUND = 170


def _asv(heading, roll=0.0, pitch=0.0, velocity=(0.0, 0.0), time_s=0.0):
    return AsvState(
        time_s=time_s,
        lat_deg=38.66,
        lon_deg=-9.2,
        heading_rad=heading,
        velocity_enu_mps=np.asarray(velocity, dtype=np.float64),
        roll_rad=roll,
        pitch_rad=pitch,
    )


# --------------------------------------------------------------------------- planted geometry


def _rot(axis, angle_rad):
    """Right-handed rotation by ``angle_rad`` about the unit ``axis`` (Rodrigues, via OpenCV)."""
    return cv2.Rodrigues(np.asarray(axis, dtype=np.float64) * angle_rad)[0]


def deck_axes_enu(heading, roll=0.0, pitch=0.0):
    """The deck's bow, port and up axes in ENU: yaw about up, then pitch about port, roll
    about bow (each about the axis as already turned)."""
    r = _rot((0, 0, 1), heading) @ _rot((0, 1, 0), pitch) @ _rot((1, 0, 0), roll)
    return r[:, 0], r[:, 1], r[:, 2]


def camera_from_enu(heading, roll=0.0, pitch=0.0):
    """The deck camera's rows in ENU: image x to port, image y to the stern, optical axis up."""
    bow, port, up = deck_axes_enu(heading, roll, pitch)
    return np.stack([port, -bow, up])


def marker_under_uav(offset_enu, uav_yaw, heading, roll=0.0, pitch=0.0):
    """Marker-to-camera (R, t) of a level UAV's face-down marker at ``offset_enu`` metres
    from the deck camera, its x axis along the UAV's yaw."""
    x = np.array([math.cos(uav_yaw), math.sin(uav_yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])  # out of the printed face: down at the deck
    world_from_marker = np.stack([x, np.cross(z, x), z], axis=1)
    r_cw = camera_from_enu(heading, roll, pitch)
    return r_cw @ world_from_marker, r_cw @ np.asarray(offset_enu, dtype=np.float64)


@functools.cache
def _pixel_rays(supersample=2):
    """Normalised (x/z, y/z) rays of the upward camera's sub-pixels, (H*ss, W*ss, 2) float64."""
    cam = upward_camera()
    ss = supersample
    xs = (np.arange(cam.width * ss) + 0.5) / ss - 0.5
    ys = (np.arange(cam.height * ss) + 0.5) / ss - 0.5
    gx, gy = np.meshgrid(xs, ys)
    rays = cam.undistort_points(np.stack([gx.ravel(), gy.ravel()], axis=1))
    return rays.reshape(cam.height * ss, cam.width * ss, 2)


def render_markers(markers, supersample=2):
    """The grey upward-camera image of face-down ArUco markers on white plates (1.6 x side).

    ``markers`` is a list of ``(marker_id, R, t)``: marker-to-camera rotation and marker
    centre in the camera frame (m). Each sub-pixel's ray, from the fisheye model, meets the
    marker plane; the nearest marker along the ray is drawn and sub-pixels are averaged.
    """
    rays = _pixel_rays(supersample)
    h, w = rays.shape[:2]
    img = np.full((h, w), float(BACKGROUND), np.float32)
    depth = np.full((h, w), np.inf)
    dirs = np.dstack([rays, np.ones((h, w))])
    side = 96  # texels of the marker: 16 a module for a 4x4 code with its border
    plate_half = 0.8 * MARKER_M
    for marker_id, R, t in markers:
        code = cv2.aruco.generateImageMarker(
            cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), marker_id, side
        )
        pad = round(0.3 * side)
        tex = cv2.copyMakeBorder(code, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
        n = R[:, 2]
        s = (n @ t) / (dirs @ n)  # ray parameter where it meets the marker's plane
        local = (dirs * s[..., None] - t) @ R  # marker-frame point (u, v, 0)
        texels = tex.shape[0] / (2 * plate_half)
        map_x = ((local[..., 0] + plate_half) * texels - 0.5).astype(np.float32)
        map_y = ((plate_half - local[..., 1]) * texels - 0.5).astype(np.float32)
        inside = (s > 0) & (s < depth) & (np.abs(local[..., 0]) < plate_half)
        inside &= np.abs(local[..., 1]) < plate_half
        sampled = cv2.remap(tex.astype(np.float32), map_x, map_y, cv2.INTER_LINEAR)
        img[inside] = sampled[inside]
        depth[inside] = s[inside]
    small = cv2.resize(img, (w // supersample, h // supersample), interpolation=cv2.INTER_AREA)
    return np.clip(np.rint(small), 0, 255).astype(np.uint8)


def station(**kw):
    return HelipadStation(upward_camera(), marker_size_m=MARKER_M, **kw)


def assist(t):
    return [AssistRequest(sent_time_s=t, active=True)]


def poses(out):
    return [m for m in out.messages if isinstance(m, RelativePoseReport)]


def _seen(time_s, image):
    """The deck camera's frame of ``image`` at ``time_s``."""
    return Frame(time_s, image, upward_camera())


@functools.cache
def _overhead_frame(marker_id=0):
    """A frame with one marker 2 m straight above a level, east-facing deck."""
    R, t = marker_under_uav([0.0, 0.0, 2.0], 0.3, 0.0)
    return render_markers([(marker_id, R, t)])


# --------------------------------------------------------------------------- the rotation alone


def test_marker_straight_above_is_straight_above():
    rel = camera_to_enu(np.array([0.0, 0.0, 2.0]), _asv(1.234))
    np.testing.assert_allclose(rel, [0.0, 0.0, 2.0], atol=1e-12)


@pytest.mark.parametrize("heading", [0.0, 0.5, math.pi / 2, -2.0])
def test_level_deck_inverts_zenith_rotation(heading):
    # a world offset seen by the level deck camera and rotated back gives the offset again
    offset = np.array([0.7, -0.3, 1.8])
    cam = zenith_rotation(heading) @ offset
    np.testing.assert_allclose(camera_to_enu(cam, _asv(heading)), offset, atol=1e-12)


def test_port_side_is_north_when_bow_points_east():
    # camera x is the ASV's port side; with the bow east, port is north
    rel = camera_to_enu(np.array([1.0, 0.0, 0.0]), _asv(0.0))
    np.testing.assert_allclose(rel, [0.0, 1.0, 0.0], atol=1e-12)


def test_rolled_deck_tilts_the_camera_axis():
    # rolling the deck +10 deg (starboard down about the bow) tilts the zenith to starboard
    roll = math.radians(10.0)
    up = camera_to_enu(np.array([0.0, 0.0, 1.0]), _asv(0.0, roll=roll))
    np.testing.assert_allclose(up, [0.0, -math.sin(roll), math.cos(roll)], atol=1e-12)
    r = world_from_deck(0.1, -0.2, 0.3)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)


@pytest.mark.parametrize(("heading", "roll", "pitch"), [(0.4, 0.0, 0.0), (-2.1, 0.12, -0.08)])
def test_camera_to_enu_undoes_the_deck_camera_mounting(heading, roll, pitch):
    # the camera axes built from their description (port, stern, deck up) map back to ENU
    offset = np.array([0.5, -0.2, 2.2])
    cam = camera_from_enu(heading, roll, pitch) @ offset
    got = camera_to_enu(cam, _asv(heading, roll=roll, pitch=pitch))
    np.testing.assert_allclose(got, offset, atol=1e-12)


# --------------------------------------------------------------------------- position reports


def test_position_reports_every_period_at_30_hz():
    st = station(report_period_s=1.0)
    sent = []
    for k in range(100):  # 30 Hz for 3.3 s
        t = k / 30
        for msg in st.step(t, _asv(0.0, time_s=t), None, []).messages:
            assert isinstance(msg, PositionReport)
            assert (msg.lat_deg, msg.lon_deg) == (38.66, -9.2)
            sent.append(msg.sent_time_s)
    assert sent == [0.0, 1.0, 2.0, 3.0]


def test_position_reports_carry_the_asv_velocity_over_ground():
    st = station(report_period_s=1.0)
    (msg,) = st.step(0.0, _asv(0.0, velocity=(0.3, -0.4, 0.05)), None, []).messages
    assert msg.velocity_enu_mps == (0.3, -0.4)
    st = station(report_period_s=1.0)
    (msg,) = st.step(0.0, _asv(0.0, velocity=(math.nan, 0.0)), None, []).messages
    assert msg.velocity_enu_mps is None


def test_position_reports_never_closer_than_the_period():
    # irregular steps: a report goes out at the first step a full period after the last one
    st = station(report_period_s=1.0)
    times = [0.0, 0.6, 0.99, 1.1, 1.5, 2.05, 2.2, 2.9, 3.2, 3.25]
    sent = [
        m.sent_time_s
        for t in times
        for m in st.step(t, _asv(0.0, time_s=t), None, []).messages
        if isinstance(m, PositionReport)
    ]
    assert sent == [0.0, 1.1, 2.2, 3.2]


@pytest.mark.parametrize("period", [0.0, -1.0, math.inf, math.nan])
def test_report_period_must_be_positive_and_finite(period):
    with pytest.raises(ValueError) as info:
        station(report_period_s=period)
    assert str(info.value) == f"report_period_s must be > 0, got {period!r}"


# --------------------------------------------------------------------------- what is shared

PLAN = AsvPlan(0.0, waypoints_latlon_deg=((38.66, -9.2), (38.661, -9.2)), speed_mps=1.0)
FORECAST = CurrentForecast(0.0, (0.2, -0.1), 0.05)


def test_by_default_only_position_reports_go_out():
    st = station(report_period_s=1.0)
    sent = [m for k in range(400) for m in st.step(k / 30, _asv(0.0), None, []).messages]
    assert {type(m) for m in sent} == {PositionReport}


def test_plan_and_forecast_go_out_at_the_first_step_and_every_period_stamped():
    st = station(report_period_s=1.0, plan=PLAN, forecast=FORECAST, plan_period_s=10.0)
    shared = [
        m
        for k in range(30 * 25 + 1)  # 30 Hz for 25 s
        for m in st.step(k / 30, _asv(0.0, time_s=k / 30), None, []).messages
        if not isinstance(m, PositionReport)
    ]
    assert [(type(m), m.sent_time_s) for m in shared] == [
        (AsvPlan, 0.0),
        (CurrentForecast, 0.0),
        (AsvPlan, 10.0),
        (CurrentForecast, 10.0),
        (AsvPlan, 20.0),
        (CurrentForecast, 20.0),
    ]
    assert shared[2].waypoints_latlon_deg == PLAN.waypoints_latlon_deg
    assert shared[3].current_enu_mps == (0.2, -0.1) and shared[3].sigma_mps == 0.05


def test_reports_without_velocity_or_without_position():
    st = station(share_velocity=False)
    (msg,) = st.step(0.0, _asv(0.0, velocity=(0.3, -0.4)), None, []).messages
    assert isinstance(msg, PositionReport) and msg.velocity_enu_mps is None
    st = station(share_position=False, plan=PLAN)
    assert [type(m) for m in st.step(0.0, _asv(0.0), None, []).messages] == [AsvPlan]


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"plan_period_s": 0.0}, "plan_period_s = 0.0: must be > 0 (s)"),
        ({"plan": "route"}, "plan = 'route': must be an AsvPlan or None"),
        ({"forecast": (0.1, 0.2)}, "forecast = (0.1, 0.2): must be a CurrentForecast or None"),
    ],
)
def test_bad_shares_name_the_argument(kw, message):
    with pytest.raises(ValueError) as info:
        station(**kw)
    assert str(info.value) == message


# --------------------------------------------------------------------------- assist timeout


def test_camera_is_off_until_the_uav_asks():
    st = station(assist_timeout_s=5.0)
    frame = _overhead_frame()
    out = st.step(3.0, _asv(0.0), _seen(3.0, frame), [])
    assert not st.camera_active(3.0)
    assert st.frames_processed == 0 and out.pose is None and poses(out) == []


def test_camera_stops_assist_timeout_after_the_last_request():
    st = station(assist_timeout_s=5.0)
    frame = _overhead_frame()
    st.step(10.0, _asv(0.0), _seen(10.0, frame), assist(10.0))
    assert st.camera_active(15.0) and not st.camera_active(15.01)
    st.step(
        12.0, _asv(0.0), _seen(12.0, frame), assist(12.0)
    )  # a renewed request moves the deadline
    assert st.camera_active(17.0) and not st.camera_active(17.01)
    assert len(poses(st.step(16.9, _asv(0.0), _seen(16.9, frame), []))) == 1
    out = st.step(17.1, _asv(0.0), _seen(17.1, frame), [])
    assert out.pose is None and poses(out) == []
    assert st.frames_processed == 3 and st.poses_sent == 3


def test_inactive_request_stops_the_camera_at_once():
    st = station(assist_timeout_s=5.0)
    frame = _overhead_frame()
    st.step(1.0, _asv(0.0), _seen(1.0, frame), assist(1.0))
    out = st.step(2.0, _asv(0.0), _seen(2.0, frame), [AssistRequest(sent_time_s=2.0, active=False)])
    assert not st.camera_active(2.0)
    assert poses(out) == [] and st.frames_processed == 1


def test_active_camera_without_a_frame_sends_the_deck_motion_in_the_gap():
    st = station()
    out = st.step(0.0, _asv(0.0, velocity=(0.6, -0.2)), None, assist(0.0))
    assert st.camera_active(0.0)
    assert [type(m) for m in out.messages] == [PositionReport, DeckMotionReport]
    (deck,) = motions(out)
    assert deck.sent_time_s == 0.0
    np.testing.assert_array_equal(deck.asv_velocity_enu_mps, [0.6, -0.2, 0.0])
    assert st.frames_processed == 0 and st.motions_sent == 1


def motions(out):
    return [m for m in out.messages if isinstance(m, DeckMotionReport)]


def test_the_deck_motion_fills_the_gaps_between_poses_every_period():
    st = station(motion_period_s=0.2)
    frame = _overhead_frame()
    sent = []
    for k in range(60):  # 2 s at 30 Hz: poses for the first second, then the camera lost
        t = round(k / 30, 4)
        seen = _seen(t, frame) if t < 1.0 else None
        out = st.step(t, _asv(0.0, velocity=(1.0, 0.0)), seen, assist(t) if k == 0 else [])
        sent += [(type(m).__name__, m.sent_time_s) for m in out.messages[1 if k == 0 else 0 :]]
    pose_times = [t for kind, t in sent if kind == "RelativePoseReport"]
    motion_times = [t for kind, t in sent if kind == "DeckMotionReport"]
    assert len(pose_times) == 30 and max(pose_times) < 1.0
    # none while the poses come; then one 0.2 s after the last pose, and every 0.2 s
    assert all(t >= max(pose_times) + 0.2 - 1e-9 for t in motion_times)
    assert len(motion_times) == 4 and np.all(np.diff(motion_times) >= 0.2 - 1e-9)
    assert np.all(np.diff(motion_times) < 0.2 + 1 / 30 + 1e-9)


def test_no_deck_motion_unless_assisting_or_without_a_finite_velocity():
    st = station()
    assert motions(st.step(0.0, _asv(0.0, velocity=(1.0, 0.0)), None, [])) == []
    st = station()
    assert motions(st.step(0.0, _asv(0.0, velocity=(math.nan, 0.0)), None, assist(0.0))) == []


@pytest.mark.parametrize("period", [0.0, -1.0, math.inf, math.nan])
def test_motion_period_must_be_positive_and_finite(period):
    with pytest.raises(ValueError, match="motion_period_s"):
        station(motion_period_s=period)


# --------------------------------------------------------------------------- marker-id filter


@pytest.mark.parametrize("marker_id", [0, 3, 17])
def test_the_configured_marker_id_is_reported(marker_id):
    st = station(marker_id=marker_id)
    out = st.step(0.0, _asv(0.0), _seen(0.0, _overhead_frame(marker_id)), assist(0.0))
    (report,) = poses(out)
    assert report.marker_id == marker_id and out.pose.marker_id == marker_id


def test_a_marker_of_another_id_is_ignored():
    st = station(marker_id=0)
    out = st.step(0.0, _asv(0.0), _seen(0.0, _overhead_frame(3)), assist(0.0))
    assert out.pose is None and poses(out) == []
    assert st.frames_processed == 1 and st.poses_sent == 0


def test_a_torn_frame_of_the_marker_is_not_used():
    from saliency_landing.sim.faults import FrameFault, corrupt_frame

    st = station(marker_id=0)
    # the marker against a textured sky (a tear through a uniform one changes too little)
    marker = _overhead_frame(0)
    sky = cv2.GaussianBlur(np.random.default_rng(0).normal(0, 40, marker.shape), (0, 0), 2)
    frame = np.clip(marker + sky, 0, 255).astype(np.uint8)
    h = frame.shape[0]
    torn = corrupt_frame(
        frame, FrameFault("torn", tear_row=h // 2, tear_shift_px=frame.shape[1] // 5)
    )
    out = st.step(0.0, _asv(0.0), _seen(0.0, torn), assist(0.0))
    assert out.pose is None and poses(out) == [] and st.frames_torn == 1
    out = st.step(0.1, _asv(0.0), _seen(0.1, frame), assist(0.1))  # the next, whole frame
    assert len(poses(out)) == 1 and st.frames_processed == 1


def test_uav_marker_found_beside_a_larger_marker_of_another_id():
    # an estimator restricted to the UAV's id (MarkerParams.marker_id; -1 = the largest of
    # any id) finds it though a nearer, larger marker of id 5 is in view
    r0, t0 = marker_under_uav([0.6, 0.0, 2.5], 0.0, 0.0)
    r5, t5 = marker_under_uav([-0.5, 0.3, 1.5], 0.0, 0.0)
    frame = render_markers([(0, r0, t0), (5, r5, t5)])
    estimator = MarkerPoseEstimator(upward_camera(), MARKER_M, params=MarkerParams(marker_id=0))
    st = station(marker_id=0, estimator=estimator)
    (report,) = poses(st.step(0.0, _asv(0.0), _seen(0.0, frame), assist(0.0)))
    assert report.marker_id == 0
    np.testing.assert_allclose(report.relative_enu_m, [0.6, 0.0, 2.5], atol=0.03)


# --------------------------------------------------------------------------- relative pose


@pytest.mark.parametrize(
    ("offset", "uav_yaw", "heading", "roll", "pitch"),
    [
        ((0.0, 0.0, 2.0), 0.0, 0.0, 0.0, 0.0),
        ((0.5, -0.4, 2.5), 1.0, 0.7, 0.0, 0.0),
        ((-0.6, 0.3, 1.8), -2.5, 2.4, 0.0, 0.0),
        ((0.4, 0.5, 2.2), 0.4, -1.2, math.radians(8.0), math.radians(-5.0)),
    ],
)
def test_relative_pose_of_a_planted_marker(offset, uav_yaw, heading, roll, pitch):
    # a level UAV's marker at a known ENU offset from the deck camera, seen through the
    # fisheye model of the deck camera on a turned (and tilted) deck, is reported at that offset
    R, t = marker_under_uav(offset, uav_yaw, heading, roll, pitch)
    frame = render_markers([(0, R, t)])
    asv = _asv(heading, roll=roll, pitch=pitch, velocity=(0.3, -0.2), time_s=4.0)
    st = station()
    out = st.step(4.0, asv, _seen(4.0, frame), assist(4.0))
    (report,) = poses(out)
    assert report.sent_time_s == 4.0 and report.marker_id == 0
    err = np.linalg.norm(report.relative_enu_m - np.asarray(offset))
    assert err < 0.02  # 2 cm at 2-2.5 m: the estimator's ~1 cm plus the rendering's blur
    assert report.reprojection_error_px < 1.0
    np.testing.assert_array_equal(report.asv_velocity_enu_mps, [0.3, -0.2, 0.0])
    np.testing.assert_allclose(out.pose.position_m, t, atol=0.02)
    assert st.poses_sent == 1
