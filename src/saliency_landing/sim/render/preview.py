"""Preview frames of a scenario: a few PNGs from the down and up cameras."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ..scenario import Scenario, load_scenario
from ..world import World
from .down import DownCameraRenderer
from .up import UpCameraRenderer


def save_preview(
    scenario: Scenario | str,
    out_dir: str | Path,
    *,
    seed: int = 0,
    time_s: float = 0.0,
    altitudes_m: tuple[float, ...] = (30.0, 15.0, 4.0),
    up_heights_m: tuple[float, ...] = (3.0, 2.0, 1.0),
) -> list[Path]:
    """Write PNG frames of a scenario (a built-in name, a TOML path or a :class:`Scenario`)
    at mission time ``time_s`` (s) for a look: the downward camera above the helipad at
    each of ``altitudes_m`` (and at 30 m above each decoy), the upward camera with the UAV
    at each of ``up_heights_m`` (m) above it. ``seed`` draws the world; returns the files
    written to ``out_dir`` (created if missing)."""
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world = World(sc, np.random.default_rng(seed))
    down = DownCameraRenderer(world)
    up = UpCameraRenderer(
        world,
        marker_size_m=sc.uav.marker_size_m,
        marker_id=sc.uav.marker_id,
        dictionary=sc.uav.marker_dictionary,
    )
    rng = np.random.default_rng(seed + 1)
    centre, _ = world.helipad_pose(time_s)
    heading = world.target_pose(time_s).heading_rad
    written = []
    for a in altitudes_m:
        pos = [centre[0] + 0.1 * a, centre[1] - 0.05 * a, centre[2] + a]
        img, _ = down.render(time_s, pos, heading + 0.4, [0.0, 0.0, 0.0], rng)
        written.append(out / f"down_{a:g}m.png")
        cv2.imwrite(str(written[-1]), img)
    for k, pose in enumerate(world.decoy_poses(time_s)):
        img, _ = down.render(time_s, [pose.x + 3, pose.y + 2, 30.0], 0.3, [0.0, 0.0, 0.0], rng)
        written.append(out / f"down_decoy{k}_30m.png")
        cv2.imwrite(str(written[-1]), img)
    for h in up_heights_m:
        pos = [centre[0] + 0.2, centre[1] - 0.1, centre[2] + h]
        img, _ = up.render(time_s, pos, [0.03, -0.05, heading + 0.5], rng)
        written.append(out / f"up_{h:g}m.png")
        cv2.imwrite(str(written[-1]), img)
    return written
