"""Monte Carlo campaigns, search baselines compared, parameter tuning (the paper's future work).

A *campaign* runs N missions of one scenario. Mission ``i`` gets an integer seed from
``numpy.random.SeedSequence(S).spawn(N)[i]``; its variation of the scenario is drawn from
the scenario's ``[randomize]`` table with a generator derived from that seed
(:func:`variation_rng`), and the mission itself runs with the seed. The same ``S`` thus gives
the same missions, whichever executor runs them (in-process, a process pool, or Dask).

Output folder (``--out DIR``):

- ``missions.jsonl``: one line a mission, written as it finishes: the mission's summary
  (DESIGN.md keys) without its wall-clock timings (:func:`is_timing_key`), plus ``index``,
  ``seed``, ``search`` and ``variation``. A mission that raised has ``outcome = "error"``, ``error`` and
  ``traceback``. Lines are canonical JSON (sorted keys) and hold nothing that depends on
  the machine or the executor, so two runs with the same seed give the same lines.
- ``timings.jsonl``: each mission's wall time as measured here, and the timings its
  summary held (under ``mission``), kept apart so ``missions.jsonl`` stays exact.
- ``run.json``: what the folder holds (scenario, seed, search, parameters, mission
  function); running again with the same folder resumes, skipping finished missions.
- ``campaign.json``: the aggregate (:func:`aggregate`), ``figures/*.png`` (:mod:`.report`).

``compare`` runs the same seeds under every search strategy; ``tune`` searches the paper's
empirical parameters with Optuna (TPE, seeded, stored in DIR so it resumes) and evaluates
the best on held-out seeds.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import enum
import hashlib
import importlib
import json
import math
import multiprocessing
import os
import re
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .config import Params, check, dump_params_toml, to_dict
from .errors import ConfigError, require
from .metrics import aggregate, is_success
from .search.patterns import STRATEGIES  # the global search strategies a mission can fly (--search)

#: The mission function campaigns run unless told otherwise, as ``module:function``.
DEFAULT_MISSION = "saliency_landing.runner:run_mission_summary"

MissionFn = Callable[..., Mapping[str, Any]]
DrawFn = Callable[[Any, np.random.Generator], tuple[Any, Mapping[str, Any]]]

_SCHEDULER_RE = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(\d{1,5})$")
_MISSION_RE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


# --------------------------------------------------------------------------- seeds


def mission_seeds(seed: int, count: int, *, start: int = 0) -> list[int]:
    """Integer seeds of missions ``start .. start+count-1`` of a campaign with seed ``seed``.

    Mission ``i``'s seed is the first 32-bit word of ``SeedSequence(seed).spawn(start+count)[i]``,
    so a longer campaign with the same seed begins with the same missions.
    """
    check(isinstance(seed, int) and seed >= 0, "seed", seed, "must be an integer >= 0")
    children = np.random.SeedSequence(seed).spawn(start + count)[start:]
    return [int(c.generate_state(1, np.uint32)[0]) for c in children]


def variation_rng(mission_seed: int) -> np.random.Generator:
    """The generator a mission's scenario variation is drawn from.

    It is the first child of ``SeedSequence(mission_seed)``: independent of the stream the
    mission itself draws from ``numpy.random.default_rng(mission_seed)``.
    """
    return np.random.default_rng(np.random.SeedSequence(mission_seed).spawn(1)[0])


# --------------------------------------------------------------------------- one mission


@dataclass(frozen=True)
class MissionTask:
    """Everything one mission needs; picklable, so any executor can run it."""

    index: int  #: position in the campaign
    seed: int  #: the mission's integer seed
    search: str  #: global search strategy
    scenario: Any  #: the scenario with this mission's variation applied
    variation: Mapping[str, Any]  #: the drawn variation, JSON-friendly
    params: Params
    mission: MissionFn | str = DEFAULT_MISSION  #: callable, or ``module:function``


def resolve_mission(mission: MissionFn | str) -> MissionFn:
    """The mission callable; a ``module:function`` string is imported (lazily, on the worker)."""
    if callable(mission):
        return mission
    check(
        isinstance(mission, str) and bool(_MISSION_RE.match(mission)),
        "mission",
        mission,
        "must be MODULE:FUNCTION",
    )
    module_name, _, attr = mission.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError(f"mission = {mission!r}: cannot import {module_name} ({exc})") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"mission = {mission!r}: {module_name} has no {attr}")
        obj = getattr(obj, part)
    check(callable(obj), "mission", mission, "is not callable")
    return obj


def _mission_name(mission: MissionFn | str) -> str:
    if isinstance(mission, str):
        return mission
    return (
        f"{getattr(mission, '__module__', '?')}:{getattr(mission, '__qualname__', repr(mission))}"
    )


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON types: numpy scalars and arrays, tuples, enums, dataclasses and
    paths converted; non-finite floats become ``None``. Raises ``TypeError`` on anything else."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, enum.Enum):
        return jsonable(obj.value)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(to_dict(obj))
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, bool | int | str) or obj is None:
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable: {obj!r}")


def is_timing_key(key: str) -> bool:
    """Summary keys that hold wall-clock times (``wall_time_s``, ``*_wall_s``): they depend on
    the machine, so they go to timings.jsonl, not missions.jsonl."""
    return key == "wall_time_s" or key.endswith("_wall_s") or key.endswith("_wall_time_s")


def execute(task: MissionTask) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run one mission; return its missions.jsonl line and its timings.

    The timings are ``{"wall_time_s": ..., "cpu_time_s": ..., "mission": {<the summary's
    timing keys>}}``, the first two measured here (CPU time of this process, all threads:
    well below the wall time when the machine is oversubscribed). A mission that raises (any ``Exception``) gives a line with
    ``outcome = "error"``, ``error`` (type and message) and ``traceback``;
    ``KeyboardInterrupt`` propagates.
    """
    start, start_cpu = time.perf_counter(), time.process_time()
    head = {
        "index": task.index,
        "seed": task.seed,
        "search": task.search,
        "variation": jsonable(task.variation),
    }
    try:
        fn = resolve_mission(task.mission)
        summary = fn(task.scenario, seed=task.seed, params=task.params, search=task.search)
        if not isinstance(summary, Mapping):
            raise TypeError(f"the mission returned {type(summary).__name__}, not a summary dict")
        body = jsonable({k: v for k, v in summary.items() if not is_timing_key(k)})
        body.setdefault("scenario", getattr(task.scenario, "name", None))
        line = {**body, **head}
        timing = {"mission": jsonable({k: v for k, v in summary.items() if is_timing_key(k)})}
    except Exception as exc:
        line = {
            "scenario": getattr(task.scenario, "name", None),
            **head,
            "outcome": "error",
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": "".join(traceback.format_exception(exc)),
        }
        timing = {}
    return line, {
        "wall_time_s": time.perf_counter() - start,
        "cpu_time_s": time.process_time() - start_cpu,
        **timing,
    }


# --------------------------------------------------------------------------- aggregates


# --------------------------------------------------------------------------- the output folder


def _dumps(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, allow_nan=False)


def _read_jsonl(path: Path, *, repair: bool = True) -> list[dict[str, Any]]:
    """Lines of ``path``; a torn last line (no newline: killed mid-write) is cut off the file,
    or with ``repair=False`` (a campaign may still be writing it) skipped."""
    if not path.exists():
        return []
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if repair and end < len(data):
        with path.open("r+b") as fh:
            fh.truncate(end)
    out = []
    for k, raw in enumerate(data[:end].splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            out.append(json.loads(raw))
        except json.JSONDecodeError:
            raise ConfigError(
                f"{path} line {k}: not valid JSON; fix or delete the line to resume"
            ) from None
    return out


class MissionLog:
    """One campaign folder: its manifest, ``missions.jsonl`` and ``timings.jsonl``.

    ``identity`` (JSON-friendly) says what the folder holds; opening a folder that holds
    another campaign raises :class:`ConfigError` naming the first differing key.
    """

    def __init__(self, directory: str | Path, identity: Mapping[str, Any]):
        self.directory = Path(directory)
        self.identity = identity
        self.path = self.directory / "missions.jsonl"
        self.timings_path = self.directory / "timings.jsonl"
        self.lines: dict[int, dict[str, Any]] = {}
        self.wall_times: dict[int, float] = {}

    def open(self) -> MissionLog:
        """Create or check the folder and load the finished missions (repairing a torn tail)."""
        claim_folder(self.directory, self.identity, "campaign")
        for row in _read_jsonl(self.timings_path):
            self.wall_times[int(row["index"])] = float(row["wall_time_s"])
        for line in _read_jsonl(self.path):
            self.lines.setdefault(int(line["index"]), line)
        return self

    def append(self, line: Mapping[str, Any], timing: Mapping[str, Any]) -> None:
        """Record one finished mission: its timings first, then its line (flushed)."""
        index = int(line["index"])
        with self.timings_path.open("a", encoding="utf-8") as fh:
            fh.write(_dumps({**timing, "index": index}) + "\n")
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(_dumps(line) + "\n")
            fh.flush()
        self.lines.setdefault(index, dict(line))
        self.wall_times[index] = float(timing["wall_time_s"])

    def repair(self) -> None:
        """Cut a torn last line (after an interrupted write)."""
        _read_jsonl(self.timings_path)
        _read_jsonl(self.path)

    def select(self, indices: Iterable[int]) -> list[dict[str, Any]]:
        """The finished lines among ``indices``, in index order."""
        return [self.lines[i] for i in sorted(indices) if i in self.lines]


def _read_manifest(manifest: Path) -> Any:
    try:
        return json.loads(manifest.read_text(encoding="utf-8"))
    except json.JSONDecodeError:
        raise ConfigError(f"{manifest}: not valid JSON") from None


def claim_folder(directory: Path, identity: Mapping[str, Any], what: str) -> None:
    """Create ``directory`` and its ``run.json`` manifest, or check that the manifest there
    is ``identity``; else raise :class:`ConfigError` naming the first differing key."""
    manifest = directory / "run.json"
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"out = {str(directory)!r}: cannot create ({exc.strerror})") from None
    identity = json.loads(_dumps(jsonable(identity)))
    if not manifest.exists():
        manifest.write_text(_dumps(identity) + "\n", encoding="utf-8")
        return
    difference = _first_difference(_read_manifest(manifest), identity)
    if difference is not None:
        key, old, new = difference
        raise ConfigError(
            f"out = {str(directory)!r}: holds a {what} with {key} = {_brief(old)}, "
            f"not {_brief(new)}; choose another folder or delete it"
        )


def _first_difference(old: Any, new: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first key path (sorted order) where two JSON values differ, with both values."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            found = _first_difference(old.get(key), new.get(key), f"{path}.{key}" if path else key)
            if found is not None:
                return found
        return None
    return None if old == new else (path, old, new)


def _brief(value: Any) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 60 else text[:57] + "..."


# --------------------------------------------------------------------------- executors


class MissionExecutor(Protocol):
    """Runs mission tasks; yields ``(task, line, timing)`` (see :func:`execute`) as each one
    finishes."""

    def run(self, tasks: Sequence[MissionTask]) -> Iterator[tuple[MissionTask, dict, dict]]: ...

    def close(self, abort: bool) -> None: ...


@contextlib.contextmanager
def _single_threaded_opencv() -> Iterator[None]:
    """One OpenCV thread per mission: missions run one per core."""
    import cv2

    previous = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(previous)


def _init_pool_worker() -> None:
    # The parent handles Ctrl-C and ends the workers; a worker should not die half-way
    # through writing its result back.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import cv2

    cv2.setNumThreads(1)


def _execute_on_dask_worker(task: MissionTask) -> tuple[dict[str, Any], dict[str, Any]]:
    import cv2

    cv2.setNumThreads(1)
    return execute(task)


class _SerialExecutor:
    def run(self, tasks):
        with _single_threaded_opencv():
            for task in tasks:
                line, timing = execute(task)
                yield task, line, timing

    def close(self, abort: bool) -> None:
        pass


class _PoolExecutor:
    def __init__(self, workers: int):
        self.workers = workers
        self._pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_pool_worker,
        )

    def run(self, tasks):
        # Keep about two tasks a worker in flight: cancelling on Ctrl-C is then instant.
        pending: dict[Any, MissionTask] = {}
        queue = list(reversed(tasks))
        try:
            while queue or pending:
                while queue and len(pending) < 2 * self.workers:
                    task = queue.pop()
                    pending[self._pool.submit(execute, task)] = task
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    task = pending.pop(future)
                    try:
                        line, timing = future.result()
                    except BrokenProcessPool:
                        raise RuntimeError(
                            "a worker process died while running missions (out of memory, or a "
                            "crash in native code); finished missions are saved: run again to "
                            "resume, with --workers 1 to see which mission it is"
                        ) from None
                    yield task, line, timing
        finally:
            for future in pending:
                future.cancel()

    def close(self, abort: bool) -> None:
        if abort:
            # concurrent.futures offers no terminate() before Python 3.14.
            processes = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


class _DaskExecutor:
    def __init__(self, scheduler: str, workers: int):
        distributed = require("distributed", "dask")
        self._distributed = distributed
        self._cluster = None
        self._scratch: str | None = None
        if scheduler == "local":
            import dask

            self._scratch = tempfile.mkdtemp(prefix="saliency-landing-dask-")
            try:
                with dask.config.set({"temporary-directory": self._scratch}):
                    self._cluster = distributed.LocalCluster(
                        n_workers=workers,
                        threads_per_worker=1,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address=None,
                        # No dashboard; its health routes on any free port, not 8787.
                        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                        local_directory=self._scratch,
                    )
                self._client = distributed.Client(self._cluster, set_as_default=False)
            except BaseException:
                if self._cluster is not None:
                    self._cluster.close()
                shutil.rmtree(self._scratch, ignore_errors=True)
                raise
        else:
            try:
                self._client = distributed.Client(scheduler, timeout="10s", set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ConfigError(f"scheduler = {scheduler!r}: cannot connect ({exc})") from None

    def run(self, tasks):
        futures = [self._client.submit(_execute_on_dask_worker, t, pure=False) for t in tasks]
        task_of = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        try:
            for future in self._distributed.as_completed(futures, loop=self._client.loop):
                try:
                    line, timing = future.result()
                except Exception as exc:
                    raise RuntimeError(
                        f"the Dask cluster failed to run mission {task_of[future.key].index} "
                        f"({type(exc).__name__}: {exc}); finished missions are saved: run again "
                        "to resume"
                    ) from exc
                yield task_of[future.key], line, timing
        finally:
            self._client.cancel([f for f in futures if not f.done()])

    def close(self, abort: bool) -> None:
        try:
            self._client.close()
            if self._cluster is not None:
                self._cluster.close()
        finally:
            if self._scratch is not None:
                shutil.rmtree(self._scratch, ignore_errors=True)


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def check_options(
    *,
    missions: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    search: str | None = None,
) -> None:
    """Validate campaign options, raising :class:`ConfigError` naming the bad value."""
    if missions is not None:
        check(isinstance(missions, int) and missions >= 1, "missions", missions, "must be >= 1")
    if workers is not None:
        check(isinstance(workers, int) and workers >= 1, "workers", workers, "must be >= 1")
    if scheduler is not None and scheduler != "local":
        match = _SCHEDULER_RE.match(scheduler) if isinstance(scheduler, str) else None
        check(
            match is not None and 1 <= int(match.group(2)) <= 65535,
            "scheduler",
            scheduler,
            "must be 'local' or tcp://HOST:PORT",
        )
    if search is not None:
        check(
            search in STRATEGIES,
            "search",
            search,
            "must be one of " + ", ".join(repr(s) for s in STRATEGIES),
        )


@contextlib.contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """An executor for mission tasks, closed (workers ended) on leaving the block.

    - ``scheduler=None``: ``workers == 1`` runs missions in this process; more use a pool of
      ``workers`` spawned processes (default: the cores available).
    - ``scheduler="local"``: a Dask ``LocalCluster`` of ``workers`` single-threaded worker
      processes, no dashboard, scratch space in a temporary folder removed afterwards.
    - ``scheduler="tcp://HOST:PORT"``: an existing Dask cluster (``workers`` is ignored); the
      workers need saliency-landing installed.
    """
    check_options(workers=workers, scheduler=scheduler)
    n = workers if workers is not None else default_workers()
    if scheduler is not None:
        executor: Any = _DaskExecutor(scheduler, n)
    elif n == 1:
        executor = _SerialExecutor()
    else:
        executor = _PoolExecutor(n)
    abort = True
    try:
        yield executor
        abort = False
    finally:
        executor.close(abort)


@contextlib.contextmanager
def _executor_for(executor, workers, scheduler):
    if executor is not None:
        yield executor
    else:
        with open_executor(workers, scheduler) as ex:
            yield ex


# --------------------------------------------------------------------------- running


def _default_draw(scenario: Any, rng: np.random.Generator):
    from .sim.scenario import draw_variation

    return draw_variation(scenario, rng)


def _scenario_digest(scenario: Any) -> str:
    return hashlib.sha256(repr(scenario).encode()).hexdigest()[:16]


@dataclass
class _Job:
    """One campaign folder's share of a run."""

    label: str
    log: MissionLog
    indices: range
    tasks: list[MissionTask]

    def success_rate(self) -> float | None:
        done = self.log.select(self.indices)
        return sum(map(is_success, done)) / len(done) if done else None


def _prepare_job(
    label: str,
    scenario: Any,
    out: Path,
    *,
    missions: int,
    seed: int,
    search: str,
    params: Params,
    mission: MissionFn | str,
    draw: DrawFn | None,
    first_index: int,
) -> _Job:
    identity = {
        "scenario": getattr(scenario, "name", None),
        "scenario_digest": _scenario_digest(scenario),
        "seed": seed,
        "search": search,
        "params": to_dict(params),
        "mission": _mission_name(mission),
    }
    resolve_mission(mission)  # fail here, not once a mission on every worker
    log = MissionLog(out, identity).open()
    indices = range(first_index, first_index + missions)
    seeds = mission_seeds(seed, missions, start=first_index)
    drawer = draw or _default_draw
    tasks = []
    for index, mission_seed in zip(indices, seeds, strict=True):
        if index in log.lines:
            continue
        varied, variation = drawer(scenario, variation_rng(mission_seed))
        tasks.append(
            MissionTask(index, mission_seed, search, varied, jsonable(variation), params, mission)
        )
    return _Job(label, log, indices, tasks)


@dataclass(frozen=True)
class Replay:
    """Mission ``task.index`` of a campaign folder, ready to fly again, with its recorded line."""

    task: MissionTask
    line: Mapping[str, Any]  #: what ``missions.jsonl`` holds for it

    def differences(self, summary: Mapping[str, Any]) -> list[str]:
        """The recorded keys a new ``summary`` of this mission disagrees with (none: the same).

        Timing keys are left out; values are compared as JSON, as they were written.
        """
        fresh = json.loads(_dumps(jsonable(summary)))
        skip = {"index", "seed", "search", "variation", "error", "traceback"}
        return sorted(
            key
            for key, old in self.line.items()
            if key not in skip and not is_timing_key(key) and fresh.get(key) != old
        )


def replay_task(
    directory: str | Path,
    index: int,
    *,
    scenario: Any = None,
    draw: DrawFn | None = None,
) -> Replay:
    """Rebuild mission ``index`` of the campaign in ``directory`` from its ``run.json``.

    The scenario is the built-in one the manifest names unless ``scenario`` (a loaded
    scenario, for a campaign run from a file) is given; it must match the manifest's
    digest. The mission's seed and drawn variation are recomputed from the campaign seed
    and checked against the recorded line, so a replay flies exactly what the campaign
    flew. Raises :class:`ConfigError` naming what does not match.
    """
    from .config import params_from_dict

    folder = Path(directory)
    manifest = folder / "run.json"
    if not manifest.is_file():
        raise ConfigError(f"campaign = {str(folder)!r}: no run.json there (not a campaign folder)")
    identity = _read_manifest(manifest)
    for key in ("scenario_digest", "seed", "search", "params"):
        if not isinstance(identity, dict) or key not in identity:
            raise ConfigError(f"{manifest}: no {key!r} (not a campaign's manifest)")
    lines: dict[int, dict[str, Any]] = {}
    for row in _read_jsonl(folder / "missions.jsonl", repair=False):
        lines.setdefault(int(row["index"]), row)
    check(
        isinstance(index, int) and not isinstance(index, bool) and index in lines,
        "mission",
        index,
        f"is not in {folder / 'missions.jsonl'}"
        + (f" (it holds {len(lines)} missions, {min(lines)}..{max(lines)})" if lines else ""),
    )
    line = lines[index]
    if scenario is None:
        from .sim.scenario import load_scenario

        if not identity.get("scenario"):
            raise ConfigError(f"{manifest}: names no scenario; pass the scenario it was run with")
        scenario = load_scenario(identity["scenario"])
    digest = _scenario_digest(scenario)
    if digest != identity.get("scenario_digest"):
        raise ConfigError(
            f"scenario = {getattr(scenario, 'name', None)!r}: not the scenario the campaign in "
            f"{str(folder)!r} flew (digest {digest}, not {identity.get('scenario_digest')}); "
            "pass the scenario file it was run with"
        )
    (mission_seed,) = mission_seeds(int(identity["seed"]), 1, start=index)
    if mission_seed != line.get("seed"):
        raise ConfigError(
            f"mission {index}: seed {line.get('seed')} in missions.jsonl, but campaign seed "
            f"{identity['seed']} gives {mission_seed}"
        )
    varied, variation = (draw or _default_draw)(scenario, variation_rng(mission_seed))
    variation = json.loads(_dumps(jsonable(variation)))
    if variation != line.get("variation"):
        raise ConfigError(
            f"mission {index}: the variation drawn now differs from the recorded one "
            "(the scenario's [randomize] draw changed since the campaign ran)"
        )
    task = MissionTask(
        index,
        mission_seed,
        identity["search"],
        varied,
        variation,
        params_from_dict(identity["params"]),
        identity.get("mission", DEFAULT_MISSION),
    )
    return Replay(task, line)


def _progress_bar(total: int, initial: int, desc: str, enabled: bool | None):
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, desc=desc, unit="mission", disable=not enabled)


def _run_jobs(jobs: Sequence[_Job], executor: Any, *, desc: str, progress: bool | None) -> None:
    """Run every job's tasks on one executor, streaming each line to its folder."""
    # Executors hand back the very task objects they were given.
    job_of = {id(t): job for job in jobs for t in job.tasks}
    tasks = [t for job in jobs for t in job.tasks]
    total = sum(len(job.indices) for job in jobs)
    bar = _progress_bar(total, total - len(tasks), desc, progress)
    bar.set_postfix_str(_postfix(jobs), refresh=False)
    try:
        for task, line, timing in executor.run(tasks):
            job = job_of[id(task)]
            job.log.append(line, timing)
            bar.update(1)
            bar.set_postfix_str(_postfix(jobs), refresh=False)
    except BaseException:
        for job in jobs:
            job.log.repair()
        raise
    finally:
        bar.close()


def _postfix(jobs: Sequence[_Job]) -> str:
    parts = []
    for job in jobs:
        rate = job.success_rate()
        text = "-" if rate is None else f"{100 * rate:.1f}%"
        parts.append(f"{job.label} {text}" if len(jobs) > 1 else f"success {text}")
    return ", ".join(parts)


@dataclass(frozen=True)
class CampaignResult:
    """A finished (or resumed and finished) campaign."""

    out: Path  #: the campaign folder
    lines: tuple[dict[str, Any], ...]  #: missions.jsonl lines of this campaign, by index
    aggregate: dict[str, Any]  #: what campaign.json holds
    figures: tuple[Path, ...]  #: figures written


def _finish(job: _Job, figures: bool) -> CampaignResult:
    lines = job.log.select(job.indices)
    summary = aggregate(lines, wall_times=job.log.wall_times)
    (job.log.directory / "campaign.json").write_text(
        json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    written: list[Path] = []
    if figures:
        from .report import campaign_figures

        written = campaign_figures(lines, job.log.directory / "figures")
    return CampaignResult(job.log.directory, tuple(lines), summary, tuple(written))


def run_campaign(
    scenario: Any,
    missions: int,
    *,
    out: str | Path,
    seed: int = 0,
    search: str = "utility",
    params: Params | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: MissionExecutor | None = None,
    mission: MissionFn | str = DEFAULT_MISSION,
    draw: DrawFn | None = None,
    first_index: int = 0,
    figures: bool = True,
    progress: bool | None = None,
) -> CampaignResult:
    """Run (or resume) missions ``first_index .. first_index+missions-1`` of a campaign.

    Args:
        scenario: a loaded scenario (``sim.scenario.Scenario``).
        missions: how many missions, >= 1.
        out: the campaign folder; missions already in its missions.jsonl are skipped.
        seed: the campaign seed S (see :func:`mission_seeds`).
        search: global search strategy, one of :data:`STRATEGIES`.
        params: parameters for every mission (default: the paper's).
        workers, scheduler: where to run (see :func:`open_executor`), unless ``executor``
            is given (then it is used and left open).
        mission: ``mission(scenario, *, seed, params, search) -> summary dict``, or its
            ``module:function`` path (default: the simulator's ``run_mission_summary``).
        draw: ``draw(scenario, rng) -> (varied scenario, variation dict)`` (default:
            ``sim.scenario.draw_variation``); runs here, not on the workers.
        figures: write ``out/figures/*.png``.
        progress: show a progress bar (default: when stderr is a terminal).

    Returns the lines, the aggregate and the figures. ``KeyboardInterrupt`` propagates after
    the workers are ended; missions.jsonl then holds only whole lines.
    """
    check_options(missions=missions, workers=workers, scheduler=scheduler, search=search)
    check(
        isinstance(first_index, int) and first_index >= 0,
        "first_index",
        first_index,
        "must be >= 0",
    )
    params = params if params is not None else Params()
    job = _prepare_job(
        search,
        scenario,
        Path(out),
        missions=missions,
        seed=seed,
        search=search,
        params=params,
        mission=mission,
        draw=draw,
        first_index=first_index,
    )
    if job.tasks:
        with _executor_for(executor, workers, scheduler) as ex:
            _run_jobs(
                [job], ex, desc=f"campaign {getattr(scenario, 'name', '')}", progress=progress
            )
    return _finish(job, figures)


# --------------------------------------------------------------------------- compare


@dataclass(frozen=True)
class CompareResult:
    """The same seeds flown under several search strategies."""

    out: Path
    rows: tuple[dict[str, Any], ...]  #: one a strategy, as in compare.json
    campaigns: dict[str, CampaignResult]  #: each strategy's campaign (in out/STRATEGY/)
    markdown: str  #: the table, as in compare.md
    figure: Path  #: the time-to-find CDF of every strategy


def compare_row(strategy: str, lines: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One row of the compare table from a strategy's missions.jsonl lines."""
    summary = aggregate(lines)
    found = sum(ln.get("time_to_find_s") is not None for ln in lines)
    return {
        "strategy": strategy,
        "missions": summary["missions"],
        "success_rate": summary["success_rate"],
        "decoy_landings": summary["decoy_landings"],
        "found_rate": found / len(lines) if lines else None,
        "time_to_find_s": summary["time_to_find_s"],
        "sites_visited": summary["sites_visited"],
    }


def compare_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The compare table in Markdown."""

    def pct(v):
        return "–" if v is None else f"{100 * v:.1f} %"

    def num(v, digits=0):
        return "–" if v is None else f"{v:.{digits}f}"

    out = [
        "| strategy | missions | success | decoy landings | found | time to find median (s) "
        "| time to find p95 (s) | sites visited median | sites visited p95 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r['strategy']} | {r['missions']} | {pct(r['success_rate'])} | "
            f"{r['decoy_landings']} | {pct(r['found_rate'])} | "
            f"{num(r['time_to_find_s']['median'])} | {num(r['time_to_find_s']['p95'])} | "
            f"{num(r['sites_visited']['median'], 1)} | {num(r['sites_visited']['p95'], 1)} |"
        )
    return "\n".join(out) + "\n"


def compare(
    scenario: Any,
    missions: int,
    *,
    out: str | Path,
    seed: int = 0,
    strategies: Sequence[str] = STRATEGIES,
    params: Params | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: MissionExecutor | None = None,
    mission: MissionFn | str = DEFAULT_MISSION,
    draw: DrawFn | None = None,
    figures: bool = True,
    progress: bool | None = None,
) -> CompareResult:
    """Fly the same missions (same seeds, same variations) under every strategy.

    Each strategy's campaign lives in ``out/STRATEGY/`` (resumable like any campaign);
    ``out/compare.json``, ``out/compare.md`` and ``out/figures/compare_time_to_find_cdf.png``
    hold the table and the figure; ``figures`` also writes each strategy's campaign figures.
    Other arguments as in :func:`run_campaign`.
    """
    check_options(missions=missions, workers=workers, scheduler=scheduler)
    check(len(strategies) > 0, "strategies", tuple(strategies), "must not be empty")
    for s in strategies:
        check_options(search=s)
    check(
        len(set(strategies)) == len(strategies), "strategies", tuple(strategies), "has duplicates"
    )
    out = Path(out)
    params = params if params is not None else Params()
    jobs = [
        _prepare_job(
            s,
            scenario,
            out / s,
            missions=missions,
            seed=seed,
            search=s,
            params=params,
            mission=mission,
            draw=draw,
            first_index=0,
        )
        for s in strategies
    ]
    if any(job.tasks for job in jobs):
        with _executor_for(executor, workers, scheduler) as ex:
            _run_jobs(jobs, ex, desc=f"compare {getattr(scenario, 'name', '')}", progress=progress)
    campaigns = {job.label: _finish(job, figures) for job in jobs}
    rows = tuple(compare_row(s, campaigns[s].lines) for s in strategies)
    table = compare_markdown(rows)
    (out / "compare.md").write_text(table, encoding="utf-8")
    (out / "compare.json").write_text(
        json.dumps(
            {
                "scenario": getattr(scenario, "name", None),
                "seed": seed,
                "missions": missions,
                "strategies": list(rows),
            },
            indent=2,
            allow_nan=False,
        )
        + "\n",
        encoding="utf-8",
    )
    from .report import compare_cdf_figure

    figure = compare_cdf_figure(
        {s: campaigns[s].lines for s in strategies},
        out / "figures" / "compare_time_to_find_cdf.png",
    )
    return CompareResult(out, rows, campaigns, table, figure)


# --------------------------------------------------------------------------- tune

#: The ω weights of eq. (1), as SearchParams names them.
_OMEGA_KEYS = ("w_v", "w_p", "w_l", "w_a")


def suggest_params(trial: Any, base: Params) -> Params:
    """Parameters for one Optuna trial: the paper's empirical parameters sampled, others ``base``.

    The ω weights of eq. (1) are four positive raw values ``omega_*`` in [0.01, 1] divided by
    their sum, so they always sum to 1. Also sampled: σ_v (cells), τ_s (s, log scale),
    β (eq. 7), α (eq. 15), α_s (eq. 9), δ and ξ (eq. 12-13), and the saliency threshold
    (Otsu, or a fraction of max S).
    """
    raw = [trial.suggest_float(f"omega_{k[2:]}", 0.01, 1.0) for k in _OMEGA_KEYS]
    total = sum(raw)
    weights = dict(zip(_OMEGA_KEYS, (r / total for r in raw), strict=True))
    search = dataclasses.replace(
        base.search,
        **weights,
        sigma_v=trial.suggest_float("sigma_v", 1.0, 15.0),
        tau_s=trial.suggest_float("tau_s", 30.0, 3600.0, log=True),
    )
    threshold = trial.suggest_categorical("threshold", ["otsu", "fraction"])
    objects = dataclasses.replace(
        base.objects,
        alpha_s=trial.suggest_float("alpha_s", 0.0, 1.0),
        threshold=threshold,
        threshold_fraction=(
            trial.suggest_float("threshold_fraction", 0.2, 0.9)
            if threshold == "fraction"
            else base.objects.threshold_fraction
        ),
    )
    helipad = dataclasses.replace(
        base.helipad,
        alpha=trial.suggest_float("alpha", 0.0, 1.0),
        delta=trial.suggest_float("delta", 0.05, 0.5),
        xi=trial.suggest_float("xi", 1.0, 15.0),
    )
    appearance = dataclasses.replace(base.appearance, beta=trial.suggest_float("beta", 0.05, 1.0))
    return dataclasses.replace(
        base, search=search, objects=objects, helipad=helipad, appearance=appearance
    )


def params_as_trial(params: Params) -> dict[str, Any]:
    """The Optuna trial values that :func:`suggest_params` turns back into ``params``."""
    s, o, h = params.search, params.objects, params.helipad
    top = max(s.w_v, s.w_p, s.w_l, s.w_a)
    values: dict[str, Any] = {
        f"omega_{k[2:]}": min(1.0, max(0.01, getattr(s, k) / top)) for k in _OMEGA_KEYS
    }
    values.update(
        sigma_v=s.sigma_v,
        tau_s=s.tau_s,
        threshold=o.threshold,
        alpha_s=o.alpha_s,
        alpha=h.alpha,
        delta=h.delta,
        xi=h.xi,
        beta=params.appearance.beta,
    )
    if o.threshold == "fraction":
        values["threshold_fraction"] = o.threshold_fraction
    return values


def tune_score(summary: Mapping[str, Any], *, missions: int, duration_s: float) -> float:
    """Objective of a trial: success rate first, then median time-to-find.

    ``success_rate - f / (missions + 1)`` with ``f`` the median time-to-find as a fraction of
    the scenario's time budget (1 when never found): one more success always outweighs any
    difference in time.
    """
    rate = summary["success_rate"] or 0.0
    median = summary["time_to_find_s"]["median"]
    fraction = 1.0 if median is None else min(1.0, max(0.0, median / duration_s))
    return rate - fraction / (missions + 1)


@dataclass(frozen=True)
class TuneResult:
    """The outcome of a tuning run."""

    out: Path
    best_params: Params
    params_path: Path  #: TOML of the best parameters, for ``--params``
    best_trial: int  #: its Optuna trial number
    trials: int  #: completed trials in the study
    tuning: dict[str, Any]  #: aggregate of the best parameters on the tuning seeds
    heldout: dict[str, Any]  #: aggregate of the best parameters on the held-out seeds
    baseline: dict[str, Any]  #: aggregate of the base parameters on the held-out seeds


def _params_digest(params: Params) -> str:
    return hashlib.sha256(dump_params_toml(params).encode()).hexdigest()[:12]


def tune(
    scenario: Any,
    trials: int,
    *,
    out: str | Path,
    missions_per_trial: int = 20,
    holdout_missions: int | None = None,
    seed: int = 0,
    search: str = "utility",
    params: Params | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    executor: MissionExecutor | None = None,
    mission: MissionFn | str = DEFAULT_MISSION,
    draw: DrawFn | None = None,
    progress: bool | None = None,
) -> TuneResult:
    """Tune the paper's empirical parameters with Optuna's TPE until ``trials`` trials are done.

    Every trial flies missions ``0 .. missions_per_trial-1`` of campaign seed ``seed`` (in
    ``out/trials/DIGEST/``); its score is :func:`tune_score`. Trial 0 is ``params`` (default:
    the paper's). The study is stored in ``out/optuna.journal``; running again resumes it (a
    trial cut short is flown again); the folder is tied to its scenario, seed, search, base
    parameters and ``missions_per_trial``. The TPE seed of the trial after k completed ones
    derives from ``seed`` and k, so a resumed run samples what an uninterrupted one would.
    The best parameters are then flown, with the base ones, on held-out missions
    ``missions_per_trial .. missions_per_trial+holdout_missions-1`` (``out/heldout/DIGEST/``)
    and written to ``out/tuned.toml``; ``out/tune.json`` summarises all of it.
    """
    check(isinstance(trials, int) and trials >= 1, "trials", trials, "must be >= 1")
    check(
        isinstance(missions_per_trial, int) and missions_per_trial >= 1,
        "missions_per_trial",
        missions_per_trial,
        "must be >= 1",
    )
    holdout = missions_per_trial if holdout_missions is None else holdout_missions
    check(isinstance(holdout, int) and holdout >= 1, "holdout_missions", holdout, "must be >= 1")
    check_options(workers=workers, scheduler=scheduler, search=search)
    optuna = require("optuna", "tune")
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    out = Path(out)
    base = params if params is not None else Params()
    resolve_mission(mission)
    claim_folder(
        out,
        {
            "scenario": getattr(scenario, "name", None),
            "scenario_digest": _scenario_digest(scenario),
            "seed": seed,
            "search": search,
            "params": to_dict(base),
            "missions_per_trial": missions_per_trial,
            "mission": _mission_name(mission),
        },
        "tuning run",
    )
    duration_s = float(getattr(scenario, "duration_s", 1800.0))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(out / "optuna.journal")))
    study = optuna.create_study(
        study_name="tune", storage=storage, direction="maximize", load_if_exists=True
    )
    # A trial left running by a killed run is failed and flown again with the same values.
    for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(stale.number, state=TrialState.FAIL)
        study.enqueue_trial(stale.params)
    if not study.trials:
        study.enqueue_trial(params_as_trial(base))

    common = {
        "seed": seed,
        "search": search,
        "mission": mission,
        "draw": draw,
        "figures": False,
        "progress": False,
    }
    show = progress if progress is not None else sys.stderr.isatty()
    with _executor_for(executor, workers, scheduler) as ex:
        while True:
            done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
            if len(done) >= trials:
                break
            study.sampler = optuna.samplers.TPESampler(
                seed=int(np.random.SeedSequence([seed, len(done)]).generate_state(1)[0])
            )
            trial = study.ask()
            trial_params = suggest_params(trial, base)
            folder = out / "trials" / _params_digest(trial_params)
            result = run_campaign(
                scenario, missions_per_trial, out=folder, params=trial_params, executor=ex, **common
            )
            score = tune_score(result.aggregate, missions=missions_per_trial, duration_s=duration_s)
            trial.set_user_attr("folder", str(folder.relative_to(out)))
            trial.set_user_attr("success_rate", result.aggregate["success_rate"])
            trial.set_user_attr(
                "time_to_find_median_s", result.aggregate["time_to_find_s"]["median"]
            )
            study.tell(trial, score)
            if show:
                print(
                    f"trial {trial.number}: success {100 * result.aggregate['success_rate']:.1f} %, "
                    f"score {score:.4f} (best {study.best_value:.4f})",
                    file=sys.stderr,
                )
        best = study.best_trial
        best_params = suggest_params(optuna.trial.FixedTrial(best.params), base)
        tuning = run_campaign(
            scenario,
            missions_per_trial,
            out=out / "trials" / _params_digest(best_params),
            params=best_params,
            executor=ex,
            **common,
        ).aggregate
        heldout = {
            name: run_campaign(
                scenario,
                holdout,
                out=out / "heldout" / _params_digest(p),
                params=p,
                executor=ex,
                first_index=missions_per_trial,
                **common,
            ).aggregate
            for name, p in (("tuned", best_params), ("baseline", base))
        }
    params_path = out / "tuned.toml"
    header = (
        f"# saliency-landing tune: scenario {getattr(scenario, 'name', None)!r}, seed {seed}, "
        f"search {search!r}, best of {len(done)} trials (trial {best.number})\n"
        f"# success: tuning {tuning['success_rate']:.3f} on {missions_per_trial} missions, "
        f"held-out {heldout['tuned']['success_rate']:.3f} on {holdout} "
        f"(base parameters: {heldout['baseline']['success_rate']:.3f})\n"
    )
    params_path.write_text(header + dump_params_toml(best_params), encoding="utf-8")
    report = {
        "scenario": getattr(scenario, "name", None),
        "seed": seed,
        "search": search,
        "trials": len(done),
        "missions_per_trial": missions_per_trial,
        "holdout_missions": holdout,
        "best_trial": best.number,
        "best_score": best.value,
        "best_values": best.params,
        "params_file": params_path.name,
        "folders": {
            "tuning": f"trials/{_params_digest(best_params)}",
            "heldout": f"heldout/{_params_digest(best_params)}",
            "baseline_heldout": f"heldout/{_params_digest(base)}",
        },
        "tuning": tuning,
        "heldout": heldout["tuned"],
        "baseline_heldout": heldout["baseline"],
    }
    (out / "tune.json").write_text(
        json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    return TuneResult(
        out,
        best_params,
        params_path,
        best.number,
        len(done),
        tuning,
        heldout["tuned"],
        heldout["baseline"],
    )


# --------------------------------------------------------------------------- command line


def _load_inputs(args: argparse.Namespace):
    from .config import load_params
    from .sim.scenario import load_scenario

    return load_scenario(args.scenario), load_params(args.params)


def _default_out(command: str, args: argparse.Namespace, scenario: Any, extra: str = "") -> Path:
    if args.out:
        return Path(args.out)
    name = re.sub(r"[^\w.-]+", "-", str(getattr(scenario, "name", "scenario")))
    return Path("out") / command / f"{name}{extra}-seed{args.seed}"


def _fmt(value: float | None, unit: str = "", digits: int = 0) -> str:
    return "–" if value is None else f"{value:.{digits}f}{unit}"


def _print_summary(label: str, summary: Mapping[str, Any]) -> None:
    s = summary
    print(
        f"{label}: {s['missions']} missions, success {_fmt(100 * s['success_rate'], ' %', 1)} "
        f"(decoy {s['decoy_landings']}, water {s['water_landings']}, aborted {s['aborted']}, "
        f"timeout {s['timeouts']}, error {s['errors']})"
    )
    print(
        f"  time to find median {_fmt(s['time_to_find_s']['median'], ' s')}, "
        f"p95 {_fmt(s['time_to_find_s']['p95'], ' s')}; sites visited median "
        f"{_fmt(s['sites_visited']['median'], '', 1)}; landing error median "
        f"{_fmt(s['landing_error_m']['median'], ' m', 2)}; detector rate "
        f"{_fmt(None if s['detector_rate'] is None else 100 * s['detector_rate'], ' %', 1)}"
    )


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived (a batch scheduler's stop, ``timeout``, ``kill``): the command ends
    as on Ctrl-C, its workers ended and its finished missions kept."""


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Raise :class:`Terminated` in the main thread on SIGTERM while the block runs.

    Without this, SIGTERM ends the parent at once and leaves its pool's worker processes
    running missions nobody collects. SIGINT is left as it is: a job started in the
    background inherits it ignored, on purpose, so that Ctrl-C in the terminal spares it.
    """

    def handler(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not cut the cleanup
        raise Terminated

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _exit_code(exc: KeyboardInterrupt) -> int:
    """128 + the signal's number, as a shell reports a process the signal ended."""
    return 128 + (signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT)


def _how(exc: KeyboardInterrupt) -> str:
    return "terminated" if isinstance(exc, Terminated) else "interrupted"


def _interrupted(exc: KeyboardInterrupt, *folders: Path) -> int:
    paths = [f / "missions.jsonl" for f in folders]
    done = sum(sum(1 for _ in p.open(encoding="utf-8")) for p in paths if p.exists())
    where = paths[0] if len(paths) == 1 else f"{folders[0].parent}/*/missions.jsonl"
    print(
        f"saliency-landing: {_how(exc)}; {done} finished missions are in {where}. "
        "Run the same command again to resume.",
        file=sys.stderr,
    )
    return _exit_code(exc)


def _cmd_campaign(args: argparse.Namespace) -> int:
    check_options(
        missions=args.missions, workers=args.workers, scheduler=args.scheduler, search=args.search
    )
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("campaign", args, scenario, f"-{args.search}")
    try:
        with _sigterm_as_interrupt():
            result = run_campaign(
                scenario,
                args.missions,
                out=out,
                seed=args.seed,
                search=args.search,
                params=params,
                workers=args.workers,
                scheduler=args.scheduler,
                mission=args.mission,
            )
    except KeyboardInterrupt as exc:
        return _interrupted(exc, out)
    _print_summary(f"campaign {getattr(scenario, 'name', '')} ({args.search})", result.aggregate)
    print(f"  wrote {out}/campaign.json, missions.jsonl and {len(result.figures)} figures")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    strategies = tuple(s.strip() for s in args.strategies.split(",") if s.strip())
    check_options(missions=args.missions, workers=args.workers, scheduler=args.scheduler)
    for s in strategies:
        check_options(search=s)
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("compare", args, scenario)
    try:
        with _sigterm_as_interrupt():
            result = compare(
                scenario,
                args.missions,
                out=out,
                seed=args.seed,
                strategies=strategies,
                params=params,
                workers=args.workers,
                scheduler=args.scheduler,
                mission=args.mission,
            )
    except KeyboardInterrupt as exc:
        return _interrupted(exc, *(out / s for s in strategies))
    print(result.markdown, end="")
    print(f"wrote {out}/compare.md, compare.json and {result.figure}")
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    check(args.trials >= 1, "trials", args.trials, "must be >= 1")
    check(
        args.missions_per_trial >= 1,
        "missions_per_trial",
        args.missions_per_trial,
        "must be >= 1",
    )
    check_options(workers=args.workers, scheduler=args.scheduler, search=args.search)
    resolve_mission(args.mission)
    scenario, params = _load_inputs(args)
    out = _default_out("tune", args, scenario, f"-{args.search}")
    try:
        with _sigterm_as_interrupt():
            result = tune(
                scenario,
                args.trials,
                out=out,
                missions_per_trial=args.missions_per_trial,
                holdout_missions=args.holdout_missions,
                seed=args.seed,
                search=args.search,
                params=params,
                workers=args.workers,
                scheduler=args.scheduler,
                mission=args.mission,
            )
    except KeyboardInterrupt as exc:
        print(
            f"saliency-landing: {_how(exc)}; the study is saved in {out}/optuna.journal. "
            "Run the same command again to resume.",
            file=sys.stderr,
        )
        return _exit_code(exc)
    _print_summary(f"best (trial {result.best_trial}) on the tuning seeds", result.tuning)
    _print_summary("best on held-out seeds", result.heldout)
    _print_summary("base parameters on held-out seeds", result.baseline)
    print(f"  wrote {result.params_path} (use it with --params) and {out}/tune.json")
    return 0


def _int_arg(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _common_arguments(parser: argparse.ArgumentParser, *, missions: bool = True) -> None:
    parser.add_argument(
        "--scenario",
        required=True,
        metavar="NAME|FILE",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a scenario TOML file; "
        "each mission draws its variation from the scenario's [randomize] table",
    )
    if missions:
        parser.add_argument(
            "--missions", type=_int_arg, required=True, metavar="N", help="number of missions"
        )
    parser.add_argument(
        "--seed",
        type=_int_arg,
        default=0,
        metavar="S",
        help="campaign seed; mission i's seed comes from numpy SeedSequence(S).spawn (default: 0)",
    )
    parser.add_argument(
        "--workers",
        type=_int_arg,
        default=None,
        metavar="W",
        help="processes running missions (default: the cores available; 1 runs in this process)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on Dask: tcp://HOST:PORT of an existing cluster (its workers need "
        "saliency-landing installed), or 'local' for a LocalCluster of --workers processes",
    )
    parser.add_argument("--params", default=None, metavar="FILE", help="parameter TOML file")
    parser.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="output folder; running again with the same folder resumes "
        "(default: out/COMMAND/SCENARIO-...-seedS)",
    )
    parser.add_argument(
        "--mission",
        default=DEFAULT_MISSION,
        metavar="MODULE:FUNCTION",
        help="mission function f(scenario, *, seed, params, search) -> summary dict, to run "
        "another simulator (default: %(default)s)",
    )


def register_commands(subparsers: Any) -> None:
    """Add the ``campaign``, ``compare`` and ``tune`` subcommands to an argparse subparsers
    object; each sets ``func(args) -> exit code``."""
    strategies = ", ".join(STRATEGIES)
    p = subparsers.add_parser(
        "campaign",
        help="run many randomised missions and aggregate the outcomes",
        description="Run N randomised missions of a scenario (process pool, or Dask) and write "
        "DIR/missions.jsonl (one line a mission, as it finishes), DIR/campaign.json (success "
        "rate, landings on decoys or water, time to find, ...) and DIR/figures/. Same seed, "
        "same missions, whichever executor runs them. Ctrl-C (exit 130) or SIGTERM (exit "
        "143) ends the workers and keeps the finished missions; running the same command "
        "again resumes.",
    )
    _common_arguments(p)
    p.add_argument(
        "--search",
        default="utility",
        metavar="STRATEGY",
        help=f"global search strategy: {strategies} (default: utility, the paper's)",
    )
    p.set_defaults(func=_cmd_campaign)

    p = subparsers.add_parser(
        "compare",
        help="run the same missions under every search strategy and tabulate",
        description="Fly the same seeds (same variations) under each search strategy and write "
        "DIR/compare.md and DIR/compare.json (success rate, decoy landings, median and p95 "
        "time to find and sites visited per strategy), DIR/figures/compare_time_to_find_cdf.png, "
        "and each strategy's campaign in DIR/STRATEGY/.",
    )
    _common_arguments(p)
    p.add_argument(
        "--strategies",
        default=",".join(STRATEGIES),
        metavar="LIST",
        help="comma-separated strategies (default: %(default)s)",
    )
    p.set_defaults(func=_cmd_compare)

    p = subparsers.add_parser(
        "tune",
        help="tune the paper's empirical parameters with Optuna",
        description="Search the paper's empirical parameters (omega weights summing to 1, "
        "sigma_v, tau, beta, alpha, alpha_s, delta, xi, the saliency threshold) with Optuna's "
        "seeded TPE. Objective: success rate first, then median time to find. The best "
        "parameters are evaluated on held-out missions and written to DIR/tuned.toml for "
        "--params. The study is stored in DIR, so running again resumes it.",
    )
    _common_arguments(p, missions=False)
    p.add_argument("--trials", type=_int_arg, required=True, metavar="K", help="trials to run")
    p.add_argument(
        "--missions-per-trial",
        type=_int_arg,
        default=20,
        metavar="M",
        help="missions flown by each trial (default: %(default)s)",
    )
    p.add_argument(
        "--holdout-missions",
        type=_int_arg,
        default=None,
        metavar="H",
        help="held-out missions for the final evaluation (default: --missions-per-trial)",
    )
    p.add_argument(
        "--search",
        default="utility",
        metavar="STRATEGY",
        help=f"global search strategy: {strategies} (default: utility)",
    )
    p.set_defaults(func=_cmd_tune)
