"""One simulated mission: the controller and the station flown against the simulator.

This module sits above both :mod:`.mission` (the pure logic) and :mod:`.sim` (one world
behind the ports): it steps the station at 30 Hz and the controller at 10 Hz over the
simulated link, and scores the result from the simulator's ground truth.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .camera import downward_camera, upward_camera
from .config import Params
from .interfaces.ports import AutopilotCommand
from .mission.controller import MissionController, Phase
from .mission.station import HelipadStation
from .sim.scenario import Scenario
from .sim.simulation import CONTROL_EVERY, STATION_DT_S, Simulation, mission_plan


@dataclass
class MissionResult:
    """Everything one simulated mission produced; ``summary`` holds the DESIGN.md keys."""

    summary: dict[str, Any]
    events: list[dict[str, Any]]
    trajectory: dict[str, np.ndarray]
    vantage_points: list[dict[str, Any]]
    inspections: list[dict[str, Any]]
    search_snapshots: list[tuple[str, dict[str, np.ndarray]]]
    perception_snapshots: list[dict[str, Any]]
    grid: Any = None


def _detector_hit(detection, truth) -> bool:
    if detection is None or truth is None or truth.helipad_center_px is None:
        return False
    d = math.hypot(
        detection.center_px[0] - truth.helipad_center_px[0],
        detection.center_px[1] - truth.helipad_center_px[1],
    )
    return d <= 0.5 * max(truth.helipad_radius_px, 2.0)


def _outcome(touchdown) -> tuple[str, str | None]:
    if touchdown is None:
        return "timeout", None
    if touchdown.surface == "water":
        return "crashed", "water"
    if touchdown.surface == "ground":
        return "crashed", None
    return ("crashed" if touchdown.crashed else "landed"), touchdown.surface


def run_mission(
    scenario: Scenario,
    *,
    seed: int,
    params: Params | None = None,
    search: str | None = None,
    progress: bool = False,
    snapshots: bool = True,
) -> MissionResult:
    """Fly one mission in the simulator: controller at 10 Hz, station at 30 Hz, over the lossy link.

    Returns a :class:`MissionResult` whose summary is computed from the simulator's
    ground truth (touchdown point, what was in view), never from the controller's beliefs.
    """
    params = params or Params()
    wall0 = time.perf_counter()
    down_camera, up_camera = downward_camera(), upward_camera()
    sim = Simulation(scenario, down_camera=down_camera, up_camera=up_camera)
    out = sim.reset(seed)
    ctrl_rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5EA7C4]))
    ctrl = MissionController(
        mission_plan(scenario), params, camera=down_camera, rng=ctrl_rng, search=search
    )
    station = HelipadStation(
        up_camera,
        marker_size_m=scenario.uav.marker_size_m,
        marker_id=scenario.uav.marker_id,
        dictionary=scenario.uav.marker_dictionary,
    )
    command = AutopilotCommand.hold()
    events: list[dict[str, Any]] = []
    traj: dict[str, list] = {"t": [], "uav": [], "target": [], "decoys": [], "phase": []}
    detector = {"frames": 0, "hits": 0}
    phase_mission_s: dict[str, float] = {}
    phase_wall_s: dict[str, float] = {}
    search_snaps: list[tuple[str, dict[str, np.ndarray]]] = []
    percep: list[dict[str, Any]] = []
    seen_labels: set[str] = set()
    outcome = None
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(scenario.duration_s), unit="sim-s", desc=scenario.name, leave=False)
    tick = 0
    last_phase = ctrl.phase
    last_wall = time.perf_counter()
    while True:
        t = sim.time_s
        st = station.step(t, out.asv.state, out.asv.frame, sim.receive("asv"))
        for msg in st.messages:
            sim.send("asv", msg)
        if tick % CONTROL_EVERY == 0:
            down_truth = out.truth.down
            frame = out.uav.frame
            c = ctrl.step(t, out.uav.state, frame, sim.receive("uav"))
            for msg in c.messages:
                sim.send("uav", msg)
            command = c.command
            for tr in c.transitions:
                events.append({"kind": "transition", **tr.to_json()})
                if tr.target == Phase.LOCAL_SEARCH or tr.target == Phase.PREP_DESCENT:
                    search_snaps.append(
                        (
                            f"t = {t:.0f} s, site {ctrl.sites_visited}",
                            ctrl.search.maps,  # already copies
                        )
                    )
            for ev in c.events:
                events.append({"kind": "event", **ev})
            dbg = c.perception
            if dbg.detector_ran and down_truth is not None and down_truth.helipad_fully_in_view:
                detector["frames"] += 1
                detector["hits"] += int(_detector_hit(dbg.detection, down_truth))
            if snapshots and frame is not None and dbg.maps is not None:
                label = _snapshot_label(ctrl, dbg)
                if label and label not in seen_labels:
                    seen_labels.add(label)
                    percep.append(
                        {
                            "label": label,
                            "time_s": t,
                            "frame": frame.copy(),
                            "saliency": dbg.maps.saliency.copy(),
                            "scale": dbg.maps.scale,
                            "track": dbg.track,
                            "detection": dbg.detection,
                            "objects": list(dbg.objects[:5]),
                            "altitude_m": float(out.uav.state.position_enu_m[2]),
                        }
                    )
            tp = out.truth.target_pose
            traj["t"].append(t)
            traj["uav"].append(np.asarray(out.truth.uav_position_enu, dtype=np.float64).copy())
            traj["target"].append((tp.x, tp.y, tp.heading_rad))
            traj["decoys"].append([(d.x, d.y) for d in out.truth.decoy_poses])
            traj["phase"].append(ctrl.phase.value)
            if ctrl.phase == Phase.ABORT:
                outcome = ("aborted", None)
        now = time.perf_counter()
        phase_wall_s[last_phase.value] = phase_wall_s.get(last_phase.value, 0.0) + now - last_wall
        last_wall = now
        phase_mission_s[ctrl.phase.value] = (
            phase_mission_s.get(ctrl.phase.value, 0.0) + STATION_DT_S
        )
        last_phase = ctrl.phase
        if outcome is not None:
            break
        render_down = command.camera_on and (tick + 1) % CONTROL_EVERY == 0
        out = sim.step(
            command,
            STATION_DT_S,
            render_down=render_down,
            render_up=station.camera_active(t + STATION_DT_S),
        )
        tick += 1
        if bar is not None and tick % 30 == 0:
            bar.update(1)
            bar.set_postfix_str(ctrl.phase.value)
        if out.truth.touchdown is not None or sim.done:
            outcome = _outcome(out.truth.touchdown)
            break
    if bar is not None:
        bar.close()
    td = out.truth.touchdown
    summary = {
        "scenario": scenario.name,
        "seed": int(seed),
        "search": ctrl.search_strategy,
        "outcome": outcome[0],
        "landed_on": outcome[1],
        "landing_error_m": None
        if td is None or td.helipad_error_m is None
        else round(float(td.helipad_error_m), 4),
        "sites_visited": ctrl.sites_visited,
        "inspections": ctrl.inspections,
        "time_to_find_s": None if ctrl.time_found_s is None else round(ctrl.time_found_s, 2),
        "mission_time_s": round(float(sim.time_s), 2),
        "wall_time_s": round(time.perf_counter() - wall0, 3),
        "frames_processed": ctrl.frames_processed,
        "station_frames": station.frames_processed,
        "detector": detector,
        "abort_reason": ctrl.abort_reason,
        "final_phase": ctrl.phase.value,
        "phase_time_s": {k: round(v, 1) for k, v in phase_mission_s.items()},
        "phase_wall_s": {k: round(v, 3) for k, v in phase_wall_s.items()},
    }
    if td is not None:
        summary["touchdown"] = {
            "time_s": round(float(td.time_s), 2),
            "position_enu_m": [round(float(v), 3) for v in td.position_enu],
            "surface": td.surface,
            "impact_speed_mps": round(float(td.impact_speed_mps), 3),
        }
    trajectory = {
        "t": np.asarray(traj["t"]),
        "uav": np.asarray(traj["uav"]).reshape(-1, 3),
        "target": np.asarray(traj["target"]).reshape(-1, 3),
        "decoys": np.asarray(traj["decoys"], dtype=np.float64).reshape(len(traj["t"]), -1, 2),
        "phase": np.asarray(traj["phase"]),
    }
    return MissionResult(
        summary=summary,
        events=events,
        trajectory=trajectory,
        vantage_points=list(ctrl.vantage_points),
        inspections=list(ctrl.inspection_log),
        search_snapshots=search_snaps,
        perception_snapshots=percep,
        grid=ctrl.grid,
    )


def _snapshot_label(ctrl, dbg) -> str | None:
    """Key moments worth a figure (the paper's Figs. 2, 3, 9-11)."""
    phase, sub = ctrl.phase, ctrl.sub
    if phase == Phase.TAKEOFF_LEARN:
        if dbg.detection is not None:
            return "takeoff: detector guides learning"
        if dbg.track is not None and not dbg.track.lost:
            return "takeoff: CamShift guides learning"
    if phase == Phase.LOCAL_SEARCH and dbg.objects:
        return "local search: objects of interest"
    if phase == Phase.CLOSE_IN and sub == "phase1" and dbg.track is not None:
        return "close-in phase 1: CamShift"
    if phase == Phase.CLOSE_IN and dbg.detection is not None:
        return "close-in phase 2: moment detector"
    return None


def run_mission_summary(
    scenario: Scenario, *, seed: int, params: Params | None = None, search: str | None = None
) -> dict[str, Any]:
    """The summary of :func:`run_mission` alone (what campaigns collect)."""
    return run_mission(scenario, seed=seed, params=params, search=search, snapshots=False).summary
