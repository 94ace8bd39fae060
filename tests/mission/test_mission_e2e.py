"""Whole missions in the simulator: outcomes judged from the simulator's ground truth."""

import pytest

from saliency_landing.runner import run_mission
from saliency_landing.sim.scenario import scenario_from_dict

LOST = {
    "name": "helipad-leaves-the-grid",
    "duration_s": 420.0,
    "surface": {"kind": "sea", "sea_state": 1},
    # the ASV runs south at 4 m/s right after takeoff: off the 30x30 grid before the UAV is back
    "target": {
        "route": [[0, 0], [0, -2000]],
        "speed_mps": 4.0,
        "depart_after_s": 32,
        "reports_position": "never",
    },
    "decoys": [{"kind": "asv", "position": [45.0, 20.0]}],
    "uav": {"remote_site": [40, 0], "task_s": 5},
    "wind": {"mean_mps": [1.0, 0.0], "gust_std_mps": 0.3},
}


@pytest.mark.slow
def test_a_helipad_that_cannot_be_found_ends_in_abort_not_on_the_decoy():
    result = run_mission(scenario_from_dict(LOST), seed=2, snapshots=False)
    s = result.summary
    assert s["outcome"] == "aborted"
    assert s["landed_on"] is None and s["landing_error_m"] is None
    assert "time budget" in s["abort_reason"]
    assert s["mission_time_s"] < LOST["duration_s"]
    assert s["sites_visited"] >= 2
    aborts = [e for e in result.events if e["kind"] == "transition" and e["to"] == "abort"]
    assert len(aborts) == 1 and aborts[0]["reason"] == s["abort_reason"]
