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
from .geo import GridSpec
from .interfaces.ports import AutopilotCommand, Outcome, Surface
from .mission.controller import MissionController
from .mission.phases import CloseInStep, Phase
from .mission.station import HelipadStation
from .sim.scenario import Scenario
from .sim.simulation import CONTROL_EVERY, STATION_DT_S, Simulation, mission_plan


@dataclass
class MissionResult:
    """Everything one simulated mission produced; ``summary`` holds the summary.json keys."""

    summary: dict[str, Any]
    events: list[dict[str, Any]]
    trajectory: dict[str, np.ndarray]
    vantage_points: list[dict[str, Any]]
    inspections: list[dict[str, Any]]
    search_snapshots: list[tuple[str, dict[str, np.ndarray]]]
    perception_snapshots: list[dict[str, Any]]
    grid: GridSpec | None = None


def _detector_hit(detection, truth) -> bool:
    if detection is None or truth is None or truth.helipad_center_px is None:
        return False
    d = math.hypot(
        detection.center_px[0] - truth.helipad_center_px[0],
        detection.center_px[1] - truth.helipad_center_px[1],
    )
    return d <= 0.5 * max(truth.helipad_radius_px, 2.0)


def _outcome(touchdown) -> tuple[Outcome, Surface | None]:
    """How the mission ended and what it touched down on, from the simulator's touchdown."""
    if touchdown is None:
        return Outcome.TIMEOUT, None
    surface = Surface(touchdown.surface)
    if surface is Surface.WATER:
        return Outcome.CRASHED, Surface.WATER
    if surface is Surface.GROUND:
        return Outcome.CRASHED, None
    return (Outcome.CRASHED if touchdown.crashed else Outcome.LANDED), surface


class _Recorder:
    """What the runner keeps of a mission: events, trajectory, detector statistics,
    snapshots of the search's maps and of perception, and the time spent in each phase."""

    def __init__(self, snapshots: bool):
        self.snapshots = snapshots
        self.events: list[dict[str, Any]] = []
        self.traj: dict[str, list] = {"t": [], "uav": [], "target": [], "decoys": [], "phase": []}
        self.detector = {"frames": 0, "hits": 0}
        self.phase_mission_s: dict[str, float] = {}
        self.phase_wall_s: dict[str, float] = {}
        self.search_snaps: list[tuple[str, dict[str, np.ndarray]]] = []
        self.percep: list[dict[str, Any]] = []
        self.seen_labels: set[str] = set()

    def control(self, t: float, out, ctrl: MissionController, c) -> None:
        """Record one control step's output ``c`` (the simulator's output ``out`` before it)."""
        frame = out.uav.frame
        down_truth = out.truth.down
        for tr in c.transitions:
            self.events.append({"kind": "transition", **tr.to_json()})
            if tr.target == Phase.LOCAL_SEARCH or tr.target == Phase.PREP_DESCENT:
                label = f"t = {t:.0f} s, site {ctrl.sites_visited}"
                self.search_snaps.append((label, ctrl.search.maps))  # already copies
        for ev in c.events:
            self.events.append({"kind": "event", **ev})
        dbg = c.perception
        if dbg.detector_ran and down_truth is not None and down_truth.helipad_fully_in_view:
            self.detector["frames"] += 1
            self.detector["hits"] += int(_detector_hit(dbg.detection, down_truth))
        if self.snapshots and frame is not None and dbg.maps is not None:
            self._perception_snapshot(t, out, ctrl, dbg, frame.image)
        tp = out.truth.target_pose
        self.traj["t"].append(t)
        self.traj["uav"].append(np.asarray(out.truth.uav_position_enu, dtype=np.float64).copy())
        self.traj["target"].append((tp.x, tp.y, tp.heading_rad))
        self.traj["decoys"].append([(d.x, d.y) for d in out.truth.decoy_poses])
        self.traj["phase"].append(ctrl.phase.value)

    def _perception_snapshot(self, t, out, ctrl, dbg, frame) -> None:
        label = _snapshot_label(ctrl, dbg)
        if label and label not in self.seen_labels:
            self.seen_labels.add(label)
            self.percep.append(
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

    def tick(self, last_phase: Phase, phase: Phase, wall_s: float) -> None:
        """Add one station tick's wall time to ``last_phase`` and its mission time to ``phase``."""
        self.phase_wall_s[last_phase.value] = self.phase_wall_s.get(last_phase.value, 0.0) + wall_s
        self.phase_mission_s[phase.value] = (
            self.phase_mission_s.get(phase.value, 0.0) + STATION_DT_S
        )

    def trajectory(self) -> dict[str, np.ndarray]:
        """The trajectory as arrays: t, uav (N, 3), target (N, 3), decoys (N, D, 2), phase."""
        traj = self.traj
        return {
            "t": np.asarray(traj["t"]),
            "uav": np.asarray(traj["uav"]).reshape(-1, 3),
            "target": np.asarray(traj["target"]).reshape(-1, 3),
            "decoys": np.asarray(traj["decoys"], dtype=np.float64).reshape(len(traj["t"]), -1, 2),
            "phase": np.asarray(traj["phase"]),
        }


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
    wall0 = time.perf_counter()
    sim, ctrl, station = _compose(scenario, seed, params or Params(), search)
    out = sim.reset(seed)
    command = AutopilotCommand.hold()
    rec = _Recorder(snapshots)
    outcome = None
    bar = _progress_bar(scenario) if progress else None
    tick = 0
    last_phase = ctrl.phase
    last_wall = time.perf_counter()
    while True:
        t = sim.time_s
        st = station.step(t, out.asv.state, out.asv.frame, sim.receive("asv"))
        for msg in st.messages:
            sim.send("asv", msg)
        if tick % CONTROL_EVERY == 0:
            c = ctrl.step(t, out.uav.state, out.uav.frame, sim.receive("uav"))
            for msg in c.messages:
                sim.send("uav", msg)
            command = c.command
            rec.control(t, out, ctrl, c)
            if ctrl.phase == Phase.ABORT:
                outcome = (Outcome.ABORTED, None)
        now = time.perf_counter()
        rec.tick(last_phase, ctrl.phase, now - last_wall)
        last_wall = now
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
    summary = _summary(scenario, seed, ctrl, station, sim, rec, outcome, out.truth.touchdown)
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    return MissionResult(
        summary=summary,
        events=rec.events,
        trajectory=rec.trajectory(),
        vantage_points=list(ctrl.vantage_points),
        inspections=list(ctrl.inspection_log),
        search_snapshots=rec.search_snaps,
        perception_snapshots=rec.percep,
        grid=ctrl.grid,
    )


def _compose(scenario: Scenario, seed: int, params: Params, search: str | None):
    """The simulator, the controller (its own random stream of ``seed``) and the station."""
    down_camera, up_camera = downward_camera(), upward_camera()
    sim = Simulation(scenario, down_camera=down_camera, up_camera=up_camera)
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
    return sim, ctrl, station


def _progress_bar(scenario: Scenario):
    from tqdm import tqdm

    return tqdm(total=int(scenario.duration_s), unit="sim-s", desc=scenario.name, leave=False)


def _summary(scenario, seed, ctrl, station, sim, rec: _Recorder, outcome, td) -> dict[str, Any]:
    """The summary.json keys (``wall_time_s`` is set by the caller, in its place)."""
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
        "wall_time_s": None,
        "frames_processed": ctrl.frames_processed,
        "station_frames": station.frames_processed,
        "detector": rec.detector,
        "abort_reason": ctrl.abort_reason,
        "final_phase": ctrl.phase.value,
        "phase_time_s": {k: round(v, 1) for k, v in rec.phase_mission_s.items()},
        "phase_wall_s": {k: round(v, 3) for k, v in rec.phase_wall_s.items()},
    }
    if td is not None:
        summary["touchdown"] = {
            "time_s": round(float(td.time_s), 2),
            "position_enu_m": [round(float(v), 3) for v in td.position_enu],
            "surface": td.surface,
            "impact_speed_mps": round(float(td.impact_speed_mps), 3),
        }
    return summary


def _snapshot_label(ctrl, dbg) -> str | None:
    """Key moments worth a figure (the paper's Figs. 2, 3, 9-11)."""
    phase, sub = ctrl.phase, ctrl.sub_state
    if phase == Phase.TAKEOFF_LEARN:
        if dbg.detection is not None:
            return "takeoff: detector guides learning"
        if dbg.track is not None and not dbg.track.lost:
            return "takeoff: CamShift guides learning"
    if phase == Phase.LOCAL_SEARCH and dbg.objects:
        return "local search: objects of interest"
    if phase == Phase.CLOSE_IN and sub is CloseInStep.PHASE1 and dbg.track is not None:
        return "close-in phase 1: CamShift"
    if phase == Phase.CLOSE_IN and dbg.detection is not None:
        return "close-in phase 2: moment detector"
    return None


def run_mission_summary(
    scenario: Scenario, *, seed: int, params: Params | None = None, search: str | None = None
) -> dict[str, Any]:
    """The summary of :func:`run_mission` alone (what campaigns collect)."""
    return run_mission(scenario, seed=seed, params=params, search=search, snapshots=False).summary
