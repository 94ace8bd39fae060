import dataclasses
import tomllib
from pathlib import Path

import pytest

from saliency_landing.config import (
    MissionParams,
    Params,
    SearchParams,
    dump_params_toml,
    load_params,
    params_from_dict,
)
from saliency_landing.errors import ConfigError


def test_defaults_are_the_papers():
    p = Params()
    assert (p.search.grid_n, p.search.grid_m) == (30, 30)
    assert (p.search.w_v, p.search.w_p, p.search.w_l, p.search.w_a) == (0.1, 0.47, 0.4, 0.03)
    assert p.search.sigma_v == 6.0
    assert (p.mission.a_h, p.mission.a_m, p.mission.a_l) == (30.0, 15.0, 4.0)
    assert (p.helipad.delta, p.helipad.xi, p.helipad.alpha) == (0.25, 7.0, 0.3)
    assert (p.objects.alpha_s, p.appearance.beta) == (0.7, 0.5)


def test_toml_round_trip(tmp_path):
    p = params_from_dict(
        {"search": {"sigma_v": 4.5}, "saliency": {"levels": 9, "scaling": "uniqueness"}}
    )
    path = tmp_path / "p.toml"
    path.write_text(dump_params_toml(p))
    assert load_params(path) == p
    assert tomllib.loads(dump_params_toml(p))["saliency"]["center_scales"] == [2, 3, 4]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"search": {"w_v": 0.5}}, "search.w_v + w_p + w_l + w_a = 1.4: must sum to 1"),
        ({"search": {"sigma_v": -1}}, "search.sigma_v = -1.0: must be > 0"),
        ({"search": {"tau_s": "x"}}, "search.tau_s = 'x': must be a number"),
        (
            {"search": {"dt_s": 1000.0}},
            "search.dt_s = 1000.0: must be < tau_s = 720.0 for stable Euler steps",
        ),
        (
            {"helipad": {"hough_method": "x"}},
            "helipad.hough_method = 'x': must be one of 'gradient', 'gradient-alt'",
        ),
        ({"mission": {"a_l": 20.0}}, "mission.a_h, a_m, a_l = (30.0, 15.0, 20.0): must decrease"),
        ({"saliency": {"levels": 2.5}}, "saliency.levels = 2.5: must be an integer"),
        ({"mission": {"acquire_frames": 0}}, "mission.acquire_frames = 0: must be >= 1"),
        (
            {"mission": {"glint_hover_deg": 91.0}},
            "mission.glint_hover_deg = 91.0: must be a finite number <= 90 (negative: off)",
        ),
        ({"mission": {"confirm_hop_m": -1.0}}, "mission.confirm_hop_m = -1.0: must be >= 0"),
        (
            {"mission": {"glint_nadir_deg": 95.0}},
            "mission.glint_nadir_deg = 95.0: must be in [-90, 90]",
        ),
        ({"mission": {"acquire_window_m": -1.0}}, "mission.acquire_window_m = -1.0: must be >= 0"),
        ({"mission": {"soft_retries": -1}}, "mission.soft_retries = -1: must be >= 0"),
        (
            {"mission": {"glint_sweep_baseline_m": -2.0}},
            "mission.glint_sweep_baseline_m = -2.0: must be >= 0",
        ),
        (
            {"mission": {"soft_reject_sighting": 3}},
            "mission.soft_reject_sighting = 3: must be true or false",
        ),
        (
            {"mission": {"glint_search_weights": "square"}},
            "mission.glint_search_weights = 'square': must be one of 'calm', 'paper'",
        ),
        (
            {"mission": {"sweep_proximity_at_cell": "yes"}},
            "mission.sweep_proximity_at_cell = 'yes': must be true or false",
        ),
        ({"nonsense": {}}, "nonsense: unknown key"),
        ({"objects": {"min_area": 3}}, "objects.min_area: unknown key"),
    ],
)
def test_bad_values_name_the_key(data, message):
    with pytest.raises(ConfigError) as info:
        params_from_dict(data)
    assert str(info.value).startswith(message)


def test_direct_construction_validates():
    with pytest.raises(ConfigError, match=r"^a_h, a_m, a_l"):
        MissionParams(a_m=40.0)
    with pytest.raises(ConfigError, match=r"^grid_n = 0"):
        SearchParams(grid_n=0)


def test_bad_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[search\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_params(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_params(tmp_path / "missing.toml")


def test_the_paper_search_file_turns_off_what_the_project_adds():
    p = load_params(Path(__file__).parents[1] / "docs" / "paper-search.toml")
    d = Params()
    assert p.search.calm_w_a == p.search.w_a and p.search.calm_proximity_sigma == 0
    assert p.search.sighting_sigma == 0 and d.search.sighting_sigma > 0
    assert not p.search.search_ruled_out_cell and d.search.search_ruled_out_cell
    assert not p.search.search_sighted_cell and d.search.search_sighted_cell
    assert p.search.report_memory == "decay" != d.search.report_memory
    assert p.search.visit_tau_s == 0 < d.search.visit_tau_s
    assert (p.mission.confirm_hop_m, p.mission.soft_retries) == (0, 0)
    assert not p.mission.soft_reject_sighting and d.mission.soft_reject_sighting
    assert not p.mission.glint_sweep and d.mission.glint_sweep
    assert (p.mission.glint_nadir_deg, p.mission.acquire_window_m) == (6.0, 0.0)
    assert p.mission.glint_search_weights == "paper" != d.mission.glint_search_weights
    assert not p.mission.sweep_proximity_at_cell and d.mission.sweep_proximity_at_cell
    assert p.mission.search_yaw == "grid" != d.mission.search_yaw
    assert not p.mission.datum_glint_look and d.mission.datum_glint_look
    # everything else is the defaults
    mission = dataclasses.replace(
        p.mission,
        glint_nadir_deg=d.mission.glint_nadir_deg,
        acquire_window_m=d.mission.acquire_window_m,
        confirm_hop_m=d.mission.confirm_hop_m,
        soft_retries=d.mission.soft_retries,
        soft_reject_sighting=d.mission.soft_reject_sighting,
        glint_sweep=d.mission.glint_sweep,
        glint_search_weights=d.mission.glint_search_weights,
        sweep_proximity_at_cell=d.mission.sweep_proximity_at_cell,
        search_yaw=d.mission.search_yaw,
        datum_glint_look=d.mission.datum_glint_look,
    )
    search = dataclasses.replace(
        p.search,
        calm_w_a=d.search.calm_w_a,
        calm_proximity_sigma=d.search.calm_proximity_sigma,
        sighting_sigma=d.search.sighting_sigma,
        search_ruled_out_cell=d.search.search_ruled_out_cell,
        search_sighted_cell=d.search.search_sighted_cell,
        report_memory=d.search.report_memory,
        visit_tau_s=d.search.visit_tau_s,
    )
    assert dataclasses.replace(p, search=search, mission=mission) == d
