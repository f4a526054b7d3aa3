"""Finding dead workers' trials: heartbeats on a database (:class:`_Heartbeats`), the sweep of stale
RUNNING trials on every store (:func:`_sweep`)."""

from __future__ import annotations

import datetime as _dt
import math
import threading
import time
import warnings
from typing import Any

from .callbacks import _fail_and_retry
from .settings import ORPHAN_FACTOR
from .storage import StoredStudy
from .workers import _JournalWorkers


class _Heartbeats:
    """Records the heartbeats of a database worker's in-flight trials: at once, then again once a
    trial's last beat is older than ``max(interval, grace/3)`` (checked every ``interval/2`` s).

    optuna's own heartbeat thread beats every trial every interval; a worker's batch stays in flight
    for seconds when several workers share the cores (a batch of 50 at 4 workers: ≈ 3 s), and a beat
    is a database transaction: beating only what could come near the grace period saves one or two
    transactions per trial, and a live trial's last beat is still never older than
    ``max(interval, grace/3) + interval/2`` (4.3 s at the defaults, against a grace period of 10 s;
    1.5 s at interval 1 s and grace 2 s)."""

    def __init__(self, stored: StoredStudy, interval: float) -> None:
        self._storage = stored.storage
        self._last: dict[int, float] = {}  # storage id of an in-flight trial → time of its last beat (monotonic)
        self._refresh = max(float(interval), stored.grace_period / 3)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._interval = float(interval) / 2
        self._thread = threading.Thread(target=self._beat, name="mounttune-heartbeat", daemon=True)
        self._thread.start()

    def add(self, tid: int) -> None:
        """Beat now for the trial of storage id ``tid``, and later while it is in flight."""
        self._storage.record_heartbeat(tid)
        with self._lock:
            self._last[tid] = time.monotonic()

    def discard(self, tid: int) -> None:
        with self._lock:
            self._last.pop(tid, None)

    def _beat(self) -> None:
        while not self._stop.wait(self._interval):
            with self._lock:
                now = time.monotonic()
                due = [tid for tid, last in self._last.items() if now - last >= self._refresh]
            for tid in due:
                try:
                    self._storage.record_heartbeat(tid)
                except Exception:  # the database is away: the main loop retries and reports
                    break
                with self._lock:
                    if tid in self._last:
                        self._last[tid] = time.monotonic()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def _sweep(stored: StoredStudy, workers: _JournalWorkers | None, trials: list[Any], own_numbers: set[int], own_ids: set[int], study_id: int) -> bool:
    """Fail (and retry) the RUNNING trials of dead workers among ``trials`` (the study's trials, just
    read); never a live worker's (this one's: ``own_numbers`` on the journal, ``own_ids``, storage
    ids, on a database). Whether any was failed here (then ``trials`` is out of date); trials failed
    by optuna's heartbeat check are not counted: the next read sees them."""
    import optuna
    from optuna.trial import TrialState

    study = stored.study
    running = [t for t in trials if t.state == TrialState.RUNNING]
    now = _dt.datetime.now()
    if stored.kind == "rdb":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        # a worker killed between creating a trial and recording its first heartbeat leaves a RUNNING
        # trial that no heartbeat will ever fail: taken as lost once older than ORPHAN_FACTOR grace
        # periods (the age first: the storage id costs a query and only old trials need one)
        old = [t for t in running if t.datetime_start is not None and (now - t.datetime_start).total_seconds() > ORPHAN_FACTOR * stored.grace_period]
        lost = [t.number for t in old if stored.storage.get_trial_id_from_study_id_trial_number(study_id, t.number) not in own_ids]
        _fail_and_retry(study, lost)
        return bool(lost)
    if workers is None:
        return False
    if not running:
        workers.survey()  # still clear dead workers' files
        return False
    live, dead, others = workers.survey()
    failed = []
    for t in running:
        if t.number in live or t.number in own_numbers:
            continue
        age = (now - t.datetime_start).total_seconds() if t.datetime_start is not None else math.inf
        # unlisted: killed between its ask and its listing, or left by an older mounttune; with no
        # other worker alive it is certainly an orphan, otherwise once older than the grace period
        if t.number in dead or others == 0 or age > stored.grace_period:
            failed.append(t.number)
    _fail_and_retry(study, failed)
    return bool(failed)
