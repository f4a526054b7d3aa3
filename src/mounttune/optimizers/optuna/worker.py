"""The worker loop: ask a batch, evaluate it, tell it, until the study holds its total (:func:`run`)."""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import socket
import time
import uuid
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputError
from ..constraints import normalised_constraints
from ..contract import Problem, Progress
from ..front import Front
from .heartbeat import _Heartbeats, _sweep
from .mirror import _Mirror
from .rdb import _claimed
from .retry import _Retry
from .samplers import _distributions, _sampler
from .settings import (
    GRACE_PERIOD_S,
    HEARTBEAT_INTERVAL_S,
    FAST_BATCH_FRACTION,
    ORPHAN_FACTOR,
    RETRY_WINDOW_S,
    WORKER_ATTR,
    OptunaSettings,
    failure_cap,
    optuna_study_name,
)
from .signals import Interrupted, _Signals
from .storage import open_study
from .trials import _constraint_attrs, stored_front
from .workers import _JournalWorkers


def _evaluate(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str | None]]:
    """F, C of the designs X and, per design, why it failed (None if it did not): a batch whose
    evaluation raises is evaluated design by design, so only the designs that raise fail."""
    m, c = len(problem.objectives), len(problem.constraint_names)
    try:
        ev = problem.evaluate(X)
        F, C = np.asarray(ev.F, dtype=float).reshape(len(X), m), np.asarray(ev.C, dtype=float).reshape(len(X), c)
        reasons: list[str | None] = [None] * len(X)
    except Exception:
        F, C, reasons = np.full((len(X), m), np.nan), np.full((len(X), c), np.nan), []
        for i, x in enumerate(X):
            try:
                ev = problem.evaluate(x[None, :])
                F[i], C[i] = np.ravel(ev.F), np.ravel(ev.C)
                reasons.append(None)
            except Exception as exc:
                reasons.append(f"evaluation raised {type(exc).__name__}: {exc}")
    for i in range(len(X)):
        if reasons[i] is None and not np.all(np.isfinite(F[i])):
            reasons[i] = "non-finite objectives (an unstable design)"
    return F, C, reasons


def run(
    problem: Problem,
    settings: OptunaSettings,
    seed: int | None = 0,
    progress: Progress | None = None,
    results_dir: str | Path | None = None,
    study_name: str = "study",
    stop_after: int | None = None,
    storage_field: str = "optimizer.optuna.storage",
    exact_name: str | None = None,
    create: bool = True,
    heartbeat_interval: int = HEARTBEAT_INTERVAL_S,
    grace_period: int = GRACE_PERIOD_S,
    retry_window: float = RETRY_WINDOW_S,
    worker: int = 0,
    on_batch: Callable[[int], None] | None = None,
    record_worker: bool = False,
) -> Front:
    """Run (or continue) the optuna study of ``problem`` until it holds ``settings.trials`` complete
    trials; see the module docstring.

    ``progress(completed, trials)`` after every batch. ``results_dir`` holds the journal when
    ``settings.storage`` is not set (neither: in memory); ``study_name`` is the base of the optuna
    study name, or ``exact_name`` the whole name (``create=False``: the study must exist);
    ``stop_after`` stops after that many new trials in this call (used to test interruption);
    ``storage_field`` names the storage setting as the user gave it, for errors; ``worker`` (≥ 0)
    makes the sampler's seed differ between workers started on one study with one seed;
    ``on_batch(asked)`` is called after each batch is asked, before it is evaluated (tests);
    ``record_worker`` stores a study attribute ``mounttune.worker:<host>-<pid>-<id>`` for this worker
    (what ``mounttune study status`` counts as ``workers_seen``).
    """
    import optuna
    from optuna.trial import TrialState, create_trial

    t0 = time.perf_counter()
    space = _distributions(problem)
    trials, sampler_name, population = settings.trials, settings.sampler, settings.population
    batch = settings.batch if settings.batch is not None else population
    limits = np.asarray(problem.limits, dtype=float)
    names = tuple(problem.constraint_names)
    name = exact_name or optuna_study_name(problem, study_name, sampler_name)
    folder = Path(results_dir) if results_dir is not None else None
    stored = open_study(
        name, len(problem.objectives), settings.storage, folder, storage_field, create, heartbeat_interval, grace_period
    )
    study = stored.study
    cap = failure_cap(trials)
    new = failed_in_row = 0
    resumed = 0
    last_reason = ""
    with contextlib.ExitStack() as stack:
        quiet = stack.enter_context(warnings.catch_warnings())
        # the heartbeat is recorded here for batched ask/tell, which optuna's warning does not foresee
        warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used")
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        # a retried trial (RetryFailedTrialCallback copies system attributes) may already hold the
        # constraints of the failed one: the same design, so the same values
        warnings.filterwarnings("ignore", message="The constraint value is ignored because this constraint")
        del quiet
        signals = stack.enter_context(_Signals())
        retry = _Retry(retry_window, signals, stored.where, storage_field if stored.kind == "rdb" else "optuna journal")
        workers = _JournalWorkers(stored.journal) if stored.journal is not None else None
        if workers is not None:
            stack.callback(workers.close)
        beats = _Heartbeats(stored, heartbeat_interval) if stored.kind == "rdb" else None
        if beats is not None:
            stack.callback(beats.close)
        study_id = retry(lambda: stored.storage.get_study_id_from_name(name))
        storage = stored.storage
        mirror: _Mirror  # set below, once the storage's trials are counted
        eval_s: float | None = None  # how long the last batch took to evaluate (s)
        fast_limit = FAST_BATCH_FRACTION * heartbeat_interval  # s: below it a batch is written whole
        # this worker's trials asked and not yet told: storage id → parameters (and, on the journal,
        # → number: other workers learn from the listing which RUNNING trials are alive)
        inflight: dict[int, dict[str, float]] = {}
        numbers: dict[int, int] = {}

        def forget(tid: int) -> None:
            inflight.pop(tid, None)
            numbers.pop(tid, None)
            if beats is not None:
                beats.discard(tid)

        def tell_fail(tid: int, reason: str | None) -> None:
            def op() -> None:
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # closed by another worker
                    if reason:
                        storage.set_trial_user_attr(tid, "fail_reason", reason)
                    storage.set_trial_state_values(tid, TrialState.FAIL)

            retry(op)
            forget(tid)

        def tell_complete(tid: int, values: list[float], constraints: dict[str, float]) -> None:
            def op() -> None:
                # through the storage: optuna's Trial.set_constraint and study.tell read the trial back
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # taken for dead and closed by another worker
                    for attr, value in constraints.items():
                        storage.set_trial_system_attr(tid, attr, value)
                    storage.set_trial_state_values(tid, TrialState.COMPLETE, values)

            retry(op)
            forget(tid)

        def whole_trial(
            params: dict[str, float], attrs: dict[str, Any], values: list[float] | None, constraints: dict[str, float], reason: str | None, started: Any, ended: Any
        ) -> Any:
            """An evaluated draw as one finished trial: what the RUNNING protocol's records leave
            stored (parameters, the sampler's attributes, the constraints and values, or FAIL with
            its reason), with the batch's ask and evaluation times."""
            if values is None:
                t = create_trial(state=TrialState.FAIL, params=params, distributions=space, system_attrs=attrs, user_attrs={"fail_reason": reason})
            else:
                t = create_trial(state=TrialState.COMPLETE, values=values, params=params, distributions=space, system_attrs={**attrs, **constraints})
            t.datetime_start, t.datetime_complete = started, ended
            return t

        seen: list[Any] = []  # the study's trials at the last count
        waiting: list[Any] = []  # ... of them WAITING: failed trials enqueued again, asked first

        def counts() -> tuple[int, int, int]:
            # one read of the study per count: on a database every read fetches all workers'
            # unfinished trials again (optuna's cache keeps only finished ones)
            ts = study.get_trials(deepcopy=False)
            if _sweep(stored, workers, ts, set(numbers.values()), set(inflight), study_id):
                ts = study.get_trials(deepcopy=False)
            seen[:] = ts
            waiting[:] = sorted((t for t in ts if t.state == TrialState.WAITING), key=lambda t: t.number)
            done = sum(t.state == TrialState.COMPLETE for t in ts)
            # in flight: RUNNING trials, and other live journal workers' whole-trial draws being evaluated
            pending = workers.others_pending if workers is not None else 0
            return done, sum(t.state == TrialState.RUNNING for t in ts) + pending, len(ts)

        def pop_waiting() -> tuple[int, dict[str, float]] | None:
            """A WAITING trial made this worker's, as optuna's ask does (whoever sets it RUNNING owns
            it), with its parameters; None when none is left."""
            while waiting:
                t = waiting.pop(0)
                tid = storage.get_trial_id_from_study_id_trial_number(study_id, t.number)
                try:
                    if not storage.set_trial_state_values(tid, TrialState.RUNNING):
                        continue  # another worker took it
                except optuna.exceptions.UpdateFinishedTrialError:
                    continue
                params = {**t.system_attrs.get("fixed_params", {}), **t.params}
                missing = [v.name for v in problem.variables if v.name not in params]
                if missing:  # an enqueued trial without all parameters: drawn
                    params.update({n: x for n, x in mirror.draw()[0].items() if n in missing})
                for n in (v.name for v in problem.variables):
                    if n not in t.params:  # stored as optuna's suggest would
                        storage.set_trial_param(tid, n, space[n].to_internal_repr(params[n]), space[n])
                return tid, {v.name: float(params[v.name]) for v in problem.variables}
            return None

        def create_drawn(params: dict[str, float], attrs: dict[str, Any]) -> int:
            """A RUNNING trial holding the drawn ``params`` and the sampler's ``attrs`` (and, on a
            database, beating); its storage id.

            On a database it is created bare, then beats, then is written: optuna locks the study's
            row while it creates a trial (to number it), and a template's parameters and attributes
            would be written under that lock — four workers on two cores then queue on it (measured:
            ≈ 15 % fewer trials per second). Elsewhere one template: one journal record, not four."""
            if stored.kind != "rdb":
                template = create_trial(state=TrialState.RUNNING, params=params, distributions=space, system_attrs=attrs)
                return int(retry(lambda: storage.create_new_trial(study_id, template_trial=template)))
            tid = int(retry(lambda: storage.create_new_trial(study_id)))
            if beats is not None:  # from here a killed worker's trial is found by its heartbeat
                retry(lambda: beats.add(tid))

            def write() -> None:
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # closed by another worker
                    for n, x in params.items():
                        storage.set_trial_param(tid, n, space[n].to_internal_repr(x), space[n])
                    for key, value in attrs.items():
                        storage.set_trial_system_attr(tid, key, value)

            retry(write)
            return tid

        try:
            if record_worker:
                wid = workers.id if workers is not None else f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
                record = {"host": socket.gethostname(), "pid": os.getpid(), "worker": worker, "started": _dt.datetime.now().isoformat(timespec="seconds")}
                retry(lambda: study.set_user_attr(f"{WORKER_ATTR}{wid}", record))
            done, running, total = retry(counts)
            resumed = done
            # the sampler's seed: the study's seed, moved on by what the storage already holds (a resumed
            # study continues the random stream instead of replaying it) and by the worker's index, modulo
            # 2**32 (the generators' range; 7919 is odd, so distinct workers < 2**32 get distinct seeds)
            moved = None if seed is None else (seed + total + 7919 * worker) % 2**32
            sampler = _sampler(sampler_name, moved, population, space)
            # every store: the sampler draws on the copy (NSGA-II reads only COMPLETE trials, TPE and
            # GP also the RUNNING ones: pending points); its draws are checked equal to optuna's own
            mirror = _Mirror(sampler, problem, pending=sampler_name != "nsga2")
            while stop_after is None or new < stop_after:
                if signals.signum is not None:
                    break
                # the rule (module docstring): on the journal and in memory a batch whose evaluation is
                # expected well under the heartbeat interval is written once evaluated, each trial one
                # finished record; the first batch of a run, any after a slow one and every batch on a
                # database take the RUNNING protocol
                whole = stored.kind != "rdb" and eval_s is not None and eval_s < fast_limit
                # the journal: counted and published under the workers' claim lock, so that no two
                # workers ask the same missing trials (the total holds exactly, at any batch size)
                with workers.claim() if workers is not None else contextlib.nullcontext():
                    if workers is not None:
                        done, running, total = retry(counts)
                    missing = trials - done - running
                    k = min(batch, missing) if stop_after is None else min(batch, missing, stop_after - new)
                    if k > 0 and workers is not None:  # in flight for other workers' counts from now on
                        workers.pending(k)
                if missing <= 0:
                    if done >= trials:
                        break
                    time.sleep(0.1)  # others' in-flight trials may still fail: wait for them
                    done, running, total = retry(counts)
                    continue
                # (storage id or None: stored once evaluated, parameters, the sampler's attributes, the draw in the copy)
                asked: list[tuple[int | None, dict[str, float], dict[str, Any], int | None]] = []
                mirror.sync(seen)
                started = _dt.datetime.now()
                for _ in range(k):
                    got = retry(pop_waiting) if waiting else None
                    # a database has no claim lock: each new trial is created only while the study
                    # holds fewer than its total complete or to be (one COUNT), so workers that check
                    # at the same moment overshoot by at most one trial each (workers − 1 in all)
                    if got is None and stored.kind == "rdb" and retry(lambda: _claimed(storage, study_id)) >= trials:
                        break
                    if got is None:
                        params, attrs = mirror.draw()
                        if whole:  # stored only once evaluated
                            asked.append((None, params, attrs, mirror.last))
                            continue
                        got = create_drawn(params, attrs), params
                        asked.append((got[0], params, attrs, mirror.last))
                    else:
                        if beats is not None:
                            retry(lambda: beats.add(got[0]))
                        asked.append((got[0], got[1], {}, None))  # an enqueued trial: no draw of the copy
                    inflight[got[0]] = got[1]
                    if workers is not None:
                        numbers[got[0]] = int(storage.get_trial_number_from_id(got[0]))
                if not asked:  # the database's total was reached by others meanwhile: wait for their trials
                    time.sleep(0.1)
                    done, running, total = retry(counts)
                    continue
                # listed once per batch: a trial asked but not yet listed is left alone by other live
                # workers for a grace period, and the batch is asked in milliseconds
                if workers is not None:
                    workers.own(set(numbers.values()))
                    if not whole:  # its trials are RUNNING in the journal now: counted as such
                        workers.pending(0)
                if on_batch is not None:
                    on_batch(len(asked))
                X = np.array([[xs[v.name] for v in problem.variables] for _, xs, _, _ in asked]).reshape(len(asked), len(problem.variables))
                t_eval = time.perf_counter()
                F, C, reasons = _evaluate(problem, X)
                eval_s = time.perf_counter() - t_eval
                G = normalised_constraints(C, limits)
                finished = []  # the batch's trials stored only now: whole, in draw order
                ended = _dt.datetime.now()
                for (tid, xs, drawn_attrs, draw), f, g, reason in zip(asked, F, G, reasons):
                    values = None if reason is not None else [float(x) for x in f]
                    constraints = _constraint_attrs(names, g) if values is not None else {}
                    if draw is not None:
                        mirror.finish(draw, values, constraints)
                    if values is None:
                        failed_in_row += 1
                        last_reason = reason or ""
                    else:
                        failed_in_row = 0
                    if tid is None:
                        finished.append(whole_trial(xs, drawn_attrs, values, constraints, reason, started, ended))
                    elif values is None:
                        tell_fail(tid, reason)
                    else:
                        tell_complete(tid, values, constraints)
                if finished:  # the journal: one append (in memory: optuna's add_trial each)
                    stored.add_finished(finished)
                if workers is not None:  # after the append: a count in between counts them twice, never not at all
                    workers.pending(0)
                new += len(asked)
                if workers is not None:
                    workers.own(set(numbers.values()))
                if failed_in_row >= cap:
                    raise InputError(
                        "study",
                        name,
                        f"have designs that can be evaluated: the last {failed_in_row} trials in a row failed "
                        f"(last reason: {last_reason}); check the variables' bounds",
                    )
                done, running, total = retry(counts)
                if progress is not None:
                    progress(done, trials)
            # the study is complete, but a dead worker's trial may still be RUNNING (its heartbeat or
            # orphan age not yet stale): keep sweeping, bounded, so that no trial is left RUNNING
            limit = time.monotonic() + ORPHAN_FACTOR * stored.grace_period + 5.0
            while stop_after is None and done >= trials and running > 0 and signals.signum is None and time.monotonic() < limit:
                time.sleep(0.5)
                done, running, total = retry(counts)
        finally:
            for tid in list(inflight):  # asked, never told: close them, none left RUNNING
                with contextlib.suppress(Exception):
                    tell_fail(tid, "interrupted")
        if signals.signum is not None:
            raise Interrupted(signals.signum)
        notes = f"optuna {optuna.__version__}; {resumed} completed trials found in storage, {new} asked in this run"
        if retry.retries:
            notes += f"; {retry.retries} storage operations retried"
        info = {"trials": trials, "sampler": sampler_name, "population": population, "batch": batch, "study_name": name, "storage": stored.where}
        return retry(lambda: stored_front(problem, study, info, seed, notes, t0))
