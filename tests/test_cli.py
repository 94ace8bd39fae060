"""The command line, end to end: every command, bad input, Ctrl-C."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from saliency_landing import campaign as cp
from saliency_landing.cli import main
from saliency_landing.cli.common import Terminated, exit_code, sigterm_as_interrupt
from saliency_landing.config import Params, load_params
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
    assert summary["search"] == "expanding-square"
    assert summary["outcome"] == "landed" and summary["landed_on"] == "target"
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


#: ``quick`` cut to 10 s of mission: a real mission that times out while learning the helipad.
TINY = """name = "tiny"
duration_s = 10

[target]
route = [[0, 0], [12, 9]]
speed_mps = 0.5
depart_after_s = 5

[uav]
remote_site = [50, 33]
task_s = 10

[randomize]
target_drift_m = [5, 25]
"""


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory):
    """A real one-mission campaign of :data:`TINY`: its scenario file and its folder."""
    root = tmp_path_factory.mktemp("tiny")
    scenario_file = root / "tiny.toml"
    scenario_file.write_text(TINY)
    folder = root / "campaign"
    scenario = load_scenario(scenario_file)
    cp.run_campaign(scenario, 1, out=folder, seed=5, workers=1, figures=False, progress=False)
    return scenario_file, folder


def test_replay_flies_a_campaign_mission_again_identically(tiny_campaign, tmp_path, capsys):
    scenario_file, folder = tiny_campaign
    line = json.loads((folder / "missions.jsonl").read_text())
    out = tmp_path / "r"
    argv = ["replay", str(folder), "0", "--scenario", str(scenario_file), "--out", str(out)]
    assert main([*argv, "--no-figures"]) == 0
    printed = capsys.readouterr().out
    assert f"identical to line 0 of {folder / 'missions.jsonl'}" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert {k: v for k, v in summary.items() if k in line} == {
        k: v for k, v in line.items() if k in summary
    }
    assert summary["seed"] == cp.mission_seeds(5, 1)[0]
    assert (out / "events.jsonl").is_file()
    assert main(["replay", str(folder), "4", "--scenario", str(scenario_file)]) == 2
    assert "mission = 4: is not in" in capsys.readouterr().err
    assert main(["replay", str(folder), "0"]) == 2  # the built-in named "tiny" does not exist
    assert "tiny" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "nowhere"), "0"]) == 2
    assert "no run.json" in capsys.readouterr().err


def test_replay_exits_1_and_names_the_key_of_a_changed_line(tiny_campaign, tmp_path, capsys):
    scenario_file, recorded = tiny_campaign
    folder = tmp_path / "c"
    shutil.copytree(recorded, folder)
    path = folder / "missions.jsonl"
    line = json.loads(path.read_text())
    changed = {**line, "frames_processed": line["frames_processed"] + 1}
    path.write_text(json.dumps(changed, sort_keys=True) + "\n")
    out = tmp_path / "r"
    argv = ["replay", str(folder), "0", "--scenario", str(scenario_file), "--out", str(out)]
    assert main([*argv, "--no-figures", "--quiet"]) == 1
    err = capsys.readouterr().err
    # the one changed key, and only it: every other key of the line is flown again identically
    assert "differs from the campaign's line in: frames_processed (" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["frames_processed"] == line["frames_processed"]


def paced_mission(scenario, *, seed, params, search):
    """A stand-in mission of 0.25 s wall time that lands on the target."""
    time.sleep(0.25)
    return {
        "scenario": scenario.name,
        "seed": seed,
        "outcome": "landed",
        "landed_on": "target",
        "landing_error_m": 0.1,
        "time_to_find_s": float(seed % 97),
        "sites_visited": 1,
        "detector": {"frames": 2, "hits": 1},
        "wall_time_s": 0.25,
    }


def _console_script() -> Path:
    script = Path(sys.executable).with_name("saliency-landing")
    if not script.exists():
        pytest.skip("the saliency-landing console script is not installed beside python")
    return script


def test_ctrl_c_to_a_running_campaign_exits_130_and_keeps_its_lines(tmp_path):
    n = 12
    cut = tmp_path / "cut"
    argv = ["campaign", "--scenario", "quick", "--missions", str(n), "--workers", "1"]
    argv += ["--mission", "test_cli:paced_mission", "--out", str(cut)]
    tests = str(Path(__file__).resolve().parent)
    env = {**os.environ, "PYTHONPATH": tests, "HOME": str(tmp_path), "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(
        [str(_console_script()), *argv],
        env=env,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        # a background job inherits SIGINT ignored: give the command the terminal's default
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    lines = cut / "missions.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if lines.exists() and len(lines.read_text().splitlines()) >= 3:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err.decode()
    text = lines.read_text()
    kept = [json.loads(t) for t in text.splitlines()]
    assert text.endswith("\n") and 3 <= len(kept) < n
    assert err.decode().strip().splitlines()[-1] == (
        f"saliency-landing: interrupted; {len(kept)} finished missions are in {lines}. "
        "Run the same command again to resume."
    )
    seeds = cp.mission_seeds(0, n)
    assert [(ln["index"], ln["seed"]) for ln in kept] == list(enumerate(seeds))[: len(kept)]


def test_sigterm_handler_is_removed_after_the_block():
    before = signal.getsignal(signal.SIGTERM)
    with sigterm_as_interrupt():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before
    assert exit_code(Terminated()) == 143
    assert exit_code(KeyboardInterrupt()) == 130


def test_ctrl_c_in_any_command_exits_130(monkeypatch, capsys):
    import saliency_landing.sim.scenario as scenario_module

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario_module, "builtin_scenarios", interrupted)
    assert main(["scenarios"]) == 130
    assert capsys.readouterr().err == "saliency-landing: interrupted\n"


@pytest.mark.parametrize(
    ("command", "phrase"),
    [
        ("simulate", "Fly one mission"),
        ("replay", "Exits with 1 if the new summary differs"),
        ("scenarios", "List the built-in scenarios"),
        ("preview", "Render a scenario without flying it"),
        ("params", "the paper's settings"),
        ("campaign", "resumes"),
        ("compare", "same seeds"),
        ("tune", "held-out"),
        ("summarize", "one row a campaign folder"),
    ],
)
def test_every_command_has_help_that_explains(capsys, command, phrase):
    assert main([command, "--help"]) == 0
    assert phrase in " ".join(capsys.readouterr().out.split())


def test_a_bad_option_value_is_one_line_naming_it_and_exit_2(capsys):
    assert main(["simulate", "--seed", "-4"]) == 2
    assert capsys.readouterr().err == (
        "saliency-landing simulate: error: argument --seed: must be >= 0, got -4 "
        "(see saliency-landing simulate --help)\n"
    )


# --------------------------------------------------------------------------- params


def test_params_paper_file_loads_back_as_the_papers_settings(tmp_path, capsys):
    path = tmp_path / "paper.toml"
    assert main(["params", "--paper", "--out", str(path)]) == 0
    assert capsys.readouterr().out == f"wrote {path}\n"
    assert load_params(path) == Params.paper()


def test_params_prints_the_defaults_as_toml(capsys):
    assert main(["params"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# saliency-landing parameters: the defaults\n")
    assert tomllib.loads(text)["search"]["sigma_v"] == Params().search.sigma_v


def test_params_to_an_unwritable_file_is_exit_2(tmp_path, capsys):
    path = tmp_path / "no" / "such" / "p.toml"
    assert main(["params", "--out", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"saliency-landing: error: --out {str(path)!r}: cannot write (No such file or directory)"
    ]


# --------------------------------------------------------------------------- preview


def test_preview_writes_the_frames_it_prints(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["preview", "--scenario", "quick", "--out", str(out), "--seed", "3"]) == 0
    printed = capsys.readouterr().out.split()
    decoys = len(load_scenario("quick").decoys)
    names = ["down_30m.png", "down_15m.png", "down_4m.png"]
    names += [f"down_decoy{k}_30m.png" for k in range(decoys)]
    names += ["up_3m.png", "up_2m.png", "up_1m.png"]
    assert printed == [str(out / n) for n in names]
    assert sorted(p.name for p in out.iterdir()) == sorted(names)
    for name in names:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--time", "-1"], "argument --time: must be a finite number >= 0, got -1"),
        (["--seed", "x"], "argument --seed: must be an integer, got 'x'"),
    ],
)
def test_preview_bad_values_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    assert main(["preview", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and message in err[0]


# --------------------------------------------------------------------------- summarize


def _campaign(folder, seed, search="utility"):
    from test_campaign import FakeScenario, fake_draw, fake_mission

    return cp.run_campaign(
        FakeScenario(), 8, out=folder, seed=seed, search=search, workers=1,
        mission=fake_mission, draw=fake_draw, figures=False, progress=False,
    )  # fmt: skip


def _cells(folder, s, seed, search):
    """The summarize row of an aggregate, computed here from its definition."""

    def pct(v):
        return "–" if v is None else f"{100 * v:.1f} %"

    def num(v, d=0):
        return "–" if v is None else f"{v:.{d}f}"

    return [
        str(folder), "fake-asv", str(seed), search, "8", pct(s["success_rate"]),
        f"{s['decoy_landings']} / {s['water_landings']}",
        num(s["time_to_find_s"]["median"]), num(s["time_to_find_s"]["p95"]),
        num(s["landing_error_m"]["median"], 2), pct(s["detector_rate"]),
    ]  # fmt: skip


def test_summarize_gives_one_markdown_row_a_folder(tmp_path, capsys):
    one, two = _campaign(tmp_path / "a", 1), _campaign(tmp_path / "b", 2, "hover")
    assert main(["summarize", str(tmp_path / "a"), str(tmp_path / "b"), "--markdown"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert len(rows) == 4
    assert rows[0].startswith("| campaign | scenario | seed | search | missions |")
    assert [r.strip("| ").split(" | ") for r in rows[2:]] == [
        _cells(tmp_path / "a", one.aggregate, 1, "utility"),
        _cells(tmp_path / "b", two.aggregate, 2, "hover"),
    ]


def test_summarize_plain_text_and_a_compare_folder(tmp_path, capsys):
    from test_campaign import FakeScenario, fake_draw, fake_mission

    cp.compare(
        FakeScenario(), 8, out=tmp_path, seed=3, strategies=("lawnmower", "utility"),
        workers=1, mission=fake_mission, draw=fake_draw, figures=False, progress=False,
    )  # fmt: skip
    assert main(["summarize", str(tmp_path)]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].split()[:2] == ["campaign", "scenario"]
    assert [r.split()[:4] for r in rows[1:]] == [
        [str(tmp_path / "lawnmower"), "fake-asv", "3", "lawnmower"],
        [str(tmp_path / "utility"), "fake-asv", "3", "utility"],
    ]


def test_summarize_names_a_folder_that_is_no_campaign(tmp_path, capsys):
    _campaign(tmp_path / "a", 1)
    (tmp_path / "empty").mkdir()
    assert main(["summarize", str(tmp_path / "a"), str(tmp_path / "empty")]) == 2
    assert capsys.readouterr().err == (
        f"saliency-landing: error: folder = {str(tmp_path / 'empty')!r}: no campaign.json there\n"
    )
    assert main(["summarize", str(tmp_path / "nowhere")]) == 2
    assert "folder = " in capsys.readouterr().err
