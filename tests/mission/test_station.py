import math

import numpy as np
import pytest

from saliency_landing.camera import zenith_rotation
from saliency_landing.interfaces.ports import AsvState
from saliency_landing.mission.station import camera_to_enu, world_from_deck


def _asv(heading, roll=0.0, pitch=0.0):
    return AsvState(
        time_s=0.0,
        lat_deg=0.0,
        lon_deg=0.0,
        heading_rad=heading,
        velocity_enu_mps=np.zeros(2),
        roll_rad=roll,
        pitch_rad=pitch,
    )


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
    # rolling the deck by +10 deg (starboard down about the bow axis) tilts the camera's zenith towards starboard
    roll = math.radians(10.0)
    up = camera_to_enu(np.array([0.0, 0.0, 1.0]), _asv(0.0, roll=roll))
    np.testing.assert_allclose(up, [0.0, -math.sin(roll), math.cos(roll)], atol=1e-12)
    r = world_from_deck(0.1, -0.2, 0.3)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
