import dataclasses
import math
import tomllib
from pathlib import Path

import pytest

from saliency_landing.config import (
    AppearanceParams,
    HelipadParams,
    MarkerParams,
    MissionParams,
    ObjectParams,
    Params,
    SaliencyParams,
    SearchParams,
    TrackerParams,
    declaration,
    declarations,
    dump_params_toml,
    load_params,
    params_from_dict,
    to_dict,
)
from saliency_landing.errors import ConfigError

#: The paper's values (Sec. VII), as the paper prints them.
SEC_VII = {
    ("search", "grid_n"): 30,
    ("search", "grid_m"): 30,
    ("search", "cell_m"): 30.0,  # 900 m^2 cells
    ("helipad", "size_m"): 1.0,  # 1 m^2 helipad
    ("mission", "e_m"): 1.0,
    ("search", "sigma_v"): 6.0,
    ("appearance", "beta"): 0.5,
    ("mission", "a_h"): 30.0,
    ("mission", "a_m"): 15.0,
    ("mission", "a_l"): 4.0,
    ("helipad", "delta"): 0.25,
    ("helipad", "xi"): 7.0,
    ("helipad", "alpha"): 0.3,
    ("objects", "alpha_s"): 0.7,
    ("search", "w_v"): 0.1,
    ("search", "w_p"): 0.47,
    ("search", "w_l"): 0.4,
    ("search", "w_a"): 0.03,
    ("search", "tau_s"): 0.2,
}


def test_the_declared_paper_values_are_sec_vii():
    declared = {(r.section, r.name): r.paper for r in declarations() if r.paper is not None}
    declared.pop(("saliency", "levels"))  # eight pyramid levels, Sec. V-A
    assert declared == SEC_VII


def test_defaults_are_the_papers():
    p = Params()
    assert (p.search.grid_n, p.search.grid_m) == (30, 30)
    assert (p.search.w_v, p.search.w_p, p.search.w_l, p.search.w_a) == (0.1, 0.47, 0.4, 0.03)
    assert p.search.sigma_v == 6.0
    assert (p.mission.a_h, p.mission.a_m, p.mission.a_l, p.mission.e_m) == (30.0, 15.0, 4.0, 1.0)
    assert (p.helipad.delta, p.helipad.alpha, p.helipad.size_m) == (0.25, 0.3, 1.0)
    assert (p.objects.alpha_s, p.appearance.beta) == (0.7, 0.5)
    # Where the paper's literal value does not carry over, the default is what paper() uses.
    for section, name in (("helipad", "xi"), ("search", "tau_s"), ("search", "cell_m")):
        row = next(r for r in declarations() if (r.section, r.name) == (section, name))
        assert row.paper != row.as_paper == getattr(getattr(p, section), name)
        assert row.paper_note
    assert (p.helipad.xi, p.search.tau_s, p.search.cell_m) == (0.8, 720.0, 0.0)


def test_toml_round_trip(tmp_path):
    p = params_from_dict({"search": {"sigma_v": 4.5}, "saliency": {"levels": 9, "scaling": "itti"}})
    path = tmp_path / "p.toml"
    path.write_text(dump_params_toml(p))
    assert load_params(path) == p
    assert tomllib.loads(dump_params_toml(p))["saliency"]["center_scales"] == [4]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"search": {"w_v": 0.5}}, "search.w_v + w_p + w_l + w_a = 1.4: must sum to 1"),
        ({"search": {"sigma_v": -1}}, "search.sigma_v = -1.0: must be > 0"),
        ({"search": {"tau_s": "x"}}, "search.tau_s = 'x': must be a number"),
        ({"search": {"dt_s": 0.1}}, "search.dt_s: unknown key"),
        ({"helipad": {"max_dissimilarity": 0.8}}, "helipad.max_dissimilarity: unknown key"),
        ({"helipad": {"circle_radius_m": 0.45}}, "helipad.circle_radius_m: unknown key"),
        ({"helipad": {"xi": 0.0}}, "helipad.xi = 0.0: must be > 0"),
        ({"search": {"strategy": "spiral"}}, "search.strategy = 'spiral': must be one of"),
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


#: What Params.paper() sets beyond the defaults: the paper's search and mission without
#: what this project adds (every other field keeps its default).
PAPER_BEHAVIOUR = {
    "saliency": {  # Itti et al.'s model, the paper's backbone (Sec. V-A)
        "center_scales": [2, 3, 4],
        "surround_deltas": [3, 4],
        "intensity": "linear",
        "chroma": "itti",
        "scaling": "itti",
    },
    "search": {
        "calm_w_a": 0.03,  # = w_a: the paper's weights also while views are reliable
        "calm_proximity_sigma": 0.0,  # G_v sigma_v wide throughout
        "sighting_sigma": 0.0,  # no sightings in G_p, no ruling out
        "search_ruled_out_cell": False,  # a rejected object's cell: the argmax of Psi
        "search_sighted_cell": False,
        "report_memory": "decay",  # eq. (4): the takeoff report's G_p decays with tau
        "visit_tau_s": 0.0,  # eq. (5): G_l recovers with the same tau as G_p
        "prior": "paper",  # eq. (4)'s kernel at the last report, never the drift model
    },
    "mission": {
        "confirm_hop_m": 0.0,
        "soft_retries": 0,
        "soft_reject_sighting": False,
        "glint_sweep": False,
        "glint_nadir_deg": 6.0,
        "acquire_window_m": 0.0,
        "glint_search_weights": "paper",
        "sweep_proximity_at_cell": False,
        "search_yaw": "grid",
        "datum_glint_look": False,
        "border_look": False,
    },
}


def test_paper_turns_off_exactly_what_the_project_adds():
    paper, default = to_dict(Params.paper()), to_dict(Params())
    changed = {
        section: {k: v for k, v in values.items() if v != default[section][k]}
        for section, values in paper.items()
    }
    assert {s: c for s, c in changed.items() if c} == PAPER_BEHAVIOUR
    for section, values in PAPER_BEHAVIOUR.items():
        for name, value in values.items():
            assert type(paper[section][name]) is type(value), (section, name)


def test_the_paper_settings_round_trip_through_toml(tmp_path):
    path = tmp_path / "paper.toml"
    path.write_text(dump_params_toml(Params.paper()))
    assert load_params(path) == Params.paper() != Params()


def test_declarations_cover_every_field_once():
    rows = declarations()
    names = [(r.section, r.name) for r in rows]
    assert len(names) == len(set(names))
    expected = [(s, k) for s, values in to_dict(Params()).items() for k in values]
    assert names == expected
    for row in rows:
        assert row.doc, row.name
    by_name = {(r.section, r.name): r for r in rows}
    xi = by_name["helipad", "xi"]
    assert (xi.type, xi.default, xi.unit, xi.range) == ("float", 0.8, "", "> 0")
    assert (xi.paper, xi.as_paper, xi.eq) == (7.0, 0.8, "eq. 13-15")
    typed = {
        (row.section, row.name): (row.type, row.default)
        for row in rows
        if row.name in ("center_scales", "max_sites", "strategy", "datum_glint_look")
    }
    assert typed == {
        ("saliency", "center_scales"): ("tuple", (4,)),
        ("mission", "max_sites"): ("int", 900),
        ("search", "strategy"): ("str", "utility"),
        ("mission", "datum_glint_look"): ("bool", True),
    }
    assert by_name["search", "w_v"].range == "[0, 1]"
    assert by_name["helipad", "delta"].range == "(0, 1)"
    assert by_name["appearance", "beta"].range == "(0, 1]"
    assert by_name["mission", "max_sites"].range == ">= 1"
    assert by_name["search", "strategy"].range == (
        "one of 'utility', 'lawnmower', 'expanding-square', 'hover'"
    )
    assert by_name["mission", "datum_glint_look"].beyond_paper
    assert not by_name["mission", "a_h"].beyond_paper
    assert by_name["mission", "a_h"].unit == "m"
    # Each cited decision record is named after its option and exists.
    root = Path(__file__).parents[1]
    for row in rows:
        if row.see:
            path = root / row.see
            dashed = row.name.replace("_", "-")
            assert path.parent == root / "docs" / "decisions", row.see
            assert path.name[:4].isdigit() and path.name[4:] == f"-{dashed}.md", row.see
            assert path.is_file(), row.see


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: HelipadParams(size_m=0.0), "size_m = 0.0: must be > 0"),
        (lambda: HelipadParams(xi=math.inf), "xi = inf: must be a finite number"),
        (lambda: HelipadParams(delta=1.0), "delta = 1.0: must be in (0, 1)"),
        (lambda: HelipadParams(alpha=1.5), "alpha = 1.5: must be in [0, 1]"),
        (lambda: HelipadParams(min_contrast=-1.0), "min_contrast = -1.0: must be >= 0"),
        (lambda: HelipadParams(max_candidates=0), "max_candidates = 0: must be >= 1"),
        (lambda: HelipadParams(max_candidates=2.0), "max_candidates = 2.0: must be an integer"),
        (lambda: HelipadParams(hough_method="x"), "hough_method = 'x': must be one of"),
        (lambda: AppearanceParams(beta=0.0), "beta = 0.0: must be in (0, 1]"),
        (lambda: AppearanceParams(weight_max=0.01), "weight_max = 0.01: must be > weight_min"),
        (lambda: SaliencyParams(levels=2), "levels = 2: must be >= 3"),
        (lambda: SaliencyParams(center_scales=()), "center_scales = (): must not be empty"),
        (lambda: SaliencyParams(center_scales=(-1, 2)), "center_scales = (-1, 2): must be >= 0"),
        (lambda: SaliencyParams(levels=5), "levels = 5: leaves no centre/surround pair"),
        (lambda: SaliencyParams(common_scale=8), "common_scale = 8: must be a pyramid level"),
        (
            lambda: ObjectParams(refine_fractions=(0.6, 1.5)),
            "refine_fractions = (0.6, 1.5): must be a list of fractions in (0, 1)",
        ),
        (lambda: TrackerParams(suppression_tau=2.0), "suppression_tau = 2.0: must be in [0, 1]"),
        (lambda: MarkerParams(marker_id=-2), "marker_id = -2: must be >= 0, or -1 for any"),
        (
            lambda: MarkerParams(dictionary="4X4"),
            "dictionary = '4X4': must name a cv2.aruco dictionary",
        ),
        (lambda: SearchParams(strategy="spiral"), "strategy = 'spiral': must be one of"),
        (lambda: MissionParams(glint_tilt_deg=95.0), "glint_tilt_deg = 95.0: must be in [0, 90]"),
        (
            lambda: MissionParams(glint_hover_deg=math.nan),
            "glint_hover_deg = nan: must be a finite number <= 90 (negative: off)",
        ),
        (
            lambda: MissionParams(prep_altitude_m=5.0),
            "prep_altitude_m = 5.0: must lie between touchdown_altitude_m and a_l",
        ),
    ],
)
def test_one_validator_one_message_style(build, message):
    with pytest.raises(ConfigError) as info:
        build()
    assert str(info.value).startswith(message)


def test_every_declared_range_is_enforced():
    # Just outside each declared bound fails with the declaration's expectation; on it, passes.
    for row in declarations():
        cls = type(getattr(Params(), row.section))
        decl = declaration(cls, row.name)
        if row.type not in ("int", "float"):
            continue
        for bound, inclusive, step in (
            (decl.ge, True, -1),
            (decl.gt, False, -1),
            (decl.le, True, 1),
            (decl.lt, False, 1),
        ):
            if bound is None:
                continue
            outside = bound + step if row.type == "int" else bound + step * 1e-3
            if not inclusive:
                outside = bound
            if row.type == "float":
                outside = float(outside)
            with pytest.raises(ConfigError) as info:
                dataclasses.replace(cls(), **{row.name: outside})
            assert str(info.value).startswith(f"{row.name} = {outside!r}: "), row.name
