"""``optuna``: multi-objective optuna (NSGA-II by default, TPE or GP), persisted, batched, many workers.

Constraints go through optuna's public constraint interface: each trial gets its normalised constraint
values G = (value − limit)/|limit| (:func:`~mounttune.optimizers.constraints.normalised_constraints`,
feasible when ≤ 0) in the format of :meth:`optuna.trial.FrozenTrial.set_constraint`, under the
constraint's name, before it is told; every optuna sampler reads them from the trial (optuna 5 deprecated the samplers'
``constraints_func`` argument for this). Journals written before keep their constraints under
optuna's older list format, which :attr:`optuna.trial.FrozenTrial.constraints` still reads.

Persistence: by default the study lives in a journal file, ``<results>/optuna.journal``
(:class:`optuna.storages.JournalStorage` on a :class:`~optuna.storages.journal.JournalFileBackend`);
``storage`` takes any optuna storage URL instead (``sqlite:///...``, ``postgresql+psycopg2://...``).
``trials`` is the *total* number of completed trials wanted in the study, however many processes
work on it: running the same study again continues it, keeping every earlier trial, and adds only
what is missing (raise ``trials`` to add more). The optuna study name carries a fingerprint of the
problem (car, road, objectives, constraints, variables), so an edited study never mixes with trials
of an earlier definition (``mounttune study`` names studies itself and compares definitions instead).

Many workers (processes on one or many machines) may run one study at once:

* before each batch a worker counts the study's COMPLETE and in-flight (RUNNING) trials and asks
  only what is missing. On the journal the count and the publication of the batch (``.pending``)
  happen under one lock (``<journal>.workers/.claim``), so no two workers ask the same missing
  trials: the study ends with exactly ``trials`` complete ones, at any batch size. A database has no
  such lock: each new trial is created only after a ``COUNT`` of the complete and in-flight trials
  finds fewer than ``trials``, so workers that check at the same moment each add at most one: the
  study ends with at most ``trials`` + workers − 1. A worker stops only when the study holds
  ``trials`` complete trials (it waits for others' in-flight trials, which may still fail);
* dead workers are found without touching live ones' trials. On a database (:class:`optuna.storages.RDBStorage`)
  through optuna's heartbeats (``heartbeat_interval``, ``grace_period``): a trial whose worker stopped
  beating is failed by :func:`optuna.storages.fail_stale_trials` and retried by
  :class:`optuna.storages.RetryFailedTrialCallback` (a trial created by a worker killed before its
  first heartbeat is taken as lost once older than :data:`ORPHAN_FACTOR` grace periods — mounttune's
  trials take milliseconds). optuna's journal store has no heartbeat, so
  each worker holds a kernel lock (``flock``) on its own file in ``<journal>.workers/`` for as long
  as it lives and lists its in-flight trials beside it: a worker whose lock is free is dead, its
  listed RUNNING trials are failed and retried the same way; a RUNNING trial no worker lists (killed
  between ask and listing, or left by an older mounttune) is failed once older than the grace period;
* a tell on a trial another worker already closed is skipped (``skip_if_finished``), never an error;
* a storage that stops answering (a database restart) is retried with exponential backoff for up to
  :data:`RETRY_WINDOW_S` seconds; trials evaluated meanwhile are told once it is back; opening a
  database retries a refused connection (for :data:`OPEN_WINDOW` s) only when that database answered
  this process before: one never reached is refused at once;
* SIGINT and SIGTERM stop a worker after its current batch (a second signal stops at once): its
  evaluated trials are stored or told, the others are told FAIL, none is left RUNNING; :class:`Interrupted`
  (a :class:`KeyboardInterrupt`) is raised afterwards with the signal's number.

The journal file is written under an ``flock`` lock (``optuna.journal.flock``), which the kernel
releases when its holder dies however it dies, so a crash never blocks the next run (optuna's
default symlink lock, left behind by SIGKILL, makes the next run wait for its grace period, or
forever with a relative path). A journal whose last record was cut (full disk, interrupted copy) is
repaired up to its last complete record, with a one-line warning and a copy of the damaged file
kept beside it; a journal damaged anywhere else is refused with a message saying where.

Speed: trials are asked in batches of ``batch`` (by default one NSGA-II generation) and evaluated
together by the vectorised exact H2 path. A trial's cost is the storage's, so the round trips are
cut with optuna's public API. The sampler draws on an in-memory copy of the study's trials
(:class:`_Mirror`: this worker's draws told there in place, as in optuna's own batched loop, other
workers' completed trials copied once each; NSGA-II is given the problem's search space instead of
inferring it, :func:`_fixed_space`), so no draw reads the stored trials — on a database every
worker's batch in flight — back, and nothing is deep-copied in the loop. The drawn trials are
optuna's own: tests compare every store and sampler against optuna's own batched ask/tell loop.

How a batch is stored is chosen by its measured evaluation time (``FAST_BATCH_FRACTION``):

* **whole trials** — on the journal and in memory, when the previous batch evaluated in under half
  the heartbeat interval (1 s at the default ``heartbeat_interval`` of 2 s): nothing is written
  before the evaluation; then each trial is stored as one finished trial with optuna's
  ``study.add_trial(create_trial(...))`` — its parameters, the sampler's system attributes, the
  constraints as ``Trial.set_constraint`` stores them and the objectives (or FAIL and its
  ``fail_reason``), started at the batch's ask. On the journal the batch's records are appended
  together (:func:`_held_backend`: one lock, one write, one ``fsync``). Nothing of the batch is
  RUNNING in the storage, so there is nothing to list, fail or retry: a worker killed
  mid-evaluation leaves no trace, and its designs are drawn anew rather than re-evaluated. Other
  journal workers count the batch as in flight from its draw to its append through the worker's
  ``<journal>.workers/<id>.pending`` file (:class:`_JournalWorkers`), so they do not ask it again;
* **the RUNNING protocol** — for the first batch of a run (no evaluation time is known yet), after a
  batch that took longer, and always on a database (optuna's ``RDBStorage`` writes a finished
  template trial row by row, a query per attribute, inside one transaction that holds the study's
  lock while it numbers the trial: measured with PostgreSQL at full load, one worker ran 2.1× faster
  but two workers at 0.55× the rate of this protocol, whose lock covers only a bare trial): each
  draw becomes a RUNNING trial written through the storage before it is evaluated
  (``create_new_trial``: one journal record with its parameters and the sampler's attributes; on a
  database a bare trial, its heartbeat, then its parameters, outside the lock), listed (journal) or
  beating (database) while it is evaluated, and told through the storage by its id (the
  constraints with ``set_trial_system_attr``, then ``set_trial_state_values``: optuna's ask,
  suggest and tell read the trial back several times), so that a slow batch is seen in flight by
  other workers and a dead worker's trials are failed and retried with their designs. Enqueued
  (WAITING) trials always take this path.

Either way a trial counts once it is stored finished, and no finished trial is ever lost. Each
count reads the study once; a database worker re-beats a trial only as it nears the grace period
(:class:`_Heartbeats`).
Trials with non-finite objectives (unstable designs) and trials
whose evaluation raised are told FAIL with their parameters and a ``fail_reason`` user attribute;
after ``max(100, trials)`` failures in a row the run stops with an :class:`InputError` (every design
fails: check the variables' bounds).
"""

from __future__ import annotations

from ..contract import Optimizer
from .callbacks import _fail_and_retry, _retry_callback
from .heartbeat import _Heartbeats, _sweep
from .journal import _cut_partial_tail, _held_backend, _journal_lock_class, repair_journal
from .mirror import _Mirror
from .rdb import OPEN_WINDOW, _is_transient, _rdb_storage
from .retry import _Retry
from .samplers import _distributions, _fixed_space, _sampler, _sbx
from .settings import (
    FAST_BATCH_FRACTION,
    GRACE_PERIOD_S,
    HEARTBEAT_INTERVAL_S,
    JOURNAL,
    MAX_RETRY,
    ORPHAN_FACTOR,
    RETRY_WINDOW_S,
    SAMPLERS,
    WORKER_ATTR,
    OptunaSettings,
    failure_cap,
    optuna_study_name,
)
from .signals import Interrupted, _Signals
from .storage import StoredStudy, _storage_errors, open_study
from .trials import _constraint_attrs, _constraints, iter_trials, stored_front
from .worker import _evaluate, run
from .workers import _JournalWorkers

__all__ = [
    "FAST_BATCH_FRACTION",
    "HEARTBEAT_INTERVAL_S",
    "GRACE_PERIOD_S",
    "Interrupted",
    "JOURNAL",
    "OPTIMIZER",
    "OptunaSettings",
    "RETRY_WINDOW_S",
    "SAMPLERS",
    "StoredStudy",
    "WORKER_ATTR",
    "iter_trials",
    "failure_cap",
    "open_study",
    "optuna_study_name",
    "repair_journal",
    "run",
    "stored_front",
]

OPTIMIZER = Optimizer("optuna", OptunaSettings, run)
