"""Retrying failed trials: optuna's retry callback, and failing dead workers' trials with it."""

from __future__ import annotations

import warnings
from typing import Any

from .settings import MAX_RETRY


def _retry_callback() -> Any:
    """optuna's callback that enqueues a failed trial's parameters again (``RetryFailedTrialCallback``,
    renamed ``RetryHeartbeatStaleTrialCallback`` in optuna 4.9)."""
    import optuna

    cls = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return cls(max_retry=MAX_RETRY)


def _fail_and_retry(study: Any, numbers: list[int]) -> None:
    """Tell the RUNNING trials ``numbers`` FAIL and enqueue their parameters again (as the heartbeat
    path does with RetryFailedTrialCallback); a trial another worker closed first is skipped."""
    import optuna
    from optuna.trial import TrialState

    if not numbers:
        return
    failed = []
    for number in numbers:
        try:
            study.tell(number, state=TrialState.FAIL)
        except (ValueError, optuna.exceptions.UpdateFinishedTrialError):
            continue  # another worker closed it first
        failed.append(number)
    if failed:
        retry = _retry_callback()
        by_number = {t.number: t for t in study.get_trials(deepcopy=False)}
        for number in failed:
            retry(study, by_number[number])
