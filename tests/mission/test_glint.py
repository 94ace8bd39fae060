"""The glint zone learned from the mean of the downward frames (mission.glint)."""

import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.mission.glint import (
    GlintZone,
    SunGeometry,
    facet_tilt_deg,
    glint_past_nadir_deg,
    glint_sweep,
    nadir_in_glint,
    sun_side_hidden_m,
    sunward_offset,
    view_glint_tilt_deg,
)

CAM = downward_camera()
SUN = np.array([0.4545, -0.4545, 0.766])  # 50 deg up, in the south-east
SUN /= np.linalg.norm(SUN)


def _pixel_tilts(yaw_rad=0.0):
    u, v = np.meshgrid(np.arange(CAM.width) + 0.5, np.arange(CAM.height) + 0.5)
    ground = CAM.pixel_to_ground(
        np.stack([u.ravel(), v.ravel()], 1), altitude_m=30.0, yaw_rad=yaw_rad
    )
    return facet_tilt_deg(SUN, ground, (0.0, 0.0, 30.0)).reshape(CAM.height, CAM.width)


def _frames(rng, n, sigma_deg, yaw_rad=0.0, peak=150.0):
    tilt = _pixel_tilts(yaw_rad)
    glint = 0.0 if sigma_deg is None else peak * np.exp(-((tilt / sigma_deg) ** 2))
    for _ in range(n):
        sea = 60.0 + rng.normal(0.0, 12.0, tilt.shape)
        yield np.clip(sea + glint, 0, 255).astype(np.uint8)


def test_tilt_is_half_the_angle_between_sun_and_camera():
    # straight under a camera with the sun at the zenith the facet is flat
    assert facet_tilt_deg(np.array([0.0, 0.0, 1.0]), [(0.0, 0.0)], (0.0, 0.0, 30.0))[0] == 0.0
    # the sun 40 deg from the zenith, the camera overhead: the facet bisects, 20 deg
    sun = np.array([math.sin(math.radians(40)), 0.0, math.cos(math.radians(40))])
    assert facet_tilt_deg(sun, [(0.0, 0.0)], (0.0, 0.0, 30.0))[0] == pytest.approx(20.0)


@pytest.mark.parametrize("sigma", [5.0, 8.0, 11.0])
def test_radius_follows_the_glint_width(sigma):
    zone = GlintZone(CAM, SUN, default_deg=18.0, margin_deg=2.0, excess_dn=5.0, min_frames=30)
    rng = np.random.default_rng(1)
    for frame in _frames(rng, 30, sigma):
        zone.add(frame, 0.0)
    assert zone.learned
    edge = sigma * math.sqrt(math.log(150.0 / 5.0))  # where the glint falls to 5 DN
    assert zone.radius_deg == pytest.approx(edge + 2.0, abs=2.5)


def test_prior_until_enough_frames_and_no_glint_gives_zero():
    zone = GlintZone(CAM, SUN, default_deg=18.0, min_frames=20)
    rng = np.random.default_rng(2)
    for k, frame in enumerate(_frames(rng, 20, None)):
        assert zone.radius_deg == 18.0, k
        zone.add(frame, 0.0)
    assert zone.learned and zone.radius_deg == 0.0


def test_blank_frames_are_skipped_and_each_frame_is_binned_at_its_own_yaw():
    zone = GlintZone(CAM, SUN, default_deg=18.0, min_frames=10)
    zone.add(np.zeros((CAM.height, CAM.width, 3), np.uint8), 0.0)
    zone.add(np.full((CAM.height, CAM.width, 3), 255, np.uint8), 0.0)
    assert zone.frames == 0
    rng = np.random.default_rng(3)
    for frame in _frames(rng, 5, 8.0):
        zone.add(frame, 0.0)
    for frame in _frames(rng, 5, 8.0, yaw_rad=1.0):  # the glint sits elsewhere in the image
        zone.add(frame, 1.0)
    assert zone.learned
    edge = 8.0 * math.sqrt(math.log(150.0 / 5.0))
    assert zone.radius_deg == pytest.approx(edge + 2.0, abs=2.5)


def test_without_sun_nothing_is_in_glint():
    zone = GlintZone(CAM, None, default_deg=18.0, min_frames=1)
    zone.add(np.full((CAM.height, CAM.width), 200, np.uint8), 0.0)
    assert not zone.learned
    # every view's tilt is 90 deg, above any radius
    assert view_glint_tilt_deg(zone.sun_enu, np.array([0.0, 0.0, 30.0]), 0.0, (0.0, 0.0)) == 90.0
    assert zone.radius_deg == 18.0


def test_rendered_sea_rougher_sea_wider_glint():
    """On the simulator's sea the learned radius grows with the sea state (Cox-Munk slopes)."""
    from saliency_landing.sim.render import DownCameraRenderer
    from saliency_landing.sim.scenario import scenario_from_dict
    from saliency_landing.sim.world import World

    radii = {}
    for state in (0, 3):
        scenario = scenario_from_dict(
            {"name": "glint", "surface": {"sea_state": state, "sun_elevation_deg": 50.0}}
        )
        world = World(scenario, np.random.default_rng(0))
        down = DownCameraRenderer(world)
        zone = GlintZone(CAM, world.sun_direction_enu, default_deg=18.0, min_frames=80)
        rng = np.random.default_rng(1)
        for k in range(80):  # a straight transit 200 m off the ASV, 0.5 m a frame
            frame, _ = down.render(
                300.0 + 0.1 * k, (200.0 + 0.5 * k, 50.0, 30.0), 0.0, (5.0, 0.0), rng
            )
            zone.add(frame, 0.0)
        radii[state] = zone.radius_deg
    assert 6.0 <= radii[0] <= 15.0
    assert radii[3] >= radii[0] + 8.0


# ---------------------------------------------------------------- the glint geometry


def _sun(elevation_deg: float, east: float, north: float) -> np.ndarray:
    """Unit vector to a sun ``elevation_deg`` up, its horizontal direction (east, north)."""
    e = math.radians(elevation_deg)
    h = math.hypot(east, north)
    return np.array([math.cos(e) * east / h, math.cos(e) * north / h, math.sin(e)])


def test_sun_geometry_is_the_zenith_angle_and_the_horizontal_direction():
    sun = SunGeometry.from_enu(_sun(50.0, 1.0, 0.0))  # due east
    assert sun.zenith_deg == pytest.approx(40.0)
    assert sun.xy_norm == pytest.approx(math.cos(math.radians(50.0)))
    assert sun.unit_xy == pytest.approx([1.0, 0.0])
    assert SunGeometry.from_enu(np.array([0.0, 0.0, 1.0])) is None  # overhead
    assert SunGeometry.from_enu(None) is None


def test_the_glint_reaches_2r_minus_z_past_the_nadir():
    # R = 26 deg, Z = 40 deg: 12 deg past the nadir, on the side away from the sun (west)
    assert glint_past_nadir_deg(26.0, 40.0) == pytest.approx(12.0)
    sun_enu = _sun(50.0, 1.0, 0.0)
    west = -30.0 * math.tan(math.radians(12.0))
    # there the mirroring facet bisects the sun (40 deg) and the camera (12 deg): 26 deg = R
    assert view_glint_tilt_deg(sun_enu, np.array([0.0, 0.0, 30.0]), 0.0, (west, 0.0)) == (
        pytest.approx(26.0)
    )
    sun = SunGeometry.from_enu(sun_enu)
    assert nadir_in_glint(26.0, sun, nadir_deg=2.0)
    assert not nadir_in_glint(21.0, sun, nadir_deg=2.0)  # 2 deg past: within the tolerance
    assert not nadir_in_glint(26.0, None, nadir_deg=2.0)


def test_the_sunward_offset_by_hand():
    sun_enu = _sun(50.0, 1.0, 0.0)
    sun = SunGeometry.from_enu(sun_enu)
    kw = dict(altitude_m=30.0, hover_deg=6.0, nadir_deg=2.0, cell_m=25.0)
    # theta = 2 x 26 - 40 + 6 = 18 deg towards the sun: 30 tan(18 deg) = 9.75 m east
    offset = sunward_offset(sun, 26.0, **kw)
    assert offset == pytest.approx([30.0 * math.tan(math.radians(18.0)), 0.0])
    # from there the point is 18 deg on the anti-sun side: (40 + 18) / 2 = 29 deg = R + 3
    hover = np.array([offset[0], offset[1], 30.0])
    assert view_glint_tilt_deg(sun_enu, hover, 0.0, (0.0, 0.0)) == pytest.approx(29.0)
    # half as high, half as far (the angles do not depend on the height)
    assert sunward_offset(sun, 26.0, **{**kw, "altitude_m": 15.0}) == pytest.approx(offset / 2)
    # a low sun (Z = 70) and a wide glint (60): theta = 56 deg, 44 m, capped at 0.45 cell
    low = SunGeometry.from_enu(_sun(20.0, -1.0, 0.0))
    assert sunward_offset(low, 60.0, **kw) == pytest.approx([-0.45 * 25.0, 0.0])
    # no offset over a clear nadir (2 x 18 - 40 < 2) or with the hover off
    assert not np.any(sunward_offset(sun, 18.0, **kw))
    assert not np.any(sunward_offset(sun, 26.0, **{**kw, "hover_deg": -1.0}))


def _clear_from(sun_enu, uav_xy, yaw_rad, points, radius_deg, altitude_m=30.0):
    """Which ground points (N, 2) a hover ``altitude_m`` above ``uav_xy`` sees well in view
    (a tenth of the image height inside the frame) and out of the glint (tilt >= R)."""
    uv = CAM.ground_to_pixel(points, altitude_m=altitude_m, position_enu=uav_xy, yaw_rad=yaw_rad)
    m = 0.1 * CAM.height
    inside = (uv[:, 0] >= m) & (uv[:, 0] < CAM.width - m)
    inside &= (uv[:, 1] >= m) & (uv[:, 1] < CAM.height - m)
    uav = np.array([uav_xy[0], uav_xy[1], altitude_m])
    tilt = np.array([view_glint_tilt_deg(sun_enu, uav, 0.0, p) for p in points])
    return inside & (tilt >= radius_deg)


def test_the_sweep_sees_its_cell_clear_between_the_glint_and_the_images_border():
    sun_enu = _sun(50.0, 0.0, -1.0)  # due south
    sun = SunGeometry.from_enu(sun_enu)
    s = sun.unit_xy
    b, radius = 6.0, 26.0
    start, end, yaw = glint_sweep(
        sun, radius, camera=CAM, altitude_m=30.0, cell_m=25.0, baseline_m=b
    )
    # on the sun's axis through the cell's centre, from the sun's side away from it
    assert start[0] == pytest.approx(0.0, abs=1e-9) and end[0] == pytest.approx(0.0, abs=1e-9)
    assert start @ s > 12.5 and end @ s <= start @ s - b
    # the image's long (u) side along the sweep
    uv = CAM.ground_to_pixel(np.array([(0.0, 0.0), 10 * s]), altitude_m=30.0, yaw_rad=yaw)
    du, dv = np.abs(uv[1] - uv[0])
    assert dv < 1e-6 * du
    # the glint's edge seen from the start, on the axis: where the tilt reaches R
    lo, hi, uav = 0.0, 30.0, np.array([*start, 30.0])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        tilt = view_glint_tilt_deg(sun_enu, uav, 0.0, start - mid * s)
        lo, hi = (mid, hi) if tilt < radius else (lo, mid)
    edge = start @ s - hi  # the glint's edge, along s from the cell's centre
    # the cell's sun-side edge (12.5 m along s) is just out of the glint at the start
    assert edge - b <= 12.5 <= edge
    # and its far edge still well in view at the end
    far_edge = -12.5 * s
    assert _clear_from(sun_enu, end, yaw, far_edge[None], radius)[0]
    # every point of the cell across the 0.8 of the footprint's short side that is well in
    # view is seen clear from some point of the sweep, over at least half a baseline of it
    across = 0.4 * CAM.footprint_m(30.0)[1]
    g = np.arange(-12.5, 12.51, 0.5)
    pts = np.array([(x, y) for x in g for y in g if abs(x) < across - 0.1])
    path = [start + (end - start) * k / 200 for k in range(201)]
    clear = np.array([_clear_from(sun_enu, o, yaw, pts, radius) for o in path])
    assert clear.any(axis=0).all()
    along = np.array([o @ s for o in path])
    spans = [np.ptp(along[clear[:, j]]) for j in range(len(pts))]
    assert min(spans) >= 0.5 * b - np.ptp(along) / 200


def test_the_sun_side_hidden_by_the_glint_by_hand():
    sun = SunGeometry.from_enu(_sun(50.0, 1.0, -1.0))  # south-east
    # R = 18: the glint starts Z - 2 R = 4 deg sunward, 30 tan(4 deg) = 2.1 m; the cell
    # reaches 12.5 (sin 45 + cos 45) = 17.7 m along the diagonal
    hidden = sun_side_hidden_m(sun, 18.0, altitude_m=30.0, cell_m=25.0)
    assert hidden == pytest.approx(12.5 * math.sqrt(2.0) - 30.0 * math.tan(math.radians(4.0)))
    # a glint reaching past the nadir hides it all: nothing of the cell is clear sunward
    assert sun_side_hidden_m(sun, 26.0, altitude_m=30.0, cell_m=25.0) == pytest.approx(
        12.5 * math.sqrt(2.0)
    )


def test_the_view_tilt_measures_the_height_from_the_deck_and_is_90_without_a_sun():
    sun_enu = _sun(50.0, 1.0, 0.0)
    high = view_glint_tilt_deg(sun_enu, np.array([0.0, 0.0, 32.0]), 2.0, (-5.0, 0.0))
    assert high == pytest.approx(view_glint_tilt_deg(sun_enu, np.array([0, 0, 30.0]), 0, (-5, 0)))
    # 5 m west of the nadir from 30 m: theta = atan(5 / 30); the facet bisects: (40 + theta) / 2
    assert high == pytest.approx((40.0 + math.degrees(math.atan(5.0 / 30.0))) / 2)
    assert view_glint_tilt_deg(None, np.array([0.0, 0.0, 30.0]), 0.0, (0.0, 0.0)) == 90.0
