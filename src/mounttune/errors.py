"""Errors raised at mounttune's edges.

Every user error names the field, echoes the value and states the rule, so the CLI can print it as
one line and exit with status 2.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["check_choice", "check_nonnegative", "check_positive", "closest", "InputError", "MounttuneError"]


class MounttuneError(Exception):
    """Base class of every error mounttune raises on purpose."""


class InputError(MounttuneError, ValueError):
    """A user-supplied value breaks a rule: ``field must <rule>, got <value>``."""

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} must {rule}, got {value!r}")


def check_positive(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InputError`."""
    v = _as_float(field, value)
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(field, value, f"be a finite number > 0{_u(unit)}")
    return v


def check_nonnegative(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and >= 0, else raise :class:`InputError`."""
    v = _as_float(field, value)
    if not (math.isfinite(v) and v >= 0.0):
        raise InputError(field, value, f"be a finite number >= 0{_u(unit)}")
    return v


def check_choice(field: str, value: str, choices: list[str] | tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`InputError`."""
    if value not in choices:
        raise InputError(field, value, "be one of " + ", ".join(choices))
    return value


def closest(value: Any, choices: list[str] | tuple[str, ...]) -> str:
    """`` (did you mean 'x'?)`` for the choice closest to a misspelt ``value``, or ``""`` when none is close.

    >>> closest("seet", ["vehicle", "seat", "nonlinear"])
    " (did you mean 'seat'?)"
    >>> closest("non-linear", ["vehicle", "seat", "nonlinear"])
    " (did you mean 'nonlinear'?)"
    """
    import difflib

    match = difflib.get_close_matches(str(value), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _as_float(field: str, value: Any) -> float:
    if isinstance(value, bool):
        raise InputError(field, value, "be a number")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(field, value, "be a number") from None


def _u(unit: str) -> str:
    return f" {unit}" if unit else ""
