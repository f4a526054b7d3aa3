"""The validators every table parser shares: allowed keys, tables, strings, integers, numbers.

Each raises :class:`~mounttune.errors.InputError` naming the key (``where``), echoing the value and
stating the rule, as the study file's messages read (``car.k3 must be a number > 0, got -1``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ...errors import InputError

__all__ = ["integer", "keys", "number", "string", "table", "tolerances"]


def keys(where: str, mapping: Mapping[str, Any], allowed: tuple[str, ...] | list[str]) -> None:
    """Every key of ``mapping`` (the table at ``where``) is one of ``allowed``."""
    for key in mapping:
        if key not in allowed:
            raise InputError(f"{where} key", key, "be one of " + ", ".join(allowed))


def table(where: str, value: Any) -> dict[str, Any]:
    """``value`` if it is a table (a dict)."""
    if not isinstance(value, dict):
        raise InputError(where, value, "be a table")
    return value


def string(where: str, value: Any) -> str:
    """``value`` if it is a string."""
    if not isinstance(value, str):
        raise InputError(where, value, "be a string")
    return value


def integer(where: str, value: Any, minimum: int | None = None) -> int:
    """``value`` if it is an integer (not a bool), at least ``minimum`` when given."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(where, value, "be an integer")
    if minimum is not None and value < minimum:
        raise InputError(where, value, f"be an integer >= {minimum}")
    return value


def number(where: str, value: Any, positive: bool = False, nonnegative: bool = False) -> float:
    """``value`` as a float if it is a finite number (not a bool), > 0 or >= 0 when asked."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(where, value, "be a number")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(where, value, "be a finite number")
    if positive and not v > 0:
        raise InputError(where, value, "be a number > 0")
    if nonnegative and not v >= 0:
        raise InputError(where, value, "be a number >= 0")
    return v


def tolerances(where: str, value: Any, allowed: tuple[str, ...] | list[str], allowed_what: str) -> dict[str, float]:
    """A table of relative tolerances: each key one of ``allowed``, each value in [0, 1).

    ``where`` names the table (``report.tolerance``, ``robust.tolerance``); ``allowed_what`` says
    what ``allowed`` are in the message (``the study's variables``).
    """
    out: dict[str, float] = {}
    for key, v in table(where, value).items():
        if key not in allowed:
            raise InputError(f"{where} key", key, f"be one of {allowed_what} (" + ", ".join(allowed) + ")")
        x = number(f"{where}.{key}", v, nonnegative=True)
        if not x < 1.0:
            raise InputError(f"{where}.{key}", v, "be a relative tolerance >= 0 and < 1 (0.15 is ±15 %)")
        out[key] = x
    return out
