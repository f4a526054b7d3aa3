"""``optuna``: multi-objective optuna (NSGA-II by default, TPE or GP), persisted, batched ask/tell.

Constraints go through optuna's constraint interface: each trial carries its normalised constraint
values (value − limit)/|limit| (feasible when ≤ 0) in the ``constraints`` system attribute that every
optuna sampler reads (one storage write per trial; ``Trial.set_constraint`` costs one per constraint).

Persistence: by default the study lives in a journal file, ``<results>/optuna.journal``
(:class:`optuna.storages.JournalStorage` on a :class:`~optuna.storages.journal.JournalFileBackend`,
~3 ms a trial here against ~30 ms for SQLite); ``storage`` takes any optuna storage URL instead
(``sqlite:///...``, ``postgresql+psycopg2://...``). ``trials`` is the *total* number of completed
trials wanted: running the same study again continues it, keeping every earlier trial, and adds
only what is missing (raise ``trials`` to add more). The optuna study name carries a fingerprint of
the problem (car, road, objectives, constraints, variables), so an edited study never mixes with
trials of an earlier definition.

Speed: trials are asked in batches of ``batch`` (by default one NSGA-II generation), evaluated
together by the vectorised exact H2 path, then told one by one, so a batch is never lost to an
interruption after it was evaluated. Trials with non-finite objectives (unstable designs) are told
as FAIL with their parameters kept.
"""

from __future__ import annotations

import hashlib
import math
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from .contract import Problem
from .front import Candidates, Front, Provenance

CONSTRAINTS_ATTR = "constraints"


def optuna_study_name(problem: Problem, base: str, sampler: str) -> str:
    """``<base>-<sampler>-<fingerprint>``: fingerprint = 10 hex digits of the problem definition."""
    fp = getattr(problem, "fingerprint", None)
    text = fp() if callable(fp) else repr((problem.variables, problem.objectives, problem.constraint_names, list(problem.limits)))
    return f"{base}-{sampler}-{hashlib.sha256(text.encode()).hexdigest()[:10]}"


def _sbx() -> Any:
    """Simulated binary crossover (Deb & Agrawal 1995): on the default study it lifts the 2000-trial
    hypervolume from ~98.4 % to ~98.9 % of the grid reference against optuna's uniform crossover."""
    import warnings

    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.nsgaii.SBXCrossover()


def _sampler(name: str, seed: int | None, population: int, limits: np.ndarray) -> Any:
    import optuna

    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(
            population_size=population, seed=seed, crossover=_sbx()
        )
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    if name == "gp":
        try:
            return optuna.samplers.GPSampler(seed=seed)
        except ImportError as exc:  # GPSampler needs torch
            raise InputError("optimizer.optuna.sampler", "gp", f"have its dependencies installed ({exc})") from None
    raise InputError("optimizer.optuna.sampler", name, "be one of nsga2, tpe, gp")


def _storage(storage: str | None, results_dir: Path | None) -> Any:
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    if storage:
        return storage
    if results_dir is None:
        return optuna.storages.InMemoryStorage()
    results_dir.mkdir(parents=True, exist_ok=True)
    return JournalStorage(JournalFileBackend(str(results_dir / "optuna.journal")))


def run_optuna(
    problem: Problem,
    settings: dict[str, Any],
    seed: int | None = 0,
    progress: Callable[[int, int], None] | None = None,
    storage: str | None = None,
    results_dir: str | Path | None = None,
    study_name: str = "study",
    stop_after: int | None = None,
) -> Front:
    """Run (or continue) the optuna study of ``problem``; see the module docstring.

    ``stop_after`` stops after that many new trials in this call (used to test interruption).
    """
    import optuna
    from optuna.trial import TrialState

    t0 = time.perf_counter()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    trials = int(settings.get("trials", 2000))
    sampler_name = str(settings.get("sampler", "nsga2"))
    population = int(settings.get("population", 50))
    batch = int(settings.get("batch", population))
    limits = np.asarray(problem.limits, dtype=float)
    name = optuna_study_name(problem, study_name, sampler_name)
    store = _storage(storage, Path(results_dir) if results_dir is not None else None)
    try:
        study = optuna.create_study(
            study_name=name,
            storage=store,
            directions=["minimize"] * len(problem.objectives),
            load_if_exists=True,
            sampler=optuna.samplers.RandomSampler(seed=0),
        )
    except Exception as exc:  # sqlalchemy, driver and URL errors all mean an unusable storage
        raise InputError("--storage", storage, f"be a reachable optuna storage ({type(exc).__name__}: {exc})") from None
    existing = study.get_trials(deepcopy=False)
    # trials left RUNNING by an interrupted run were never evaluated: close them as FAIL
    for frozen in existing:
        if frozen.state == TrialState.RUNNING:
            study.tell(frozen.number, state=TrialState.FAIL)
    done = sum(frozen.state == TrialState.COMPLETE for frozen in existing)
    resumed = done
    # a resumed study continues the random stream instead of replaying the first one
    study.sampler = _sampler(sampler_name, None if seed is None else seed + len(existing), population, limits)
    scale = np.where(limits != 0, np.abs(limits), 1.0)
    new = 0
    while done < trials and (stop_after is None or new < stop_after):
        k = min(batch, trials - done) if stop_after is None else min(batch, trials - done, stop_after - new)
        asked = [study.ask() for _ in range(k)]
        X = np.array([[t.suggest_float(v.name, v.low, v.high, log=v.log) for v in problem.variables] for t in asked])
        ev = problem.evaluate(X)
        for t, f, c in zip(asked, ev.F, ev.C):
            if not np.all(np.isfinite(f)):
                study.tell(t, state=TrialState.FAIL)
                continue
            _set_constraints(t, [0.0 if math.isnan(x) else float(x) for x in (c - limits) / scale])
            study.tell(t, [float(x) for x in f])
            done += 1
        new += k
        if progress is not None:
            progress(done, trials)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    X = np.array([[t.params[v.name] for v in problem.variables] for t in complete]).reshape(-1, len(problem.variables))
    F = np.array([t.values for t in complete], dtype=float).reshape(-1, len(problem.objectives))
    G = np.array([_get_constraints(t, len(limits)) for t in complete], dtype=float).reshape(-1, len(limits))
    C = G * scale + limits  # constraint values (SI) back from the normalised ones optuna holds
    prov = Provenance(
        "optuna",
        {"trials": trials, "sampler": sampler_name, "population": population, "batch": batch, "study_name": name,
         "storage": storage or (str(Path(results_dir) / "optuna.journal") if results_dir is not None else "in-memory")},
        seed,
        len(complete),
        time.perf_counter() - t0,
        f"optuna {optuna.__version__}; {resumed} completed trials found in storage, {new} asked in this run",
    )
    cand = Candidates(X, F, C, tuple(f"trial {t.number}" for t in complete))
    return Front.from_candidates([v.name for v in problem.variables], problem.objectives, problem.constraint_names, limits, cand, prov)


def _set_constraints(trial: Any, g: list[float]) -> None:
    """Store a trial's normalised constraint values where optuna's samplers read them."""
    if not g:
        return
    storage, trial_id = getattr(trial, "storage", None), getattr(trial, "_trial_id", None)
    if storage is not None and trial_id is not None:
        storage.set_trial_system_attr(trial_id, CONSTRAINTS_ATTR, g)
    else:  # pragma: no cover - other optuna versions
        for i, x in enumerate(g):
            trial.set_constraint(str(i), x)


def _get_constraints(trial: Any, n: int) -> list[float]:
    values = trial.constraints if hasattr(trial, "constraints") else trial.system_attrs.get(CONSTRAINTS_ATTR)
    if isinstance(values, dict):
        values = [values[k] for k in sorted(values, key=int)] if values else None
    return list(values) if values is not None and len(values) == n else [math.nan] * n
