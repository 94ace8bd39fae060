"""Campaigns: seeds, lines, executors, resume, interrupts, options and replay.

The synthetic mission is a deterministic function of (scenario, seed, params, search) that
sometimes raises; the stand-in ``fake_draw`` plays ``sim.variation.draw_variation``. Both
live at module level so spawned workers (process pool, Dask) can import them, and
``test_campaign_studies`` (compare, tune, the commands) uses them too.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from saliency_landing import campaign as cp
from saliency_landing.config import Params, params_from_dict
from saliency_landing.errors import ConfigError

TESTS = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def _no_home_writes(tmp_path, monkeypatch):
    # Figures import matplotlib, which keeps its cache under HOME unless told otherwise.
    monkeypatch.setenv("MPLCONFIGDIR", str(tmp_path / "mpl"))
    monkeypatch.setenv("MPLBACKEND", "Agg")


@dataclasses.dataclass(frozen=True)
class FakeScenario:
    name: str = "fake-asv"
    duration_s: float = 1000.0
    drift_m: float = 0.0
    wind_mps: tuple[float, float] = (0.0, 0.0)
    sea_state: int = 0
    decoys: int = 1
    mission_sleep_s: float = 0.0


def fake_draw(scenario, rng):
    drift = float(rng.uniform(30.0, 120.0))
    heading = float(rng.uniform(0.0, 360.0))
    speed, angle = float(rng.uniform(0.0, 6.0)), float(rng.uniform(0.0, 2 * math.pi))
    wind = (speed * math.cos(angle), speed * math.sin(angle))
    sea = int(rng.integers(0, 4))
    decoys = int(rng.integers(1, 4))
    varied = dataclasses.replace(
        scenario, drift_m=drift, wind_mps=wind, sea_state=sea, decoys=decoys
    )
    return varied, {
        "target_drift_m": drift,
        "target_drift_heading_deg": heading,
        "wind_mean_mps": list(wind),
        "sea_state": sea,
        "decoys": decoys,
    }


_PACE = {"utility": 6.0, "expanding-square": 4.0, "lawnmower": 3.0, "hover": 0.0}


def fake_mission(scenario, *, seed, params, search):
    """Deterministic in its inputs; about one mission in eight raises."""
    if scenario.mission_sleep_s:
        time.sleep(scenario.mission_sleep_s)
    rng = np.random.default_rng(seed)
    if rng.random() < 0.125:
        raise RuntimeError(f"synthetic failure (seed {seed})")
    # Tuning has something to find: success is likelier with sigma_v near 3.
    p_success = 0.95 - 0.06 * abs(params.search.sigma_v - 3.0) - 0.05 * scenario.sea_state
    pace = _PACE[search]
    found = pace > 0 or scenario.drift_m < 45.0
    ttf = scenario.drift_m / max(pace, 0.5) + 20.0 * rng.random() if found else None
    u = rng.random()
    if not found:
        outcome, landed_on = "timeout", None
    elif u < p_success:
        outcome, landed_on = "landed", "target"
    elif u < p_success + 0.03 * scenario.decoys:
        outcome, landed_on = "landed", "decoy"
    else:
        outcome, landed_on = "aborted", None
    frames = int(rng.integers(5, 40))
    return {
        "scenario": scenario.name,
        "seed": seed,
        "outcome": outcome,
        "landed_on": landed_on,
        "landing_error_m": float(rng.uniform(0.0, 0.6)) if landed_on else None,
        "sites_visited": int(scenario.drift_m // 10) + (0 if found else 30),
        "inspections": np.int64(scenario.decoys + 1),  # numpy types must come out as JSON
        "time_to_find_s": ttf,
        "mission_time_s": float(np.float32(scenario.duration_s * rng.random())),
        "wall_time_s": float(rng.random()),  # machine-dependent: kept out of missions.jsonl
        "phase_wall_s": {"search": float(rng.random())},  # likewise
        "frames_processed": 10 * frames,
        "detector": {"frames": frames, "hits": int(rng.integers(0, frames + 1))},
    }


class InterruptAfter:
    """An in-process executor that raises KeyboardInterrupt after ``k`` missions (Ctrl-C)."""

    def __init__(self, k):
        self.k = k

    def run(self, tasks):
        for n, task in enumerate(tasks):
            if n == self.k:
                raise KeyboardInterrupt
            line, timing = cp.execute(task)
            yield task, line, timing

    def close(self, abort):
        pass


def sorted_lines(folder: Path) -> list[str]:
    return sorted((folder / "missions.jsonl").read_text().splitlines())


def expected_line(scenario, seed, index, search="utility", params=None):
    """What one missions.jsonl line must hold, computed without the campaign machinery."""
    varied, variation = fake_draw(scenario, cp.variation_rng(seed))
    summary = fake_mission(varied, seed=seed, params=params or Params(), search=search)
    summary = {k: v for k, v in summary.items() if not k.endswith("wall_s") and k != "wall_time_s"}
    summary["inspections"] = int(summary["inspections"])
    return {**summary, "index": index, "seed": seed, "search": search, "variation": variation}


RUN = {"mission": fake_mission, "draw": fake_draw, "figures": False, "progress": False}


# --------------------------------------------------------------------------- seeds, lines


def test_mission_seeds_are_the_spawned_children():
    children = np.random.SeedSequence(5).spawn(3)
    truth = [int(c.generate_state(1, np.uint32)[0]) for c in children]
    assert cp.mission_seeds(5, 3) == truth == [803261128, 3767054407, 3210010690]
    assert cp.mission_seeds(5, 2, start=1) == truth[1:]
    ref = np.random.default_rng(np.random.SeedSequence(truth[0]).spawn(1)[0]).random(3)
    np.testing.assert_array_equal(cp.variation_rng(truth[0]).random(3), ref)


def test_lines_hold_the_summary_seed_and_variation_and_errors(tmp_path):
    scenario = FakeScenario()
    result = cp.run_campaign(scenario, 16, out=tmp_path, seed=3, workers=1, **RUN)
    seeds = cp.mission_seeds(3, 16)
    assert [ln["index"] for ln in result.lines] == list(range(16))
    errors = 0
    for ln, seed in zip(result.lines, seeds, strict=True):
        assert ln["seed"] == seed
        if ln["outcome"] == "error":
            errors += 1
            assert ln["error"] == f"RuntimeError: synthetic failure (seed {seed})"
            assert "in fake_mission" in ln["traceback"]
            assert ln["variation"] == fake_draw(scenario, cp.variation_rng(seed))[1]
        else:
            assert ln == expected_line(scenario, seed, ln["index"])
    assert 0 < errors < 16  # the seed gives both kinds
    on_disk = [json.loads(t) for t in (tmp_path / "missions.jsonl").read_text().splitlines()]
    assert sorted(on_disk, key=lambda ln: ln["index"]) == list(result.lines)
    stored = json.loads((tmp_path / "campaign.json").read_text())
    assert stored == result.aggregate
    assert stored["errors"] == errors
    timings = [json.loads(t) for t in (tmp_path / "timings.jsonl").read_text().splitlines()]
    assert stored["wall_time_s"] == pytest.approx(sum(t["wall_time_s"] for t in timings))
    # the summary's own wall-clock keys are kept, in timings.jsonl
    for row in timings:
        ln = result.lines[row["index"]]
        if ln["outcome"] != "error":
            varied, _ = fake_draw(scenario, cp.variation_rng(ln["seed"]))
            truth = fake_mission(varied, seed=ln["seed"], params=Params(), search="utility")
            assert row["mission"] == {k: truth[k] for k in ("wall_time_s", "phase_wall_s")}
            assert "phase_wall_s" not in ln and "wall_time_s" not in ln


# --------------------------------------------------------------------------- executors


def test_pool_and_in_process_give_identical_lines(tmp_path):
    scenario = FakeScenario()
    one = cp.run_campaign(scenario, 10, out=tmp_path / "one", seed=11, workers=1, **RUN)
    pool = cp.run_campaign(scenario, 10, out=tmp_path / "pool", seed=11, workers=2, **RUN)
    serial = sorted_lines(tmp_path / "one")
    assert serial == sorted_lines(tmp_path / "pool")
    assert len(serial) == 10
    assert pool.lines == one.lines
    assert {**pool.aggregate, "wall_time_s": 0} == {**one.aggregate, "wall_time_s": 0}


def test_dask_local_cluster_gives_identical_lines(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    import tempfile

    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("TMPDIR", str(scratch))
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    scenario = FakeScenario()
    cp.run_campaign(scenario, 6, out=tmp_path / "one", seed=21, workers=1, **RUN)
    cp.run_campaign(
        scenario, 6, out=tmp_path / "dask", seed=21, workers=2, scheduler="local", **RUN
    )
    assert sorted_lines(tmp_path / "one") == sorted_lines(tmp_path / "dask")
    assert list(scratch.iterdir()) == []  # the cluster's scratch space is removed


_FAULTS_SCRIPT = """
import resource, sys
import numpy as np
from saliency_landing.campaign.executors import keep_freed_memory

def faults():
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(200):
        a = np.empty(1 << 20, np.uint8)
        a.fill(1)  # touch every page of a frame-sized buffer
        del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

faults()
untuned = faults()
tuned = keep_freed_memory()
print(untuned, faults(), tuned)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_dask_workers_reuse_freed_frame_buffers():
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_ in its workers' environment, which stops glibc
    # raising its mmap threshold: each 1 MiB buffer is then mapped afresh (256 page faults).
    env = {**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536"}
    out = subprocess.run(
        [sys.executable, "-c", _FAULTS_SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    untuned, tuned, ok = out.stdout.split()
    assert ok == "True"
    assert int(untuned) > 200 * 200  # the problem, as the nanny's environment makes it
    assert int(tuned) < 1000  # the buffer's pages are reused


# --------------------------------------------------------------------------- resume


def test_resume_after_a_partial_run_equals_one_run(tmp_path):
    scenario = FakeScenario()
    whole = cp.run_campaign(scenario, 12, out=tmp_path / "whole", seed=4, workers=1, **RUN)
    cp.run_campaign(scenario, 5, out=tmp_path / "parts", seed=4, workers=1, **RUN)
    calls = []

    def counting_draw(s, rng):
        calls.append(1)
        return fake_draw(s, rng)

    run = {**RUN, "draw": counting_draw}
    resumed = cp.run_campaign(scenario, 12, out=tmp_path / "parts", seed=4, workers=1, **run)
    assert len(calls) == 7  # only the unfinished missions are drawn and flown
    assert sorted_lines(tmp_path / "parts") == sorted_lines(tmp_path / "whole")
    assert {k: v for k, v in resumed.aggregate.items() if k != "wall_time_s"} == {
        k: v for k, v in whole.aggregate.items() if k != "wall_time_s"
    }


def test_interrupt_leaves_whole_lines_and_resume_completes(tmp_path):
    scenario = FakeScenario()
    cp.run_campaign(scenario, 9, out=tmp_path / "whole", seed=8, workers=1, **RUN)
    with pytest.raises(KeyboardInterrupt):
        cp.run_campaign(
            scenario, 9, out=tmp_path / "cut", seed=8, executor=InterruptAfter(4), **RUN
        )
    text = (tmp_path / "cut" / "missions.jsonl").read_text()
    assert text.endswith("\n") and len(text.splitlines()) == 4
    assert not (tmp_path / "cut" / "campaign.json").exists()
    cp.run_campaign(scenario, 9, out=tmp_path / "cut", seed=8, workers=1, **RUN)
    assert sorted_lines(tmp_path / "cut") == sorted_lines(tmp_path / "whole")


def test_torn_last_line_is_dropped_and_rewritten(tmp_path):
    scenario = FakeScenario()
    cp.run_campaign(scenario, 6, out=tmp_path / "whole", seed=9, workers=1, **RUN)
    cp.run_campaign(scenario, 6, out=tmp_path / "torn", seed=9, workers=1, **RUN)
    path = tmp_path / "torn" / "missions.jsonl"
    text = path.read_text()
    last = text.splitlines()[-1]
    path.write_text(text[: len(text) - len(last) - 1] + last[: len(last) // 2])  # killed mid-line
    cp.run_campaign(scenario, 6, out=tmp_path / "torn", seed=9, workers=1, **RUN)
    assert sorted_lines(tmp_path / "torn") == sorted_lines(tmp_path / "whole")


def test_a_corrupt_middle_line_is_named(tmp_path):
    cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=1, workers=1, **RUN)
    path = tmp_path / "missions.jsonl"
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "{oops", lines[2]]) + "\n")
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), 3, out=tmp_path, seed=1, workers=1, **RUN)
    assert str(info.value) == f"{path} line 2: not valid JSON; fix or delete the line to resume"


def _start_and_wait_for_lines(script: str, home: Path, path: Path, lines: int):
    """Start ``script`` in a new interpreter; return it once ``path`` holds ``lines`` lines."""
    env = {**os.environ, "PYTHONPATH": str(TESTS), "HOME": str(home)}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and len(path.read_text().splitlines()) >= lines:
            break
        time.sleep(0.02)
    return proc


def _assert_whole_lines_then_resume(cut: Path, whole: Path, scenario, n: int) -> None:
    """``cut`` holds only whole JSON lines, at least 3 and fewer than ``n``, and resuming it
    gives the lines of the uncut run in ``whole``."""
    text = (cut / "missions.jsonl").read_text()
    assert text.endswith("\n")
    assert 3 <= len(text.splitlines()) < n
    for line in text.splitlines():
        json.loads(line)
    cp.run_campaign(scenario, n, out=cut, seed=5, workers=1, **RUN)
    assert sorted_lines(cut) == sorted_lines(whole)


def test_sigint_to_a_pool_campaign_keeps_whole_lines(tmp_path):
    """A real Ctrl-C (SIGINT) to a campaign running on 2 worker processes."""
    N = 16
    # The sleep only paces the missions; their lines do not depend on it.
    cp.run_campaign(FakeScenario(), N, out=tmp_path / "whole", seed=5, workers=1, **RUN)
    scenario = FakeScenario(mission_sleep_s=0.3)
    cut = tmp_path / "cut"
    script = textwrap.dedent(
        f"""
        import signal
        import sys
        # a shell's background job inherits SIGINT ignored, and Python then keeps it so
        signal.signal(signal.SIGINT, signal.default_int_handler)
        from saliency_landing import campaign as cp
        from test_campaign import FakeScenario, fake_draw, fake_mission
        try:
            cp.run_campaign(FakeScenario(mission_sleep_s=0.3), {N}, out={str(cut)!r}, seed=5,
                            workers=2, mission=fake_mission, draw=fake_draw, progress=False,
                            figures=False)
        except KeyboardInterrupt:
            sys.exit(130)
        """
    )
    proc = _start_and_wait_for_lines(script, tmp_path, cut / "missions.jsonl", 3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err.decode()
    _assert_whole_lines_then_resume(cut, tmp_path / "whole", scenario, N)


def _children(pid: int) -> list[int]:
    """Live (not zombie) processes whose parent is ``pid``, from /proc."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_to_a_pool_campaign_ends_its_workers_and_keeps_whole_lines(tmp_path):
    """SIGTERM (a batch scheduler's stop, `timeout`) to a campaign on 2 worker processes:
    the workers end with it, and the folder resumes to the lines of an uncut run."""
    N = 16
    cp.run_campaign(FakeScenario(), N, out=tmp_path / "whole", seed=5, workers=1, **RUN)
    scenario = FakeScenario(mission_sleep_s=0.3)
    cut = tmp_path / "cut"
    script = textwrap.dedent(
        f"""
        import sys
        from saliency_landing import campaign as cp
        from saliency_landing.cli.common import exit_code, sigterm_as_interrupt
        from test_campaign import FakeScenario, fake_draw, fake_mission
        try:
            with sigterm_as_interrupt():
                cp.run_campaign(FakeScenario(mission_sleep_s=0.3), {N}, out={str(cut)!r},
                                seed=5, workers=2, mission=fake_mission, draw=fake_draw,
                                progress=False, figures=False)
        except KeyboardInterrupt as exc:
            sys.exit(exit_code(exc))
        """
    )
    proc = _start_and_wait_for_lines(script, tmp_path, cut / "missions.jsonl", 3)
    workers = _children(proc.pid)
    assert workers, "the campaign should be running worker processes"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGTERM, err.decode()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(map(_alive, workers)):
        time.sleep(0.05)
    assert not [w for w in workers if _alive(w)], "worker processes outlived the campaign"
    _assert_whole_lines_then_resume(cut, tmp_path / "whole", scenario, N)


def test_a_folder_holding_another_campaign_is_refused(tmp_path):
    cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=1, workers=1, **RUN)
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=2, workers=1, **RUN)
    assert str(info.value) == (
        f"out = {str(tmp_path)!r}: holds a campaign with seed = 1, not 2; "
        "choose another folder or delete it"
    )
    with pytest.raises(ConfigError, match='holds a campaign with search = "utility", not'):
        cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=1, search="hover", workers=1, **RUN)
    other = params_from_dict({"search": {"sigma_v": 4.5}})
    with pytest.raises(ConfigError, match=r"with params\.search\.sigma_v = 6\.0, not 4\.5;"):
        cp.run_campaign(FakeScenario(), 2, out=tmp_path, seed=1, params=other, workers=1, **RUN)


# --------------------------------------------------------------------------- bad options


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"missions": 0}, "missions = 0: must be >= 1"),
        ({"workers": 0}, "workers = 0: must be >= 1"),
        (
            {"search": "spiral"},
            "search = 'spiral': must be one of 'utility', 'lawnmower', 'expanding-square', 'hover'",
        ),
        (
            {"scheduler": "tcp://host"},
            "scheduler = 'tcp://host': must be 'local' or tcp://HOST:PORT",
        ),
        (
            {"scheduler": "http://h:8786"},
            "scheduler = 'http://h:8786': must be 'local' or tcp://HOST:PORT",
        ),
        (
            {"scheduler": "tcp://h:70000"},
            "scheduler = 'tcp://h:70000': must be 'local' or tcp://HOST:PORT",
        ),
        ({"seed": -1}, "seed = -1: must be an integer >= 0"),
    ],
)
def test_bad_options_name_the_value(tmp_path, kwargs, message):
    args = {"missions": 2, "out": tmp_path, "seed": 0, "workers": 1, **RUN, **kwargs}
    missions = args.pop("missions")
    with pytest.raises(ConfigError) as info:
        cp.run_campaign(FakeScenario(), missions, **args)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("address", "host_port"),
    [
        ("local", None),
        ("tcp://10.0.0.7:8786", ("10.0.0.7", 8786)),
        ("tcp://node-1.cluster:1", ("node-1.cluster", 1)),
        ("tcp://[::1]:65535", ("[::1]", 65535)),
    ],
)
def test_scheduler_addresses_that_are_accepted(address, host_port):
    assert cp.scheduler_address(address) == host_port


def test_mission_paths():
    assert cp.resolve_mission("test_campaign:fake_mission") is fake_mission
    with pytest.raises(ConfigError) as info:
        cp.resolve_mission("fake_mission")
    assert str(info.value) == "mission = 'fake_mission': must be MODULE:FUNCTION"
    with pytest.raises(ConfigError) as info:
        cp.resolve_mission("test_campaign:nope")
    assert str(info.value) == "mission = 'test_campaign:nope': test_campaign has no nope"


# --------------------------------------------------------------------------- replay


def test_replay_rebuilds_a_mission_and_spots_a_changed_summary(tmp_path):
    scenario = FakeScenario()
    cp.run_campaign(scenario, 6, out=tmp_path, seed=9, workers=1, **RUN)
    lines = {ln["index"]: ln for ln in map(json.loads, sorted_lines(tmp_path))}
    landed = next(i for i, ln in lines.items() if ln["outcome"] != "error")
    replay = cp.replay_task(tmp_path, landed, scenario=scenario, draw=fake_draw)
    task = replay.task
    assert (task.index, task.seed, task.search) == (
        landed,
        cp.mission_seeds(9, 6)[landed],
        "utility",
    )
    assert task.variation == lines[landed]["variation"] and task.scenario != scenario
    summary = fake_mission(task.scenario, seed=task.seed, params=task.params, search=task.search)
    assert replay.differences(summary) == []  # wall-clock keys are not compared
    changed = {**summary, "sites_visited": summary["sites_visited"] + 1, "outcome": "timeout"}
    assert replay.differences(changed) == ["outcome", "sites_visited"]


def test_replay_names_what_does_not_match(tmp_path):
    scenario = FakeScenario()
    with pytest.raises(ConfigError, match=r"no run\.json"):
        cp.replay_task(tmp_path, 0, scenario=scenario, draw=fake_draw)
    (tmp_path / "run.json").write_text('{"seed": 2}')
    with pytest.raises(ConfigError, match="no 'scenario_digest'"):
        cp.replay_task(tmp_path, 0, scenario=scenario, draw=fake_draw)
    (tmp_path / "run.json").unlink()
    cp.run_campaign(scenario, 3, out=tmp_path, seed=2, workers=1, **RUN)
    with pytest.raises(ConfigError, match=r"mission = 7: is not in .* 3 missions, 0\.\.2"):
        cp.replay_task(tmp_path, 7, scenario=scenario, draw=fake_draw)
    other = dataclasses.replace(scenario, duration_s=999.0)
    with pytest.raises(ConfigError, match=r"not the scenario the campaign .* flew"):
        cp.replay_task(tmp_path, 0, scenario=other, draw=fake_draw)

    def other_draw(s, rng):
        varied, variation = fake_draw(s, rng)
        return varied, {**variation, "sea_state": variation["sea_state"] + 1}

    with pytest.raises(ConfigError, match="variation drawn now differs"):
        cp.replay_task(tmp_path, 0, scenario=scenario, draw=other_draw)
    path = tmp_path / "missions.jsonl"
    line = json.loads(path.read_text().splitlines()[1])
    path.write_text(path.read_text().replace(f'"seed": {line["seed"]}', '"seed": 5', 1))
    with pytest.raises(ConfigError, match=rf"mission {line['index']}: seed 5 in missions.jsonl"):
        cp.replay_task(tmp_path, line["index"], scenario=scenario, draw=fake_draw)


def test_replay_leaves_a_campaign_that_is_still_writing_alone(tmp_path):
    scenario = FakeScenario()
    cp.run_campaign(scenario, 3, out=tmp_path, seed=2, workers=1, **RUN)
    path = tmp_path / "missions.jsonl"
    torn = path.read_bytes() + b'{"index": 3, "outc'  # a line being written right now
    path.write_bytes(torn)
    assert cp.replay_task(tmp_path, 1, scenario=scenario, draw=fake_draw).task.index == 1
    assert path.read_bytes() == torn
