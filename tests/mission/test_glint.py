"""The glint zone learned from the mean of the downward frames (mission.glint)."""

import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.mission.glint import GlintZone, facet_tilt_deg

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
    assert zone.tilt_deg((0.0, 0.0, 30.0), (0.0, 0.0)) == 90.0  # above any radius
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
