"""One bad frame mid-climb must not end the takeoff's learning: the lost tracker restarts from
the box last learned, scaled to the altitude (the pad's size and offset go as 1/a), or above
a_m from the detector's box."""

import dataclasses

import pytest
from mission_helpers import CAMERA, PLAIN

from saliency_landing import runner
from saliency_landing.config import Params
from saliency_landing.interfaces.ports import AutopilotCommand
from saliency_landing.mission.phases import Phase
from saliency_landing.mission.states import takeoff
from saliency_landing.mission.states.takeoff import climbed_box
from saliency_landing.sim.scenario import load_scenario
from saliency_landing.sim.simulation import CONTROL_EVERY, STATION_DT_S

BAD_AT_M = 20.0  #: the first control tick at or above this true altitude gets the bad frame


def test_a_box_seen_lower_shrinks_towards_the_principal_point():
    # principal point (319.5, 239.5): from 20 m to 40 m, size and offset halve
    assert climbed_box((299, 219, 41, 41), 20.0, 40.0, CAMERA) == (309, 229, 21, 21)
    assert climbed_box((400, 220, 40, 40), 10.0, 20.0, CAMERA) == (360, 230, 20, 20)
    # seen from lower down (a descent): it grows and is clipped to the 640 x 480 image
    assert climbed_box((500, 200, 40, 40), 15.0, 10.0, CAMERA) == (590, 180, 50, 60)
    assert climbed_box((630, 470, 10, 10), 20.0, 2.0, CAMERA) is None  # all of it outside


def _inside(box, truth) -> bool:
    """Whether the centre of ``box`` (x, y, w, h) px lies inside the ``truth`` box."""
    cx, cy = box[0] + 0.5 * box[2], box[1] + 0.5 * box[3]
    return truth[0] <= cx <= truth[0] + truth[2] and truth[1] <= cy <= truth[1] + truth[3]


def _fly_takeoff(seed: int):
    """The quick scenario's takeoff, one frame replaced by an empty ramp at ``BAD_AT_M``: the
    tracker's result on that frame, the learned entries and the true pad box of each tick."""
    sim, ctrl, station = runner.compose(load_scenario("quick"), seed, Params(), None)
    out = sim.reset(seed)
    command, tick, bad, truth = AutopilotCommand.hold(), 0, None, {}
    while ctrl.phase == Phase.TAKEOFF_LEARN:
        t = sim.time_s
        st = station.step(t, out.asv.state, out.asv.frame, sim.receive("asv"))
        for msg in st.messages:
            sim.send("asv", msg)
        if tick % CONTROL_EVERY == 0:
            frame = out.uav.frame
            corrupt = bad is None and frame is not None
            corrupt = corrupt and out.truth.uav_position_enu[2] >= BAD_AT_M
            if corrupt:
                frame = dataclasses.replace(frame, image=PLAIN)
            if out.truth.down is not None and out.truth.down.target_box_px is not None:
                truth[len(ctrl.context.perception.memory)] = out.truth.down.target_box_px
            c = ctrl.step(t, out.uav.state, frame, sim.receive("uav"))
            for msg in c.messages:
                sim.send("uav", msg)
            command = c.command
            if corrupt:
                bad = c.perception.track
        render_down, render_up = runner.cameras_next_step(command, tick, station, t)
        out = sim.step(command, STATION_DT_S, render_down=render_down, render_up=render_up)
        tick += 1
    return bad, ctrl.context.perception.memory.entries, truth


@pytest.mark.slow
@pytest.mark.parametrize("restart", ["scaled box", "detector"])
def test_one_frame_that_loses_the_tracker_mid_climb_does_not_end_the_learning(monkeypatch, restart):
    if restart == "detector":  # no scaled box: above a_m the detector must find the pad again
        monkeypatch.setattr(takeoff, "climbed_box", lambda *args: None)
    bad, entries, truth = _fly_takeoff(0)
    assert bad is not None and bad.lost  # the ramp frame lost the tracker at 20 m
    a_h = Params().mission.a_h
    after = [(k, e) for k, e in enumerate(entries) if e.altitude_m > BAD_AT_M + 0.5]
    assert len(after) > 50
    assert entries[-1].altitude_m >= a_h - 1.0  # learned up to the search altitude
    # every box learned after the restart is centred on the pad (the simulator's true box)
    centred = [_inside(e.box_px, truth[k]) for k, e in after if k in truth]
    assert len(centred) > 50 and all(centred)
