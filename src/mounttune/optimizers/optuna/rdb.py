"""Database storage (:class:`optuna.storages.RDBStorage`): creation with heartbeats, and which errors are a
database briefly away (a restart)."""

from __future__ import annotations

import inspect
import random
import time
import warnings
from typing import Any

from .callbacks import _retry_callback

OPEN_WINDOW = 60.0  # s: how long opening a database storage retries a refused connection (a restart)


def _is_transient(exc: BaseException) -> bool:
    """Whether ``exc`` says the storage is briefly unreachable (a database restart): a connection
    error of sqlalchemy, raised as such or wrapped by optuna (``StorageInternalError`` from a commit)."""
    import sqlalchemy.exc

    seen: BaseException | None = exc
    for _ in range(5):
        if seen is None:
            return False
        if isinstance(seen, (sqlalchemy.exc.OperationalError, sqlalchemy.exc.InterfaceError)):
            return True
        if isinstance(seen, sqlalchemy.exc.DBAPIError) and seen.connection_invalidated:
            return True
        seen = seen.__cause__ or seen.__context__
    return False


def _rdb_storage(url: str, heartbeat_interval: int, grace_period: int) -> Any:
    """An :class:`optuna.storages.RDBStorage` with heartbeats; optuna's schema creation races when
    workers start together on a fresh database (``duplicate key value violates unique constraint
    "pg_type_typname_nsp_index"``), so a failed creation is retried a few times after a random pause."""
    import optuna
    import sqlalchemy.exc

    kwargs: dict[str, Any] = {"heartbeat_interval": heartbeat_interval, "grace_period": grace_period}
    callback = _retry_callback()
    params = inspect.signature(optuna.storages.RDBStorage).parameters
    kwargs["heartbeat_stale_trial_callback" if "heartbeat_stale_trial_callback" in params else "failed_trial_callback"] = callback
    rng = random.Random()
    for attempt in range(10):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(url, **kwargs)
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            if attempt == 9:
                raise
            time.sleep(rng.uniform(0.05, 0.3) * (attempt + 1))
    raise AssertionError("unreachable")


def _claimed(storage: Any, study_id: int) -> int:
    """The study's trials that are complete or will be (RUNNING, WAITING) on a database: one
    ``COUNT`` query, so that a worker can check it before each trial it creates (optuna's
    ``get_n_trials`` reads every unfinished trial back instead)."""
    import sqlalchemy as sa
    from optuna.storages._rdb.models import TrialModel
    from optuna.trial import TrialState

    states = [TrialState.COMPLETE, TrialState.RUNNING, TrialState.WAITING]
    query = sa.select(sa.func.count(TrialModel.trial_id)).where(TrialModel.study_id == study_id, TrialModel.state.in_(states))
    with storage.engine.connect() as connection:
        return int(connection.execute(query).scalar_one())
