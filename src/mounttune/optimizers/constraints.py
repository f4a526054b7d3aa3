"""The one normalised form of a constraint that every optimiser sees: ``G = (value − limit)/scale``.

A design is feasible when every ``G ≤ 0``. The scale is ``|limit|`` (a zero limit is scaled by 1, the
constraint's own unit), so that every quantity an optimiser handles is of order one whatever the
constraint's unit.
"""

from __future__ import annotations

import math
import typing
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["constraint_scale", "normalised_constraints"]


def constraint_scale(limits: ArrayLike) -> NDArray[np.float64]:
    """Normalising scale (c,) of each constraint: |limit|, or 1 (the constraint's own unit) for a zero limit."""
    lim = np.asarray(limits, dtype=float).reshape(-1)
    return np.where(lim != 0, np.abs(lim), 1.0)


@typing.overload
def normalised_constraints(C: NDArray[np.float64], limits: ArrayLike) -> NDArray[np.float64]: ...
@typing.overload
def normalised_constraints(C: list[Any], limits: ArrayLike) -> list[Any]: ...
def normalised_constraints(C: Any, limits: ArrayLike) -> Any:
    """Normalised constraints ``G = (C − limit)/scale`` (dimensionless); a design is feasible when G ≤ 0.

    Parameters
    ----------
    C : ndarray, shape (..., c), or list of c expressions
        Constraint values in SI units. A list (casadi expressions, one per constraint) is mapped
        term by term, so that IPOPT sees the same normalisation as the numeric optimisers.
    limits : array_like, shape (c,)
        Upper limits of the constraints, SI units; ``scale`` is :func:`constraint_scale`.

    Returns
    -------
    ndarray, shape (..., c), or list of c expressions
        ``G``. A NaN constraint value means "does not apply to this design" (the mount sag of a
        car without a mount) and gives ``G = 0``: satisfied, on its limit — the same rule as
        :meth:`Front.feasibility <mounttune.optimizers.front.Front.feasibility>`, and a finite value
        that optuna accepts. ``±inf`` stays ``±inf`` (infinitely violated / satisfied).

    Examples
    --------
    >>> normalised_constraints(np.array([[0.02, 0.5, np.nan, np.inf]]), [0.01, 0.0, 1.0, 1.0])
    array([[1. , 0.5, 0. , inf]])
    """
    lim = np.asarray(limits, dtype=float).reshape(-1)
    scale = constraint_scale(lim)
    if isinstance(C, list):
        return [0.0 if isinstance(c, float) and math.isnan(c) else (c - lv) / s for c, lv, s in zip(C, lim, scale)]
    C = np.asarray(C, dtype=float)
    with np.errstate(invalid="ignore"):
        G = (C - lim) / scale
    return np.where(np.isnan(C), 0.0, G)
