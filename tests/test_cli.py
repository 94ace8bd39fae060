"""The command line, end to end: the `quick` mission through `simulate`, and bad input."""

import json

import pytest

from saliency_landing.cli import main
from saliency_landing.runner import run_mission_summary
from saliency_landing.sim.scenario import builtin_scenarios, load_scenario

VOLATILE = {"wall_time_s", "phase_wall_s"}


def test_scenarios_lists_the_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in builtin_scenarios():
        assert any(line.startswith(name + " ") for line in out.splitlines())


@pytest.mark.slow
def test_simulate_quick_lands_on_the_helipad(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "quick", "--seed", "3", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "landed"
    assert summary["landed_on"] == "target"
    assert summary["landing_error_m"] <= 0.2
    assert summary["seed"] == 3 and summary["scenario"] == "quick"
    assert summary["sites_visited"] >= 1 and summary["time_to_find_s"] is not None
    assert summary["detector"]["frames"] > 0
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    phases = [e["to"] for e in events if e["kind"] == "transition"]
    assert phases[0] == "transit" and phases[-1] == "landed"
    assert "assisted_landing" in phases
    assert all("reason" in e for e in events if e["kind"] == "transition")
    figures = {p.name for p in (out / "figures").iterdir()}
    assert {"trajectory.png", "search_maps.png", "perception.png"} <= figures
    # the same seed again, through the library, gives the same summary
    again = run_mission_summary(load_scenario("quick"), seed=3)
    strip = lambda s: {k: v for k, v in json.loads(json.dumps(s)).items() if k not in VOLATILE}  # noqa: E731
    assert strip(again) == strip(summary)
    assert "landed on target" in capsys.readouterr().out


@pytest.mark.slow
def test_simulate_with_a_baseline_search_writes_its_outputs(tmp_path):
    out = tmp_path / "run"
    args = ["simulate", "--scenario", "quick", "--search", "expanding-square", "--out", str(out)]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["search"] == "expanding-square" and summary["outcome"] == "landed"
    # the pattern has no criteria maps: the trajectory, and no search maps figure
    figures = {p.name for p in (out / "figures").iterdir()}
    assert "trajectory.png" in figures and "search_maps.png" not in figures


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ('name = "x"\n[target]\nspeed_mps = -1.0\n', "target.speed_mps = -1.0"),
        ('name = "x"\n[surface]\nsea_state = 7\n', "surface.sea_state = 7"),
        ('name = "x"\n[uav]\nwingspan = 3\n', "uav.wingspan: unknown key"),
    ],
)
def test_bad_scenario_file_is_one_line_and_exit_2(tmp_path, capsys, content, message):
    path = tmp_path / "bad.toml"
    path.write_text(content)
    assert main(["simulate", "--scenario", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0]


def test_bad_params_file_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text("[search]\nw_v = 0.9\n")
    assert (
        main(
            ["simulate", "--scenario", "quick", "--params", str(path), "--out", str(tmp_path / "o")]
        )
        == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "search.w_v + w_p + w_l + w_a" in err[0]


def test_unknown_scenario_name_is_exit_2(tmp_path, capsys):
    assert main(["simulate", "--scenario", "no-such-scenario", "--out", str(tmp_path / "o")]) == 2
    assert "no-such-scenario" in capsys.readouterr().err


def test_replay_flies_a_campaign_mission_again_identically(tmp_path, capsys):
    from saliency_landing import campaign as cp

    folder = tmp_path / "c"
    cp.run_campaign(
        load_scenario("quick"), 1, out=folder, seed=5, workers=1, figures=False, progress=False
    )
    line = json.loads((folder / "missions.jsonl").read_text())
    out = tmp_path / "r"
    assert main(["replay", str(folder), "0", "--out", str(out), "--no-figures"]) == 0
    printed = capsys.readouterr().out
    assert "identical to line 0" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == line["seed"] and summary["outcome"] == line["outcome"]
    assert summary["time_to_find_s"] == line["time_to_find_s"]
    assert (out / "events.jsonl").stat().st_size > 0
    assert main(["replay", str(folder), "4", "--out", str(out)]) == 2
    assert "mission = 4: is not in" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "nowhere"), "0"]) == 2
    assert "no run.json" in capsys.readouterr().err
