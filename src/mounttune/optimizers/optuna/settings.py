"""The optuna optimiser's settings, constants, study names and failure cap."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import ClassVar

from ..contract import Problem, Settings

SAMPLERS: tuple[str, ...] = ("nsga2", "tpe", "gp")
JOURNAL = "optuna.journal"  # the journal file's name in the results folder
HEARTBEAT_INTERVAL_S = 2  # a database worker records the heartbeat of its in-flight trials this often
GRACE_PERIOD_S = 10  # ... and a trial whose heartbeat is older than this is failed (journal: unlisted trials)
RETRY_WINDOW_S = 120.0  # how long a worker keeps retrying a storage that stopped answering
WORKER_ATTR = "mounttune.worker:"  # study attribute prefix of a worker's record (``record_worker``)
ORPHAN_FACTOR = 3  # database: a RUNNING trial older than this many grace periods is taken as lost
MAX_RETRY = 3  # a failed-by-heartbeat trial is retried this many times (RetryFailedTrialCallback)
FAST_BATCH_FRACTION = 0.5  # a batch is stored whole once evaluated when the last one evaluated in under this × the heartbeat interval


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


def failure_cap(trials: int) -> int:
    """Failed trials in a row after which a run gives up: every design fails."""
    return max(100, trials)
