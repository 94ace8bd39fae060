"""The holes a probe of bad inputs found: each one a test (one line, exit 2, nothing claimed,
nothing lost, nothing left running, nothing silently ignored, no flight past its budget)."""

from __future__ import annotations

import errno
import json
import os
import pathlib
import socket
import subprocess
import sys
import textwrap
import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest

from saliency_landing import campaign as cp
from saliency_landing.camera import downward_camera
from saliency_landing.cli import main
from saliency_landing.config import Params, params_from_dict
from saliency_landing.errors import ConfigError, OutputError, ScenarioError
from saliency_landing.interfaces.ports import AbortReason, MissionPlan, VehicleState
from saliency_landing.mission.controller import MissionController, check_budget
from saliency_landing.mission.phases import Phase
from saliency_landing.report import write_mission_outputs
from saliency_landing.sim.scenario import load_scenario, scenario_from_dict
from test_campaign import RUN, TESTS, FakeScenario

QUICK = load_scenario("quick")


def one_error_line(capsys) -> str:
    """The only line the command wrote, on stderr (nothing on stdout)."""
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1, captured
    return lines[0]


# --------------------------------------------------------------------------- tracebacks


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b'name = "caf\xe9"\n', "not UTF-8 text (byte 0xe9 at offset 11)"),
        (bytes(range(256)) * 4, "not"),
        (b'name = "x"\n[wind]\nmean_mps = ' + b"[" * 5000 + b"]" * 5000 + b"\n", "too deeply"),
    ],
    ids=["latin-1", "random-bytes", "5000-nested-arrays"],
)
@pytest.mark.parametrize("option", ["--scenario", "--params"])
def test_unreadable_toml_is_one_line(tmp_path, capsys, content, expected, option):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    files = {"--scenario": "quick", "--params": None, option: str(path)}
    args = ["simulate", "--out", str(tmp_path / "out")]
    args += [x for key, value in files.items() if value for x in (key, value)]
    assert main(args) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"saliency-landing: error: {path}: ") and expected in line
    assert not (tmp_path / "out").exists()


def test_huge_mission_count_is_refused_before_the_folder(tmp_path, capsys):
    out = tmp_path / "c"
    code = main(
        ["campaign", "--scenario", "quick", "--missions", "99999999999999999999", "--out", str(out)]
    )
    assert code == 2
    assert one_error_line(capsys) == (
        "saliency-landing: error: missions = 99999999999999999999: must be <= 1000000"
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ({"foo": 1}, "line 2: index = missing: must be an integer in [0, 1000000)"),
        (42, "line 2 = 42: must be a JSON object; fix or delete it"),
        (None, "line 2 = null: must be a JSON object; fix or delete it"),
        ({"index": "abc", "seed": 1}, 'line 2: index = "abc": must be an integer in [0, 1000000)'),
        ({"index": 1, "seed": "x"}, 'line 2: seed = "x": must be an integer'),
        ({"index": 10**30, "seed": 1}, f"line 2: index = {10**30}: must be an integer in"),
    ],
)
def test_a_missions_line_of_the_wrong_shape_is_named(tmp_path, row, message):
    cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=1, workers=1, **RUN)
    path = tmp_path / "missions.jsonl"
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], json.dumps(row), lines[2]]) + "\n")
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=1, workers=1, **RUN)
    assert str(info.value).startswith(f"{path} {message}")


def test_a_timings_line_without_wall_time_is_named(tmp_path):
    cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=1, workers=1, **RUN)
    path = tmp_path / "timings.jsonl"
    path.write_text(path.read_text() + json.dumps({"index": 5}) + "\n")
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=1, workers=1, **RUN)
    assert str(info.value) == (
        f"{path} line 3: wall_time_s = missing: must be a number; fix or delete the line to resume"
    )


def _fake_campaign_folder(folder: pathlib.Path, **changes) -> None:
    """A campaign folder of the built-in ``quick`` scenario with one line (mission 0)."""
    folder.mkdir()
    (seed,) = cp.mission_seeds(3, 1)
    identity = {
        "scenario": "quick",
        "scenario_digest": "0" * 16,
        "seed": 3,
        "search": "utility",
        "params": {},
        "mission": cp.DEFAULT_MISSION,
        **changes,
    }
    (folder / "run.json").write_text(json.dumps(identity))
    (folder / "missions.jsonl").write_text(json.dumps({"index": 0, "seed": seed}) + "\n")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"seed": "3"}, "seed = '3': must be an integer >= 0"),
        ({"seed": -2}, "seed = -2: must be an integer >= 0"),
        ({"params": [1, 2]}, "params = [1, 2]: must be a table"),
        ({"params": {"search": 5}}, "search = 5: must be a table"),
        ({"search": 7}, "search = 7: must be one of"),
        ({"scenario": 12}, "scenario = 12: must be a string"),
    ],
)
def test_replay_of_a_manifest_of_wrong_types_is_one_line(tmp_path, capsys, changes, message):
    folder = tmp_path / "c"
    _fake_campaign_folder(folder, **changes)
    assert main(["replay", str(folder), "0", "--quiet"]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"saliency-landing: error: {folder / 'run.json'}: {message}")
    assert not (folder / "replay").exists()


def _full_after(monkeypatch, name: str, writes: int) -> None:
    """Make appends to files called ``name`` fail with ENOSPC after ``writes`` of them."""
    real_open = pathlib.Path.open
    count = {"n": 0}

    def fake_open(self, mode="r", *args, **kwargs):
        if self.name == name and mode in ("a", "w"):
            count["n"] += 1
            if count["n"] > writes:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return real_open(self, mode, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "open", fake_open)


def test_disk_full_during_a_campaign_keeps_whole_lines_and_says_so(tmp_path, monkeypatch):
    _full_after(monkeypatch, "missions.jsonl", 2)
    with pytest.raises(OutputError) as info:
        cp.run_campaign(FakeScenario(), 5, out=tmp_path, seed=2, workers=1, **RUN)
    path = tmp_path / "missions.jsonl"
    assert str(info.value) == (
        f"{path}: cannot write (No space left on device); the finished missions are kept: "
        "make room and run the same command again to resume"
    )
    monkeypatch.undo()
    assert [json.loads(x)["index"] for x in path.read_text().splitlines()] == [0, 1]
    result = cp.run_campaign(FakeScenario(), 5, out=tmp_path, seed=2, workers=1, **RUN)
    assert [line["index"] for line in result.lines] == [0, 1, 2, 3, 4]


def _fake_result(events=({"kind": "event", "event": "x"},)):
    return SimpleNamespace(summary={"outcome": "landed"}, events=list(events))


def test_disk_full_while_writing_a_mission_leaves_no_summary(tmp_path, monkeypatch):
    _full_after(monkeypatch, "events.jsonl", 0)
    with pytest.raises(OutputError) as info:
        write_mission_outputs(_fake_result(), tmp_path, figures=False)
    assert str(info.value) == (
        f"out = {str(tmp_path)!r}: cannot write {tmp_path / 'events.jsonl'} "
        "(No space left on device); the mission's outputs there are incomplete"
    )
    assert not (tmp_path / "summary.json").exists()


def test_a_second_mission_in_a_folder_leaves_none_of_the_first_ones_files(tmp_path):
    figures = tmp_path / "figures"
    figures.mkdir()
    for name in ("trajectory.png", "search_maps.png", "perception.png"):
        (figures / name).write_bytes(b"first mission's figure")
    written = write_mission_outputs(_fake_result(events=()), tmp_path, figures=False)
    assert written == [tmp_path / "summary.json", tmp_path / "events.jsonl"]
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == [
        "events.jsonl",
        "summary.json",
    ]
    assert json.loads((tmp_path / "summary.json").read_text()) == {"outcome": "landed"}


# --------------------------------------------------------------------- accepted, then crashing


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"wind": {"mean_mps": [1e308, 0]}}, "wind.mean_mps = (1e+308, 0.0): must be within 30"),
        ({"wind": {"gust_std_mps": 1e308}}, "wind.gust_std_mps = 1e+308: must be <= 15"),
        ({"faults": {"gust_spike_mps": 1e300}}, "faults.gust_spike_mps = 1e+300: must be <= 30"),
        ({"duration_s": 1e308}, "duration_s = 1e+308: must be <= 86400"),
        ({"uav": {"remote_site": [1e9, 0]}}, "uav.remote_site = (1000000000.0, 0.0): must be"),
        ({"target": {"length_m": 1e9}}, "target.length_m = 1000000000.0: must be <= 100"),
        ({"home": {"lat": 84.0}}, "home.lat = 84.0: the mission area (1000 m around its"),
        ({"home": {"lat": -80.0}}, "home.lat = -80.0: the mission area (1000 m around its"),
    ],
)
def test_values_that_crashed_a_mission_are_refused_at_load(data, message):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"name": "x", **data})
    assert str(info.value).startswith(message)


def test_a_grid_beyond_the_utm_domain_is_refused_at_load():
    far_north = scenario_from_dict({"name": "x", "home": {"lat": 83.7}})
    params = params_from_dict({"search": {"grid_n": 100, "grid_m": 100, "cell_m": 1000.0}})
    with pytest.raises(ConfigError) as info:
        cp.check_inputs(far_north, params)
    assert str(info.value).startswith(
        "search.grid_n = 100: the search grid (100 x 100 cells of 1000 m) reaches latitude 84.1"
    )
    cp.check_inputs(far_north, Params())  # the default 750 m grid fits


def test_a_huge_grid_is_refused():
    with pytest.raises(ConfigError) as info:
        params_from_dict({"search": {"grid_n": 100000, "grid_m": 100000}})
    assert str(info.value) == "search.grid_n = 100000: must be in [1, 500]"


# --------------------------------------------------------------------------- unsafe


def _state(x: float, y: float, battery: float = 1.0) -> VehicleState:
    p = np.array([x, y, 30.0])
    return VehicleState(0.0, p, np.zeros(3), 0.0, 0.0, 0.0, 30.0, battery_fraction=battery)


@pytest.mark.parametrize("phase", [Phase.TRANSIT, Phase.TASK])
def test_the_budget_governs_the_transit_and_the_task(phase):
    """A 600 s plan whose task lasts 580 s: the reserve (60 s) and the way home (100 m at 5
    m/s, 20 s) need 80 s, so at t = 521 s (79 s left) the UAV aborts; at 519 s it goes on."""
    plan = MissionPlan(0.0, 0.0, (100.0, 0.0), 580.0, 600.0, 5.0)
    ctrl = MissionController(plan, camera=downward_camera(), rng=np.random.default_rng(0))
    ctx = ctrl.context
    ctx.go(0.0, phase, "test")
    check_budget(ctx, 519.0, _state(100.0, 0.0))
    assert ctrl.phase is phase
    check_budget(ctx, 521.0, _state(100.0, 0.0))
    assert ctrl.phase is Phase.ABORT and ctrl.abort_cause is AbortReason.TIME_BUDGET
    assert ctrl.abort_reason == "time budget: 79 s left, 80 s needed to get home with the reserve"


def test_the_battery_governs_the_transit():
    plan = MissionPlan(0.0, 0.0, (100.0, 0.0), 10.0, 600.0, 5.0)
    ctrl = MissionController(plan, camera=downward_camera(), rng=np.random.default_rng(0))
    ctrl.context.go(0.0, Phase.TRANSIT, "test")
    check_budget(ctrl.context, 50.0, _state(100.0, 0.0, battery=0.1))  # 80 s of 600 s: 13 %
    assert ctrl.abort_cause is AbortReason.BATTERY


# ---------------------------------------------------------------------------- silently ignored


def test_the_mission_cruise_speed_acts_on_the_plan():
    plan = MissionPlan(0.0, 0.0, (100.0, 0.0), 10.0, 600.0, 5.0)
    rng = np.random.default_rng(0)
    params = params_from_dict({"mission": {"cruise_speed_mps": 3.0}})
    fast = MissionController(plan, params, camera=downward_camera(), rng=rng)
    assert fast.plan.cruise_speed_mps == 3.0
    default = MissionController(plan, Params(), camera=downward_camera(), rng=rng)
    assert default.plan.cruise_speed_mps == 5.0


@pytest.mark.parametrize(
    ("marker", "message"),
    [
        ({"dictionary": "DICT_5X5_50"}, "marker.dictionary = 'DICT_5X5_50': the scenario's UAV"),
        ({"size_m": 0.5}, "marker.size_m = 0.5: the scenario's UAV carries a marker with "),
        ({"marker_id": 3}, "marker.marker_id = 3: the scenario's UAV carries a marker with "),
    ],
)
def test_a_marker_the_uav_does_not_carry_is_refused(marker, message):
    with pytest.raises(ConfigError) as info:
        cp.check_inputs(QUICK, params_from_dict({"marker": marker}))
    assert str(info.value).startswith(message)
    cp.check_inputs(QUICK, params_from_dict({"marker": {"marker_id": 0}}))


# ------------------------------------------------------------------------ lost or mixed results


def test_another_seeds_lines_in_a_folder_without_manifest_are_refused(tmp_path):
    cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=1, workers=1, **RUN)
    (tmp_path / "run.json").unlink()
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=2, workers=1, **RUN)
    (first,) = cp.mission_seeds(1, 1)
    (wanted,) = cp.mission_seeds(2, 1)
    assert str(info.value) == (
        f"{tmp_path / 'missions.jsonl'}: mission 0 has seed = {first}, not {wanted} of campaign "
        "seed 2: the file holds another campaign's missions; choose another folder or delete it"
    )
    assert not (tmp_path / "run.json").exists()


def test_a_refused_seed_claims_no_folder(tmp_path, capsys):
    out = tmp_path / "c"
    args = ["campaign", "--scenario", "quick", "--missions", "2", "--out", str(out)]
    assert main([*args, "--seed", "-1"]) == 2
    assert one_error_line(capsys) == "saliency-landing: error: seed = -1: must be an integer >= 0"
    assert not out.exists()


def test_an_unreachable_scheduler_claims_no_folder(tmp_path, capsys):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "c"
    args = ["campaign", "--scenario", "quick", "--missions", "2", "--out", str(out)]
    assert main([*args, "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    assert one_error_line(capsys) == (
        f"saliency-landing: error: scheduler = 'tcp://127.0.0.1:{port}': cannot connect "
        "(Connection refused)"
    )
    assert not out.exists()


def test_a_failed_draw_claims_no_folder(tmp_path):
    def failing_draw(scenario, rng):
        raise ScenarioError("randomize.decoys = (40, 50): no free spot for another decoy")

    with pytest.raises(ScenarioError):
        cp.run_campaign(
            FakeScenario(), 2, out=tmp_path / "c", workers=1, **{**RUN, "draw": failing_draw}
        )
    assert not (tmp_path / "c").exists()


# ------------------------------------------------------------------------- processes and hangs


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in pathlib.Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_a_pool_campaign_leaves_no_process(tmp_path):
    script = textwrap.dedent(
        f"""
        from saliency_landing import campaign as cp
        from test_campaign import FakeScenario, fake_draw, fake_mission
        cp.run_campaign(FakeScenario(mission_sleep_s=30.0), 4, out={str(tmp_path)!r},
                        workers=2, mission=fake_mission, draw=fake_draw, progress=False,
                        figures=False)
        """
    )
    env = {**os.environ, "PYTHONPATH": str(TESTS), "HOME": str(tmp_path)}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, stderr=subprocess.DEVNULL)
    children: list[int] = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(children) < 3:  # 2 workers + resource tracker
        time.sleep(0.1)
        children = _children(proc.pid)
    assert len(children) >= 3
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(map(_alive, children)):
        time.sleep(0.1)
    assert not [pid for pid in children if _alive(pid)]


def _serve(reply: bytes | None):
    """A TCP service on a free port that answers ``reply`` to anything (None: never)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    stop = threading.Event()

    def loop():
        conns = []
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            conns.append(conn)
            if reply is not None:
                conn.sendall(reply)
        for conn in conns:
            conn.close()
        server.close()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return server.getsockname()[1], stop, thread


@pytest.mark.parametrize("reply", [None, b"HTTP/1.1 400 Bad Request\r\n\r\n" * 64])
def test_a_service_that_is_no_dask_scheduler_is_refused(reply):
    pytest.importorskip("distributed")
    port, stop, thread = _serve(reply)
    try:
        with pytest.raises(ConfigError) as info:
            cp.probe_scheduler(f"tcp://127.0.0.1:{port}", timeout_s=0.5)
    finally:
        stop.set()
        thread.join()
    assert str(info.value).startswith(
        f"scheduler = 'tcp://127.0.0.1:{port}': a service listens there, but no Dask scheduler "
        "answers ("
    )
