"""``optuna``: multi-objective optuna (NSGA-II by default, TPE or GP), persisted, batched ask/tell.

Constraints go through optuna's public constraint interface: each trial gets its normalised constraint
values G = (value − limit)/|limit| (:func:`~mounttune.optimizers.constraints.normalised_constraints`,
feasible when ≤ 0) by :meth:`optuna.trial.Trial.set_constraint`, under the constraint's name, before
it is told; every optuna sampler reads them from the trial (optuna 5 deprecated the samplers'
``constraints_func`` argument for this). Journals written before keep their constraints under
optuna's older list format, which :attr:`optuna.trial.FrozenTrial.constraints` still reads.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError
from .constraints import constraint_scale, normalised_constraints
from .contract import (
    Optimizer,
    Problem,
    Progress,
    Settings,
)
from .front import Candidates, Front, Provenance

__all__ = ["JOURNAL", "OPTIMIZER", "optuna_study_name", "OptunaSettings", "run", "SAMPLERS"]

SAMPLERS: tuple[str, ...] = ("nsga2", "tpe", "gp")
JOURNAL = "optuna.journal"  # the journal file's name in the results folder


@dataclass(frozen=True)
class OptunaSettings(Settings):
    """``trials``: total completed trials wanted; ``sampler``: one of :data:`SAMPLERS`;
    ``population``: NSGA-II population (≥ 2); ``batch``: trials asked and evaluated together
    (default: one population); ``storage``: an optuna storage URL (default: the journal file)."""

    optimizer: ClassVar[str] = "optuna"
    trials: int = 2000
    sampler: str = field(default="nsga2", metadata={"choices": SAMPLERS})
    population: int = field(default=50, metadata={"minimum": 2})
    batch: int | None = None
    storage: str | None = None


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


def _sampler(name: str, seed: int | None, population: int) -> Any:
    import optuna

    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(population_size=population, seed=seed, crossover=_sbx())
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    if name == "gp":
        try:
            return optuna.samplers.GPSampler(seed=seed)
        except ImportError as exc:  # GPSampler needs torch
            raise InputError("optimizer.optuna.sampler", "gp", f"have its dependencies installed ({exc})") from None
    raise InputError("optimizer.optuna.sampler", name, "be one of " + ", ".join(SAMPLERS))


def _storage_errors() -> tuple[type[BaseException], ...]:
    """What opening a storage raises when the storage, not mounttune, is at fault."""
    import sqlalchemy.exc

    # URL, dialect and server errors (sqlalchemy); a missing database driver (ImportError); a
    # journal file that cannot be created or opened (OSError); optuna's schema-version mismatch
    return (sqlalchemy.exc.SQLAlchemyError, ImportError, OSError, RuntimeError)


def _open_study(problem: Problem, name: str, storage: str | None, results_dir: Path | None, storage_field: str) -> Any:
    """Create or load the optuna study ``name``; :class:`InputError` naming the storage if it fails."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    if storage:
        field_name, where = storage_field, storage
    elif results_dir is not None:
        field_name, where = "optuna journal", str(results_dir / JOURNAL)
    else:
        field_name, where = "optuna storage", "in-memory"
    try:
        if storage:
            store: Any = storage
        elif results_dir is not None:
            results_dir.mkdir(parents=True, exist_ok=True)
            store = JournalStorage(JournalFileBackend(where))
        else:
            store = optuna.storages.InMemoryStorage()
        return optuna.create_study(
            study_name=name,
            storage=store,
            directions=["minimize"] * len(problem.objectives),
            load_if_exists=True,
            sampler=optuna.samplers.RandomSampler(seed=0),
        )
    except _storage_errors() as exc:
        raise InputError(field_name, where, f"be a reachable optuna storage ({type(exc).__name__}: {exc})") from None


def run(
    problem: Problem,
    settings: OptunaSettings,
    seed: int | None = 0,
    progress: Progress | None = None,
    results_dir: str | Path | None = None,
    study_name: str = "study",
    stop_after: int | None = None,
    storage_field: str = "optimizer.optuna.storage",
) -> Front:
    """Run (or continue) the optuna study of ``problem``; see the module docstring.

    ``progress(completed, trials)`` after every batch. ``results_dir`` holds the journal when
    ``settings.storage`` is not set (neither: in memory); ``study_name`` is the base of the optuna
    study name; ``stop_after`` stops after that many new trials in this call (used to test
    interruption); ``storage_field`` names the storage setting as the user gave it, for errors.
    """
    import optuna
    from optuna.trial import TrialState

    t0 = time.perf_counter()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    trials, sampler_name, population = settings.trials, settings.sampler, settings.population
    batch = settings.batch if settings.batch is not None else population
    limits = np.asarray(problem.limits, dtype=float)
    names = tuple(problem.constraint_names)
    name = optuna_study_name(problem, study_name, sampler_name)
    folder = Path(results_dir) if results_dir is not None else None
    study = _open_study(problem, name, settings.storage, folder, storage_field)
    existing = study.get_trials(deepcopy=False)
    # trials left RUNNING by an interrupted run were never evaluated: close them as FAIL
    for frozen in existing:
        if frozen.state == TrialState.RUNNING:
            study.tell(frozen.number, state=TrialState.FAIL)
    done = sum(frozen.state == TrialState.COMPLETE for frozen in existing)
    resumed = done
    # a resumed study continues the random stream instead of replaying the first one
    study.sampler = _sampler(sampler_name, None if seed is None else seed + len(existing), population)
    new = 0
    while done < trials and (stop_after is None or new < stop_after):
        k = min(batch, trials - done) if stop_after is None else min(batch, trials - done, stop_after - new)
        asked = [study.ask() for _ in range(k)]
        X = np.array([[t.suggest_float(v.name, v.low, v.high, log=v.log) for v in problem.variables] for t in asked])
        ev = problem.evaluate(X)
        G = normalised_constraints(ev.C, limits)
        for t, f, g in zip(asked, ev.F, G):
            if not np.all(np.isfinite(f)):
                study.tell(t, state=TrialState.FAIL)
                continue
            for cname, gi in zip(names, g):
                t.set_constraint(cname, float(gi))
            study.tell(t, [float(x) for x in f])
            done += 1
        new += k
        if progress is not None:
            progress(done, trials)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    X = np.array([[t.params[v.name] for v in problem.variables] for t in complete]).reshape(-1, len(problem.variables))
    F = np.array([t.values for t in complete], dtype=float).reshape(-1, len(problem.objectives))
    G = np.array([_constraints(t, names) for t in complete], dtype=float).reshape(-1, len(limits))
    C = G * constraint_scale(limits) + limits  # constraint values (SI) back from the normalised ones optuna holds
    if settings.storage:
        where = settings.storage
    else:
        where = str(folder / JOURNAL) if folder is not None else "in-memory"
    prov = Provenance(
        "optuna",
        {"trials": trials, "sampler": sampler_name, "population": population, "batch": batch, "study_name": name, "storage": where},
        seed,
        len(complete),
        time.perf_counter() - t0,
        f"optuna {optuna.__version__}; {resumed} completed trials found in storage, {new} asked in this run",
    )
    cand = Candidates(X, F, C, tuple(f"trial {t.number}" for t in complete))
    return Front.from_candidates([v.name for v in problem.variables], problem.objectives, problem.constraint_names, limits, cand, prov)


def _constraints(trial: Any, names: tuple[str, ...]) -> list[float]:
    """A trial's normalised constraints in the problem's order: by name, or by position for journals
    written with optuna's older list format ("0", "1", ...); NaN where a trial has none."""
    values = trial.constraints
    if all(n in values for n in names):
        return [float(values[n]) for n in names]
    if all(str(i) in values for i in range(len(names))):
        return [float(values[str(i)]) for i in range(len(names))]
    return [math.nan] * len(names)


OPTIMIZER = Optimizer("optuna", OptunaSettings, run)
