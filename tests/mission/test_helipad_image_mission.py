"""A mission over a pad of another design, given to the simulator and the UAV by the scenario."""

import math

import cv2
import numpy as np
import pytest

from saliency_landing.runner import run_mission_summary
from saliency_landing.sim.scenario import load_scenario

#: A pad of the paper's kind unlike the built-in one: a blue square, the ring's outer radius
#: 0.40 of the side and 0.07 wide, an H of bars 0.08 wide, 0.44 tall at x = +-0.15.
RING_OUTER, RING_WIDTH = 0.40, 0.07
BAR_W, BAR_H, BAR_X, CROSS_H = 0.08, 0.44, 0.15, 0.08


def draw_pad(n: int) -> np.ndarray:
    """The pad above, ``n`` px a side, BGR (drawn 4x larger and area-averaged)."""
    m = 4 * n
    img = np.empty((m, m, 3), np.uint8)
    img[:] = (150, 70, 20)
    c = (m - 1) / 2
    white = (245, 245, 245)
    mid = (RING_OUTER - RING_WIDTH / 2) * m
    cv2.circle(img, (round(c), round(c)), round(mid), white, round(RING_WIDTH * m))

    def rect(x0, y0, x1, y1):
        p0, p1 = (round(c + x0 * m), round(c + y0 * m)), (round(c + x1 * m), round(c + y1 * m))
        cv2.rectangle(img, p0, p1, white, -1)

    for sx in (-1, 1):
        rect(sx * BAR_X - BAR_W / 2, -BAR_H / 2, sx * BAR_X + BAR_W / 2, BAR_H / 2)
    rect(-BAR_X, -CROSS_H / 2, BAR_X, CROSS_H / 2)
    return cv2.resize(img, (n, n), interpolation=cv2.INTER_AREA)


SCENARIO = """\
name = "quick-blue-pad"
duration_s = 600

[home]
lat = 38.6606
lon = -9.2034

[surface]
kind = "sea"
sea_state = 1

[target]
route = [[0, 0], [12, 9]]
speed_mps = 0.5
depart_after_s = 5
reports_position = "takeoff-only"
helipad_image = "pads/blue.png"

[uav]
remote_site = [50, 33]
task_s = 10
speed_mps = 5.0

[wind]
mean_mps = [1.0, 0.0]
gust_std_mps = 0.3
"""


@pytest.mark.slow
def test_a_mission_lands_on_a_pad_of_another_design_named_by_the_scenario(tmp_path):
    (tmp_path / "pads").mkdir()
    assert cv2.imwrite(str(tmp_path / "pads" / "blue.png"), draw_pad(600))
    (tmp_path / "s.toml").write_text(SCENARIO)
    scenario = load_scenario(tmp_path / "s.toml")
    assert scenario.target.helipad_image == str((tmp_path / "pads" / "blue.png").resolve())
    s = run_mission_summary(scenario, seed=0)
    assert s["outcome"] == "landed"
    assert s["landed_on"] == "target"
    assert math.isfinite(s["landing_error_m"]) and s["landing_error_m"] < 0.5
