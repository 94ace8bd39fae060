"""Monte Carlo campaigns, search baselines compared, parameter tuning (the paper's future work).

A *campaign* runs N missions of one scenario. Mission ``i`` gets an integer seed from
``numpy.random.SeedSequence(S).spawn(N)[i]``; its variation of the scenario is drawn from
the scenario's ``[randomize]`` table with a generator derived from that seed
(:func:`variation_rng`), and the mission itself runs with the seed. The same ``S`` thus gives
the same missions, whichever executor runs them (in-process, a process pool, or Dask).

Output folder (``out``):

- ``missions.jsonl``: one line a mission, written as it finishes: the mission's summary
  without its wall-clock timings (:func:`is_timing_key`), plus ``index``, ``seed``,
  ``search`` and ``variation``. A mission that raised has ``outcome = "error"``, ``error``
  and ``traceback``. Lines are canonical JSON (sorted keys) and hold nothing that depends on
  the machine or the executor, so two runs with the same seed give the same lines.
- ``timings.jsonl``: each mission's wall time as measured here, and the timings its
  summary held (under ``mission``), kept apart so ``missions.jsonl`` stays exact.
- ``run.json``: what the folder holds (scenario, seed, search, parameters, mission
  function); running again with the same folder resumes, skipping finished missions.
- ``campaign.json``: the aggregate (``metrics.aggregate``), ``figures/*.png`` (``report``).

:func:`compare` runs the same seeds under every search strategy; :func:`tune` searches the
paper's empirical parameters with Optuna (TPE, seeded, stored in the folder so it resumes)
and evaluates the best on held-out seeds.

Modules: ``seeds``, ``task`` (one mission), ``store`` (the folder, resume), ``inputs`` (what a
scenario and parameters must agree on), ``executors``,
``run``, ``replay``, ``compare``, ``tune``.
"""

from .compare import CompareResult, compare, compare_markdown, compare_row
from .executors import (
    MissionExecutor,
    check_options,
    default_workers,
    open_executor,
    probe_scheduler,
    scheduler_address,
)
from .inputs import check_inputs
from .replay import Replay, replay_task
from .run import CampaignResult, run_campaign
from .seeds import mission_seeds, variation_rng
from .store import MissionLog, claim_folder
from .task import (
    DEFAULT_MISSION,
    DrawFn,
    MissionFn,
    MissionTask,
    execute,
    is_timing_key,
    jsonable,
    resolve_mission,
)
from .tune import TuneResult, params_as_trial, suggest_params, tune, tune_score

__all__ = [
    "DEFAULT_MISSION",
    "CampaignResult",
    "CompareResult",
    "DrawFn",
    "MissionExecutor",
    "MissionFn",
    "MissionLog",
    "MissionTask",
    "Replay",
    "TuneResult",
    "check_inputs",
    "check_options",
    "claim_folder",
    "compare",
    "compare_markdown",
    "compare_row",
    "default_workers",
    "execute",
    "is_timing_key",
    "jsonable",
    "mission_seeds",
    "open_executor",
    "params_as_trial",
    "probe_scheduler",
    "replay_task",
    "resolve_mission",
    "run_campaign",
    "scheduler_address",
    "suggest_params",
    "tune",
    "tune_score",
    "variation_rng",
]
