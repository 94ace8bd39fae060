"""Tuning the paper's empirical parameters with Optuna (TPE, seeded, resumable)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Params, check, dump_params_toml, to_dict
from ..errors import require
from .executors import MissionExecutor, check_options, executor_for
from .run import run_campaign
from .store import check_folder, claim_folder, scenario_digest
from .task import DEFAULT_MISSION, DrawFn, MissionFn, mission_name, resolve_mission

#: The ω weights of eq. (1), as SearchParams names them.
_OMEGA_KEYS = ("w_v", "w_p", "w_l", "w_a")


def suggest_params(trial: Any, base: Params) -> Params:
    """Parameters for one Optuna trial: the paper's empirical parameters sampled, others ``base``.

    The ω weights of eq. (1) are four positive raw values ``omega_*`` in [0.01, 1] divided by
    their sum, so they always sum to 1. Also sampled: σ_v (cells), τ_s (s, log scale),
    β (eq. 7), α (eq. 15), α_s (eq. 9), δ (eq. 12-13), ξ (eq. 13, the threshold on the
    log-Hu dissimilarity, in [0.3, 1.6]) and the saliency threshold (Otsu, or a fraction
    of max S).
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
        xi=trial.suggest_float("xi", 0.3, 1.6),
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


def params_digest(params: Params) -> str:
    """12 hex digits of the SHA-256 of the parameters' TOML: the name of a trial's folder."""
    return hashlib.sha256(dump_params_toml(params).encode()).hexdigest()[:12]


def _open_study(optuna: Any, out: Path, base: Params) -> Any:
    """The study stored in ``out/optuna.journal`` (created with trial 0 = ``base``).

    A trial left running by a killed run is failed and enqueued again with the same values.
    """
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(out / "optuna.journal")))
    study = optuna.create_study(
        study_name="tune", storage=storage, direction="maximize", load_if_exists=True
    )
    for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study.tell(stale.number, state=TrialState.FAIL)
        study.enqueue_trial(stale.params)
    if not study.trials:
        study.enqueue_trial(params_as_trial(base))
    return study


@dataclass(frozen=True)
class _TuneSetup:
    """What a tuning run flies: the scenario, its folder, the base parameters, the seeds."""

    scenario: Any
    out: Path
    base: Params
    seed: int
    search: str
    missions_per_trial: int
    holdout: int  #: held-out missions

    def identity(self, mission: MissionFn | str) -> dict[str, Any]:
        """What ``out/run.json`` holds: resuming needs the same values."""
        return {
            "scenario": getattr(self.scenario, "name", None),
            "scenario_digest": scenario_digest(self.scenario),
            "seed": self.seed,
            "search": self.search,
            "params": to_dict(self.base),
            "missions_per_trial": self.missions_per_trial,
            "mission": mission_name(mission),
        }


def _run_trials(
    optuna: Any, study: Any, trials: int, setup: _TuneSetup, fly: Mapping[str, Any], show: bool
) -> int:
    """Ask, fly and tell trials until ``trials`` are complete; return how many are."""
    from optuna.trial import TrialState

    duration_s = float(getattr(setup.scenario, "duration_s", 1800.0))
    n = setup.missions_per_trial
    while True:
        done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        if len(done) >= trials:
            return len(done)
        # Seeded from (seed, completed trials): a resumed run samples what one run would.
        study.sampler = optuna.samplers.TPESampler(
            seed=int(np.random.SeedSequence([setup.seed, len(done)]).generate_state(1)[0])
        )
        trial = study.ask()
        trial_params = suggest_params(trial, setup.base)
        folder = setup.out / "trials" / params_digest(trial_params)
        result = run_campaign(setup.scenario, n, out=folder, params=trial_params, **fly).aggregate
        score = tune_score(result, missions=n, duration_s=duration_s)
        trial.set_user_attr("folder", str(folder.relative_to(setup.out)))
        trial.set_user_attr("success_rate", result["success_rate"])
        trial.set_user_attr("time_to_find_median_s", result["time_to_find_s"]["median"])
        study.tell(trial, score)
        if show:
            print(
                f"trial {trial.number}: success {100 * result['success_rate']:.1f} %, "
                f"score {score:.4f} (best {study.best_value:.4f})",
                file=sys.stderr,
            )


def _evaluate(
    setup: _TuneSetup, best_params: Params, fly: Mapping[str, Any]
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The best parameters' aggregate on the tuning seeds, and the best and base parameters'
    aggregates (``"tuned"``, ``"baseline"``) on the held-out seeds."""
    out, n = setup.out, setup.missions_per_trial
    folder = out / "trials" / params_digest(best_params)
    tuning = run_campaign(setup.scenario, n, out=folder, params=best_params, **fly).aggregate
    heldout = {
        name: run_campaign(
            setup.scenario,
            setup.holdout,
            out=out / "heldout" / params_digest(p),
            params=p,
            first_index=n,
            **fly,
        ).aggregate
        for name, p in (("tuned", best_params), ("baseline", setup.base))
    }
    return tuning, heldout


def _write_outputs(
    setup: _TuneSetup,
    trials: int,
    best: Any,
    best_params: Params,
    tuning: dict[str, Any],
    heldout: dict[str, dict[str, Any]],
) -> Path:
    """Write ``out/tuned.toml`` (the best parameters) and ``out/tune.json``; return the TOML."""
    out, name = setup.out, getattr(setup.scenario, "name", None)
    params_path = out / "tuned.toml"
    header = (
        f"# saliency-landing tune: scenario {name!r}, seed {setup.seed}, "
        f"search {setup.search!r}, best of {trials} trials (trial {best.number})\n"
        f"# success: tuning {tuning['success_rate']:.3f} on {setup.missions_per_trial} missions, "
        f"held-out {heldout['tuned']['success_rate']:.3f} on {setup.holdout} "
        f"(base parameters: {heldout['baseline']['success_rate']:.3f})\n"
    )
    params_path.write_text(header + dump_params_toml(best_params), encoding="utf-8")
    report = {
        "scenario": name,
        "seed": setup.seed,
        "search": setup.search,
        "trials": trials,
        "missions_per_trial": setup.missions_per_trial,
        "holdout_missions": setup.holdout,
        "best_trial": best.number,
        "best_score": best.value,
        "best_values": best.params,
        "params_file": params_path.name,
        "folders": {
            "tuning": f"trials/{params_digest(best_params)}",
            "heldout": f"heldout/{params_digest(best_params)}",
            "baseline_heldout": f"heldout/{params_digest(setup.base)}",
        },
        "tuning": tuning,
        "heldout": heldout["tuned"],
        "baseline_heldout": heldout["baseline"],
    }
    (out / "tune.json").write_text(
        json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    return params_path


def _check_tune_options(trials: Any, missions_per_trial: Any, holdout: Any) -> None:
    """Counts of trials and missions, each >= 1; else :class:`ConfigError`."""
    check(isinstance(trials, int) and trials >= 1, "trials", trials, "must be >= 1")
    check(
        isinstance(missions_per_trial, int) and missions_per_trial >= 1,
        "missions_per_trial",
        missions_per_trial,
        "must be >= 1",
    )
    check(isinstance(holdout, int) and holdout >= 1, "holdout_missions", holdout, "must be >= 1")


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
    ``Params()``). The study is stored in ``out/optuna.journal``; running again resumes it (a
    trial cut short is flown again); the folder is tied to its scenario, seed, search, base
    parameters and ``missions_per_trial``. The TPE seed of the trial after k completed ones
    derives from ``seed`` and k, so a resumed run samples what an uninterrupted one would.
    The best parameters are then flown, with the base ones, on held-out missions
    ``missions_per_trial .. missions_per_trial+holdout_missions-1`` (``out/heldout/DIGEST/``)
    and written to ``out/tuned.toml``; ``out/tune.json`` summarises all of it.
    """
    holdout = missions_per_trial if holdout_missions is None else holdout_missions
    _check_tune_options(trials, missions_per_trial, holdout)
    check_options(workers=workers, scheduler=scheduler, search=search, seed=seed)
    optuna = require("optuna", "tune")
    base = params if params is not None else Params()
    setup = _TuneSetup(scenario, Path(out), base, seed, search, missions_per_trial, holdout)
    resolve_mission(mission)
    check_folder(setup.out, setup.identity(mission), "tuning run")
    common = {"seed": seed, "search": search, "mission": mission, "draw": draw}
    show = progress if progress is not None else sys.stderr.isatty()
    with executor_for(executor, workers, scheduler) as ex:
        claim_folder(setup.out, setup.identity(mission), "tuning run")  # once it can run
        study = _open_study(optuna, setup.out, base)
        fly = {**common, "figures": False, "progress": False, "executor": ex}
        done = _run_trials(optuna, study, trials, setup, fly, show)
        best = study.best_trial
        best_params = suggest_params(optuna.trial.FixedTrial(best.params), base)
        tuning, heldout = _evaluate(setup, best_params, fly)
    params_path = _write_outputs(setup, done, best, best_params, tuning, heldout)
    return TuneResult(
        setup.out,
        best_params,
        params_path,
        best.number,
        done,
        tuning,
        heldout["tuned"],
        heldout["baseline"],
    )
