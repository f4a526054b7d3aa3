"""Storage operations retried with exponential backoff while a database is away (:class:`_Retry`)."""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from typing import Any

from ...errors import InputError
from .rdb import _is_transient
from .signals import Interrupted, _Signals


class _Retry:
    """Calls a storage operation, retrying transient failures with exponential backoff for up to
    ``window`` seconds (a database restart); stops retrying once a signal asked the run to stop."""

    def __init__(self, window: float, signals: _Signals, where: str, field_name: str) -> None:
        self.window, self.signals, self.where, self.field_name = window, signals, where, field_name
        self.retries = 0

    def __call__(self, fn: Callable[[], Any]) -> Any:
        deadline, delay = time.monotonic() + self.window, 0.05
        while True:
            try:
                return fn()
            except Exception as exc:
                if not _is_transient(exc):
                    raise
                if time.monotonic() > deadline:
                    raise InputError(self.field_name, self.where, f"answer within {self.window:g} s ({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
                if self.signals.signum is not None:
                    raise Interrupted(self.signals.signum) from None
                self.retries += 1
                time.sleep(delay * random.uniform(0.5, 1.5))
                delay = min(2 * delay, 2.0)
