import json
import math

import numpy as np
import pytest

from saliency_landing.config import to_dict
from saliency_landing.errors import ScenarioError
from saliency_landing.sim.scenario import (
    Scenario,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
)
from saliency_landing.sim.variation import draw_variation


def test_builtins_are_listed_with_descriptions():
    names = builtin_scenarios()
    assert set(names) == {
        "drifting-asv",
        "paper-moving-asv",
        "paper-static-field",
        "quick",
        "survey-asv",
    }
    assert all(desc and "\n" not in desc for desc in names.values())


def test_paper_moving_asv_is_the_design_example():
    s = load_scenario("paper-moving-asv")
    assert s.name == "paper-moving-asv"
    assert (s.home.lat, s.home.lon) == (38.6606, -9.2034)
    assert (s.surface.kind, s.surface.sea_state) == ("sea", 2)
    t = s.target
    assert t.route == ((0.0, 0.0), (49.0, 50.0))
    assert math.hypot(*t.route[-1]) == pytest.approx(70.0, abs=0.05)  # the paper's 70 m
    assert (t.speed_mps, t.depart_after_s, t.reports_position) == (0.4, 40.0, "takeoff-only")
    assert (t.length_m, t.width_m, t.helipad_size_m) == (3.0, 2.0, 1.0)
    asv, buoy = s.decoys
    assert (asv.kind, asv.position, asv.hull_color) == ("asv", (90.0, 20.0), t.hull_color)
    assert (asv.length_m, asv.width_m) == (t.length_m, t.width_m)  # same hull
    assert (buoy.kind, buoy.position, buoy.radius_m, buoy.color) == (
        "buoy",
        (20.0, 75.0),
        0.5,
        (255, 120, 0),
    )
    assert (s.uav.remote_site, s.uav.task_s, s.uav.speed_mps) == ((300.0, 200.0), 120.0, 5.0)
    assert s.wind.mean_mps == (2.0, 0.0) and s.comms.range_m == 100.0
    assert s.randomize.target_drift_m == (30.0, 120.0)
    assert (s.randomize.sea_state, s.randomize.decoys) == ((0, 3), (1, 3))


def test_static_field_and_quick():
    field = load_scenario("paper-static-field")
    assert field.surface.kind == "grass" and len(field.target.route) == 2
    assert 5 <= math.hypot(*field.target.route[-1]) <= 30  # moved "nearby"
    quick = load_scenario("quick")
    assert math.hypot(*quick.target.route[-1]) == pytest.approx(15.0)
    assert math.hypot(*quick.uav.remote_site) == pytest.approx(60.0, abs=1.0)
    assert (quick.uav.task_s, quick.duration_s, quick.surface.sea_state) == (10.0, 600.0, 1)
    (decoy,) = quick.decoys
    assert min(math.dist(decoy.position, p) for p in quick.target.route) > 50


def test_every_key_but_name_has_a_default():
    s = scenario_from_dict({"name": "bare"})
    assert s == Scenario(name="bare")
    assert s.target.route == ((0.0, 0.0),) and s.decoys == ()


def test_dict_round_trip():
    s = load_scenario("paper-moving-asv")
    assert scenario_from_dict(to_dict(s)) == s


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"target": {"speed_mps": -1.0}}, "target.speed_mps = -1.0: must be >= 0"),
        ({"uav": {"speed_mps": -2}}, "uav.speed_mps = -2.0: must be > 0"),
        ({"surface": {"sea_state": 6}}, "surface.sea_state = 6: must be in 0..5"),
        ({"surface": {"sea_state": 2.5}}, "surface.sea_state = 2.5: must be an integer"),
        ({"surface": {"kind": "lava"}}, "surface.kind = 'lava': must be one of 'sea', 'grass'"),
        ({"target": {"route": []}}, "target.route = (): must hold at least one waypoint"),
        (
            {"target": {"route": [[5, 0]]}},
            "target.route[0] = (5.0, 0.0): must be [0, 0], "
            "the helipad's position at takeoff (home)",
        ),
        (
            {"target": {"route": [[0, 0], [1, "x"]]}},
            "target.route[1][1] = 'x': must be a number",
        ),
        ({"uav": {"task_s": "long"}}, "uav.task_s = 'long': must be a number"),
        ({"wind": {"mean_mps": [1, 2, 3]}}, "wind.mean_mps = [1, 2, 3]: must have 2 elements"),
        (
            {"target": {"hull_color": [300, 0, 0]}},
            "target.hull_color = (300, 0, 0): must be RGB values in 0..255",
        ),
        (
            {"target": {"helipad_size_m": 1.5}},
            "target.helipad_size_m = 1.5: must fit on the deck: at most 1.2 m on a 3 m x 2 m boat",
        ),
        (
            {"faults": {"blackout": [[0, 1], [5, 3]]}},
            "faults.blackout[1] = (5.0, 3.0): must be [start_s, end_s] with 0 <= start_s < end_s",
        ),
        ({"faults": {"frame_drop_rate": 1.5}}, "faults.frame_drop_rate = 1.5: must be in [0, 1]"),
        ({"uav": {"marker_id": 50}}, "uav.marker_id = 50: must be in 0..49 for DICT_4X4_50"),
        (
            {"uav": {"marker_dictionary": "DICT_FOO"}},
            "uav.marker_dictionary = 'DICT_FOO': "
            "must name a cv2.aruco predefined dictionary such as 'DICT_4X4_50'",
        ),
        (
            {"randomize": {"sea_state": [2, 7]}},
            "randomize.sea_state = (2, 7): must be [low, high] with 0 <= low <= high <= 5",
        ),
        (
            {"decoys": [{"kind": "buoy", "position": [50, 50]}, {"kind": "kayak"}]},
            "decoys[1].kind = 'kayak': must be one of 'asv', 'buoy', 'debris'",
        ),
        (
            {
                "decoys": [
                    {"kind": "buoy", "position": [50, 50]},
                    {"kind": "asv", "position": [1, 1]},
                ]
            },
            "decoys[1].position = (1.0, 1.0): overlaps the target at its start position (0.0, 0.0) "
            "(1.41 m apart, must be >= 3.61 m)",
        ),
        (
            {
                "target": {"route": [[0, 0], [49, 50]]},
                "decoys": [{"kind": "buoy", "position": [50, 50], "radius_m": 0.5}],
            },
            "decoys[0].position = (50.0, 50.0): overlaps the target at its end position "
            "(49.0, 50.0) (1.00 m apart, must be >= 2.30 m)",
        ),
        (
            {"decoys": [{"kind": "buoy", "position": [50, 50]}, {"position": [50.5, 50]}]},
            "decoys[1].position = (50.5, 50.0): overlaps decoys[0] at (50.0, 50.0) "
            "(0.50 m apart, must be >= 1.00 m)",
        ),
        ({"home": {"lat": 89.0}}, "home.lat = 89.0: must be in [-80, 84] (the UTM domain)"),
        ({"duration_s": 0}, "duration_s = 0.0: must be > 0"),
        (
            {"target": {"motion": "sail"}},
            "target.motion = 'sail': must be one of 'route', 'adrift'",
        ),
        ({"target": {"speed_error": 1.2}}, "target.speed_error = 1.2: must be in [0, 0.9]"),
        (
            {"target": {"stops": [3, 1]}},
            "target.stops = (3, 1): must be [low, high] with 0 <= low <= high <= 20",
        ),
        (
            {"target": {"stop_s": [-5, 10]}},
            "target.stop_s = (-5.0, 10.0): must be [low, high] seconds with "
            "0 <= low <= high <= 86400",
        ),
        ({"target": {"loop": 1}}, "target.loop = 1: must be true or false"),
        (
            {"target": {"shares": ["position", "route"]}},
            "target.shares[1] = 'route': must be one of 'position', 'velocity', 'plan'",
        ),
        (
            {"target": {"shares": ["plan", "plan"]}},
            "target.shares = ('plan', 'plan'): must not repeat an item",
        ),
        (
            {"target": {"shares": ["velocity"]}},
            'target.shares = (\'velocity\',): shares "velocity" only with "position" '
            "(it travels in the position reports)",
        ),
        (
            {"target": {"leeway": {"downwind_slope": 0.8}}},
            "target.leeway.downwind_slope = 0.8: must be <= 0.5",
        ),
        (
            {"target": {"leeway": {"crosswind_offset_mps": -2}}},
            "target.leeway.crosswind_offset_mps = -2.0: must be in [-1, 1]",
        ),
        (
            {"target": {"leeway": {"downwind_sigma_mps": -0.1}}},
            "target.leeway.downwind_sigma_mps = -0.1: must be >= 0",
        ),
        (
            {"target": {"leeway": {"jibe_rate_per_s": 2}}},
            "target.leeway.jibe_rate_per_s = 2.0: must be <= 1",
        ),
        (
            {"environment": {"current_mps": [6, 0]}},
            "environment.current_mps = (6.0, 0.0): must be within 5 m/s (its speed)",
        ),
        (
            {"environment": {"current_forecast_mps": [0.1, "x"]}},
            "environment.current_forecast_mps[1] = 'x': must be a number",
        ),
        (
            {"environment": {"current_forecast_error_mps": -0.1}},
            "environment.current_forecast_error_mps = -0.1: must be >= 0",
        ),
        (
            {
                "environment": {
                    "current_forecast_mps": [0.1, 0.0],
                    "current_forecast_error_mps": 0.1,
                }
            },
            "environment.current_forecast_error_mps = 0.1: draws the forecast: give it or "
            "current_forecast_mps, not both",
        ),
        (
            {"randomize": {"current_mps": [0.4, 0.1]}},
            "randomize.current_mps = (0.4, 0.1): must be [low, high] with 0 <= low <= high <= 5",
        ),
        (
            {"randomize": {"route_rotation_deg": [0, 1000]}},
            "randomize.route_rotation_deg = (0.0, 1000.0): must be [low, high] with "
            "-360 <= low <= high <= 720",
        ),
        (
            {"target": {"motion": "adrift"}, "randomize": {"target_drift_m": [10, 50]}},
            "randomize.target_drift_m = (10.0, 50.0): draws a route, but the target is adrift "
            "(target.motion = 'adrift')",
        ),
    ],
)
def test_validation_names_the_key_and_value(data, message):
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"name": "bad", **data})
    assert str(exc.value) == message


def test_unknown_key_and_missing_name():
    with pytest.raises(ScenarioError, match=r"^target\.spead_mps: unknown key \(expected one of: "):
        scenario_from_dict({"name": "x", "target": {"spead_mps": 1}})
    with pytest.raises(ScenarioError, match=r"^decoys\[0\]\.size: unknown key"):
        scenario_from_dict({"name": "x", "decoys": [{"size": 1}]})
    with pytest.raises(ScenarioError, match=r"^name: missing"):
        scenario_from_dict({"target": {}})


def test_load_from_file_prefixes_the_path(tmp_path):
    good = tmp_path / "mine.toml"
    good.write_text('name = "mine"\n[target]\nroute = [[0, 0], [3, 4]]\nspeed_mps = 1.0\n')
    s = load_scenario(good)
    assert s.name == "mine" and s.target.route[-1] == (3.0, 4.0)
    assert load_scenario(str(good)) == s
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[surface]\nsea_state = 9\n')
    with pytest.raises(ScenarioError) as exc:
        load_scenario(bad)
    assert str(exc.value) == f"{bad}: surface.sea_state = 9: must be in 0..5"
    broken = tmp_path / "broken.toml"
    broken.write_text("name = \n")
    with pytest.raises(ScenarioError, match=r"broken\.toml: not valid TOML"):
        load_scenario(broken)
    with pytest.raises(ScenarioError, match=r"nowhere\.toml: no such file"):
        load_scenario(tmp_path / "nowhere.toml")
    with pytest.raises(ScenarioError) as exc:
        load_scenario("atlantis")
    assert str(exc.value) == (
        "scenario = 'atlantis': neither a built-in scenario "
        "(drifting-asv, paper-moving-asv, paper-static-field, quick, survey-asv) nor a file"
    )


def test_draw_variation_is_seeded_and_within_ranges():
    base = load_scenario("paper-moving-asv")
    a, rec_a = draw_variation(base, np.random.default_rng(7))
    b, rec_b = draw_variation(base, np.random.default_rng(7))
    c, _ = draw_variation(base, np.random.default_rng(8))
    assert a == b and rec_a == rec_b and a != c
    assert json.loads(json.dumps(rec_a)) == rec_a
    drifts, n_decoys, states = [], [], []
    for seed in range(200):
        s, rec = draw_variation(base, np.random.default_rng(seed))
        end = s.target.route[-1]
        assert math.hypot(*end) == pytest.approx(rec["target_drift_m"], abs=0.01)
        assert math.degrees(math.atan2(end[1], end[0])) % 360 == pytest.approx(
            rec["target_drift_heading_deg"], abs=0.05
        )
        assert s.target.speed_mps == base.target.speed_mps
        assert math.hypot(*s.wind.mean_mps) <= 6.0 + 1e-9
        assert s.wind.mean_mps == tuple(rec["wind_mean_mps"])
        assert s.surface.sea_state == rec["sea_state"]
        assert [to_dict(d) for d in s.decoys] == rec["decoys"]
        drifts.append(rec["target_drift_m"])
        n_decoys.append(len(s.decoys))
        states.append(s.surface.sea_state)
    assert 30 <= min(drifts) < 35 and 115 < max(drifts) <= 120
    assert set(n_decoys) == {1, 2, 3} and set(states) == {0, 1, 2, 3}


def test_draw_variation_keeps_the_scenario_decoys_first():
    base = load_scenario("paper-moving-asv")
    for seed in range(50):
        s, _ = draw_variation(base, np.random.default_rng(seed))
        end = s.target.route[-1]
        for d, original in zip(s.decoys, base.decoys, strict=False):
            if math.dist(original.position, end) > 10:  # not redrawn for overlap
                assert d == original


def test_draw_variation_without_randomize_is_the_identity():
    base = load_scenario("paper-moving-asv")
    plain = scenario_from_dict({**to_dict(base), "randomize": {}})
    s, rec = draw_variation(plain, np.random.default_rng(0))
    assert s is plain and rec == {}


def test_the_documented_long_survey_is_survey_asv_with_a_ten_minute_task():
    import dataclasses
    from pathlib import Path

    path = Path(__file__).parents[2] / "docs" / "scenarios" / "survey-asv-long.toml"
    long, short = load_scenario(str(path)), load_scenario("survey-asv")
    assert (long.uav.task_s, long.duration_s) == (600.0, 2400.0)
    same = dataclasses.replace(
        long, name=short.name, description=short.description, duration_s=short.duration_s,
        uav=dataclasses.replace(long.uav, task_s=short.uav.task_s),
    )  # fmt: skip
    assert same == short


def test_the_documented_underway_scenario_is_paper_moving_asv_with_a_deck_under_way():
    import dataclasses
    from pathlib import Path

    path = Path(__file__).parents[2] / "docs" / "scenarios" / "paper-moving-asv-underway.toml"
    underway, paper = load_scenario(str(path)), load_scenario("paper-moving-asv")
    assert underway.randomize.target_speed_mps == (0.0, 1.5)
    same = dataclasses.replace(
        underway, name=paper.name, description=paper.description,
        randomize=dataclasses.replace(underway.randomize, target_speed_mps=None),
    )  # fmt: skip
    assert same == paper
    drawn, rec = draw_variation(underway, np.random.default_rng(3))
    assert 0.0 <= rec["target_speed_mps"] <= 1.5
    assert drawn.target.underway_speed_mps == rec["target_speed_mps"]
