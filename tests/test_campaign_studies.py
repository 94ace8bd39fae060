"""Comparing search strategies, tuning, and the campaign, compare and tune commands.

The synthetic mission and the stand-in draw are those of ``test_campaign``.
"""

from __future__ import annotations

import json
import sys
import tomllib
import types

import pytest

from saliency_landing import campaign as cp
from saliency_landing.cli import main
from saliency_landing.config import Params, load_params, params_from_dict
from saliency_landing.errors import ConfigError
from saliency_landing.metrics import aggregate, paired_comparison
from saliency_landing.search.patterns import STRATEGIES
from test_campaign import RUN, FakeScenario, fake_draw, fake_mission, sorted_lines


@pytest.fixture(autouse=True)
def _no_home_writes(tmp_path, monkeypatch):
    # Figures import matplotlib, which keeps its cache under HOME unless told otherwise.
    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "mpl"))
    monkeypatch.setenv("MPLBACKEND", "Agg")


# --------------------------------------------------------------------------- compare


def test_compare_flies_the_same_seeds_under_every_strategy(tmp_path):
    scenario = FakeScenario()
    result = cp.compare(scenario, 12, out=tmp_path, seed=2, workers=1, **RUN)
    assert [r["strategy"] for r in result.rows] == list(STRATEGIES)
    heads = {
        s: [(ln["index"], ln["seed"], json.dumps(ln["variation"])) for ln in c.lines]
        for s, c in result.campaigns.items()
    }
    assert all(h == heads["utility"] for h in heads.values())
    for row, strategy in zip(result.rows, STRATEGIES, strict=True):
        lines = result.campaigns[strategy].lines
        truth = aggregate(lines)
        assert row["success_rate"] == truth["success_rate"]
        assert row["time_to_find_s"] == truth["time_to_find_s"]
        assert row["sites_visited"] == truth["sites_visited"]
        assert row["found_rate"] == sum(ln.get("time_to_find_s") is not None for ln in lines) / 12
    by = {r["strategy"]: r for r in result.rows}
    # The synthetic paces: utility finds fastest, hover only finds the short drifts.
    assert by["utility"]["time_to_find_s"]["median"] < by["lawnmower"]["time_to_find_s"]["median"]
    assert by["hover"]["success_rate"] < by["utility"]["success_rate"]
    stored = json.loads((tmp_path / "compare.json").read_text())
    assert stored["strategies"] == [json.loads(json.dumps(r)) for r in result.rows]
    md = (tmp_path / "compare.md").read_text()
    assert md == result.markdown
    utility_row = next(r for r in md.splitlines() if r.startswith("| utility |"))
    assert f"| {100 * by['utility']['success_rate']:.1f} % |" in utility_row
    assert result.figure == tmp_path / "figures" / "compare_time_to_find_cdf.png"
    assert result.figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Every strategy pair, paired on the same missions, in the table, the JSON and a figure.
    n = len(STRATEGIES)
    assert len(result.paired) == n * (n - 1) // 2 == len(stored["paired"])
    first = result.paired[0]
    assert (first["a"], first["b"]) == (STRATEGIES[0], STRATEGIES[1])
    assert first == paired_comparison(
        result.campaigns[first["a"]].lines, result.campaigns[first["b"]].lines
    ) | {"a": first["a"], "b": first["b"]}
    assert first["a_faster"] + first["b_faster"] + first["tied"] == first["pairs"] == 12
    assert f"| {first['a']} | {first['b']} | 12 | {first['a_faster']} / " in md
    # ... and timed from the end of the task: the fake missions fly no phases, so the same
    assert [dict(r) for r in result.paired_search] == [dict(r) for r in result.paired]
    assert stored["paired_since_search"] == json.loads(json.dumps(list(result.paired_search)))
    assert result.paired_figure == tmp_path / "figures" / "compare_paired_time_to_find.png"
    assert result.paired_figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_flies_the_square_from_each_datum(tmp_path, monkeypatch):
    seen = []

    def mission(scenario, *, seed, params, search):
        seen.append((search, params.search.datum))
        return fake_mission(scenario, seed=seed, params=params, search=search)

    labels = ("utility", "expanding-square:last-known", "expanding-square:predicted")
    run = RUN | {"mission": mission}
    result = cp.compare(FakeScenario(), 4, out=tmp_path, workers=1, strategies=labels, **run)
    assert [r["strategy"] for r in result.rows] == list(labels)
    errors = [c.aggregate["errors"] for c in result.campaigns.values()]
    assert errors == [errors[0]] * 3 and errors[0] < 4  # only the seeds' synthetic failures
    assert {(a, b) for a, b in seen} == {
        ("utility", "last-known"),
        ("expanding-square", "last-known"),
        ("expanding-square", "predicted"),
    }
    for folder, datum in (
        ("expanding-square-last-known", "last-known"),
        ("expanding-square-predicted", "predicted"),
    ):
        run_json = json.loads((tmp_path / folder / "run.json").read_text())
        assert run_json["search"] == "expanding-square"
        assert json.dumps(run_json).count(f'"datum": "{datum}"') == 1
    assert main(["summarize", str(tmp_path)]) == 0  # finds each label's folder
    assert [(p["a"], p["b"]) for p in result.paired][:2] == [
        ("utility", "expanding-square:last-known"),
        ("utility", "expanding-square:predicted"),
    ]


@pytest.mark.parametrize(
    ("labels", "message"),
    [
        (("utility:predicted",), "a datum is for expanding-square only"),
        (("expanding-square:nowhere",), "a datum is for expanding-square only"),
        (("expanding-square:predicted", "expanding-square:predicted"), "has duplicates"),
    ],
)
def test_compare_refuses_a_bad_datum_label(tmp_path, labels, message):
    with pytest.raises(ConfigError, match=message):
        cp.compare(FakeScenario(), 2, out=tmp_path, workers=1, strategies=labels, **RUN)
    assert not any(tmp_path.iterdir())


# --------------------------------------------------------------------------- tune


def test_suggested_weights_sum_to_one_and_base_round_trips():
    optuna = pytest.importorskip("optuna")
    values = {
        **cp.params_as_trial(Params()),
        "omega_v": 0.013,
        "omega_p": 0.7,
        "omega_l": 0.31,
        "omega_a": 0.9,
    }
    p = cp.suggest_params(optuna.trial.FixedTrial(values), Params())
    s = p.search
    assert s.w_v + s.w_p + s.w_l + s.w_a == pytest.approx(1.0, abs=1e-12)
    assert s.w_a / s.w_p == pytest.approx(0.9 / 0.7)
    base = params_from_dict({"objects": {"threshold": "fraction", "threshold_fraction": 0.35}})
    back = cp.suggest_params(optuna.trial.FixedTrial(cp.params_as_trial(base)), base)
    assert back.objects == base.objects
    for k in ("w_v", "w_p", "w_l", "w_a"):
        assert getattr(back.search, k) == pytest.approx(getattr(base.search, k), abs=1e-12)


def test_tune_resumes_to_the_same_study_and_holds_out_seeds(tmp_path):
    pytest.importorskip("optuna")
    scenario = FakeScenario()
    run = {**RUN, "missions_per_trial": 4, "holdout_missions": 3, "seed": 6, "workers": 1}
    run.pop("figures")
    whole = cp.tune(scenario, 4, out=tmp_path / "whole", **run)
    cp.tune(scenario, 2, out=tmp_path / "parts", **run)
    resumed = cp.tune(scenario, 4, out=tmp_path / "parts", **run)
    assert resumed.trials == whole.trials == 4
    assert resumed.best_params == whole.best_params
    assert resumed.heldout == {**whole.heldout, "wall_time_s": resumed.heldout["wall_time_s"]}
    # the tuned TOML is what --params reads back
    assert load_params(whole.params_path) == whole.best_params
    assert tomllib.loads(whole.params_path.read_text())["search"]["sigma_v"] == (
        whole.best_params.search.sigma_v
    )
    # held-out missions are campaign indices 4..6: seeds never flown while tuning
    tuning_seeds = set(cp.mission_seeds(6, 4))
    report = json.loads((tmp_path / "whole" / "tune.json").read_text())
    held_dir = tmp_path / "whole" / report["folders"]["heldout"]
    held = [json.loads(t) for t in (held_dir / "missions.jsonl").open()]
    assert sorted(ln["index"] for ln in held) == [4, 5, 6]
    assert {ln["seed"] for ln in held}.isdisjoint(tuning_seeds)
    tuned_dir = tmp_path / "whole" / report["folders"]["tuning"]
    assert {json.loads(t)["seed"] for t in (tuned_dir / "missions.jsonl").open()} == tuning_seeds
    assert report["best_trial"] == whole.best_trial
    assert report["heldout"] == whole.heldout
    assert report["baseline_heldout"] == whole.baseline
    assert report["tuning"]["missions"] == 4 and report["heldout"]["missions"] == 3


def test_tune_refuses_a_folder_of_another_tuning_run(tmp_path):
    pytest.importorskip("optuna")
    run = {**RUN, "holdout_missions": 2, "seed": 1, "workers": 1}
    run.pop("figures")
    cp.tune(FakeScenario(), 1, out=tmp_path, missions_per_trial=2, **run)
    with pytest.raises(ConfigError) as info:
        cp.tune(FakeScenario(), 2, out=tmp_path, missions_per_trial=3, **run)
    assert str(info.value) == (
        f"out = {str(tmp_path)!r}: holds a tuning run with missions_per_trial = 2, not 3; "
        "choose another folder or delete it"
    )


def test_tune_flies_again_a_trial_cut_short(tmp_path):
    optuna = pytest.importorskip("optuna")
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    scenario = FakeScenario()
    run = {**RUN, "missions_per_trial": 3, "holdout_missions": 2, "seed": 1, "workers": 1}
    run.pop("figures")
    cp.tune(scenario, 1, out=tmp_path, **run)
    # a run killed mid-trial leaves that trial RUNNING in the journal
    storage = JournalStorage(JournalFileBackend(str(tmp_path / "optuna.journal")))
    study = optuna.load_study(study_name="tune", storage=storage)
    cut = study.ask()
    cut_params = cp.suggest_params(cut, Params())
    result = cp.tune(scenario, 2, out=tmp_path, **run)
    trials = optuna.load_study(study_name="tune", storage=storage).trials
    assert trials[cut.number].state == TrialState.FAIL
    redo = trials[cut.number + 1]
    assert redo.state == TrialState.COMPLETE and redo.params == cut.params
    assert cp.suggest_params(optuna.trial.FixedTrial(redo.params), Params()) == cut_params
    assert result.trials == 2


def test_tune_score_orders_success_before_time():
    def summary(rate, median):
        return {"success_rate": rate, "time_to_find_s": {"median": median, "p95": None}}

    slow_better = cp.tune_score(summary(0.75, 999.0), missions=4, duration_s=1000.0)
    fast_worse = cp.tune_score(summary(0.5, 1.0), missions=4, duration_s=1000.0)
    assert slow_better > fast_worse
    assert cp.tune_score(summary(0.5, 100.0), missions=4, duration_s=1000.0) == pytest.approx(
        0.5 - 0.1 / 5
    )
    assert cp.tune_score(summary(0.5, None), missions=4, duration_s=1000.0) == pytest.approx(
        0.5 - 1 / 5
    )


# --------------------------------------------------------------------------- command line


@pytest.fixture
def cli(monkeypatch):
    """``saliency-landing ARGV`` in this process, with stand-in scenario and variation modules."""
    fake = types.ModuleType("saliency_landing.sim.scenario")
    fake.load_scenario = lambda name: FakeScenario(name=str(name))
    variation = types.ModuleType("saliency_landing.sim.variation")
    variation.draw_variation = fake_draw
    monkeypatch.setitem(sys.modules, "saliency_landing.sim.scenario", fake)
    monkeypatch.setitem(sys.modules, "saliency_landing.sim.variation", variation)
    return lambda *argv: main(list(argv))


FAKE = ["--scenario", "fake-asv", "--workers", "1", "--mission", "test_campaign:fake_mission"]


def test_cli_campaign_writes_the_folder(cli, tmp_path, capsys):
    out = tmp_path / "c"
    assert cli("campaign", *FAKE, "--missions", "5", "--seed", "3", "--out", str(out)) == 0
    direct = cp.run_campaign(FakeScenario(), 5, out=tmp_path / "d", seed=3, workers=1, **RUN)
    assert [json.loads(t) for t in sorted_lines(out)] == sorted(
        direct.lines, key=lambda ln: json.dumps(ln, sort_keys=True)
    )
    assert {p.name for p in (out / "figures").iterdir()} >= {
        "landing_error_cdf.png",
        "time_to_find_cdf.png",
        "success_by_drift.png",
    }
    printed = capsys.readouterr().out
    rate = direct.aggregate["success_rate"]
    assert f"5 missions, success {100 * rate:.1f} %" in printed


def test_cli_compare_writes_the_library_table(cli, tmp_path, capsys):
    out = tmp_path / "c"
    argv = ["--missions", "6", "--seed", "2", "--strategies", "utility,hover", "--out", str(out)]
    assert cli("compare", *FAKE, *argv) == 0
    direct = cp.compare(
        FakeScenario(), 6, out=tmp_path / "d", seed=2, strategies=("utility", "hover"), **RUN
    )
    printed = capsys.readouterr().out
    assert printed.startswith(direct.markdown)
    assert (out / "compare.md").read_text() == direct.markdown
    stored = json.loads((out / "compare.json").read_text())
    assert [r["strategy"] for r in stored["strategies"]] == ["utility", "hover"]
    assert stored["strategies"] == json.loads(json.dumps(list(direct.rows)))
    for strategy in ("utility", "hover"):
        assert sorted_lines(out / strategy) == sorted_lines(tmp_path / "d" / strategy)


def test_cli_tune_writes_the_best_parameters(cli, tmp_path, capsys):
    pytest.importorskip("optuna")
    out = tmp_path / "t"
    argv = ["--trials", "2", "--missions-per-trial", "3", "--holdout-missions", "2"]
    assert cli("tune", *FAKE, *argv, "--seed", "4", "--out", str(out)) == 0
    run = {**RUN, "missions_per_trial": 3, "holdout_missions": 2, "seed": 4, "workers": 1}
    run.pop("figures")
    direct = cp.tune(FakeScenario(), 2, out=tmp_path / "d", **run)
    assert load_params(out / "tuned.toml") == direct.best_params
    report = json.loads((out / "tune.json").read_text())
    assert report["trials"] == 2 and report["best_trial"] == direct.best_trial
    assert report["heldout"]["success_rate"] == direct.heldout["success_rate"]
    printed = capsys.readouterr().out
    assert f"best (trial {direct.best_trial}) on the tuning seeds: 3 missions" in printed
    assert "best on held-out seeds: 2 missions" in printed
    assert f"wrote {out / 'tuned.toml'} (use it with --params)" in printed


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["campaign", "--missions", "0"], "missions = 0: must be >= 1"),
        (["campaign", "--missions", "2", "--workers", "0"], "workers = 0: must be >= 1"),
        (
            ["campaign", "--missions", "2", "--search", "spiral"],
            "search = 'spiral': must be one of 'utility', 'lawnmower', 'expanding-square', 'hover'",
        ),
        (
            ["campaign", "--missions", "2", "--scheduler", "tcp//h:1"],
            "scheduler = 'tcp//h:1': must be 'local' or tcp://HOST:PORT",
        ),
        (
            ["compare", "--missions", "2", "--strategies", "utility,zigzag"],
            "search = 'zigzag': must be one of 'utility', 'lawnmower', 'expanding-square', 'hover'",
        ),
        (["tune", "--trials", "0"], "trials = 0: must be >= 1"),
        (
            ["tune", "--trials", "2", "--missions-per-trial", "-3"],
            "missions_per_trial = -3: must be >= 1",
        ),
        (
            ["campaign", "--missions", "2", "--mission", "nowhere"],
            "mission = 'nowhere': must be MODULE:FUNCTION",
        ),
    ],
)
def test_cli_bad_options_are_one_line_and_exit_2(cli, capsys, argv, message):
    assert cli(*argv, "--scenario", "fake-asv") == 2
    assert capsys.readouterr().err == f"saliency-landing: error: {message}\n"


def test_cli_a_malformed_number_is_one_line_and_exit_2(cli, capsys):
    assert cli("campaign", "--scenario", "fake-asv", "--missions", "two") == 2
    assert capsys.readouterr().err == (
        "saliency-landing campaign: error: argument --missions: must be an integer, got 'two' "
        "(see saliency-landing campaign --help)\n"
    )
