"""The design space of a study on a grid: objectives and constraints over two design variables.

:func:`design_space` evaluates the study problem on an n × n grid of two variables (geometric on a
log-scale variable, uniform otherwise; both bounds included) in ONE batched ``problem.evaluate``
call, the other variables held at a given design. With more than two variables it maps the two
that move the objectives most (:func:`influence`: each variable swept over its bounds alone, at the
given design). The report draws it as the design-space map (contours of every objective, the
boundary ``C = limit`` of every constraint, the front and the chosen designs).

Every value is the problem's own (exact H2 for the quarter car and the vehicle); between grid
points the map interpolates linearly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["DesignSpace", "SWEEP_POINTS", "design_space", "influence"]

Array = NDArray[np.float64]
SWEEP_POINTS = 9  # per variable, for the influence ranking


@dataclass(frozen=True)
class DesignSpace:
    """Objectives and constraint values on a grid of two design variables (SI units).

    Attributes
    ----------
    variables : tuple of str
        The two mapped variables (x, y).
    axes : tuple of ndarray, each shape (n,)
        Grid values of each, increasing, the bounds included.
    log : tuple of bool
        Whether each axis is on a log scale (the variable's search scale).
    X : ndarray, shape (n·n, v)
        Every grid design, all the problem's variables in its order; row ``j·n + i`` is
        ``(axes[0][i], axes[1][j])``.
    F : ndarray, shape (n, n, m)
        Objectives, ``F[j, i]`` at ``(axes[0][i], axes[1][j])``; inf where unstable.
    C : ndarray, shape (n, n, c)
        Constraint values (same layout); NaN where a metric does not apply.
    objectives, constraints : tuple of str
        Their names; ``limits`` (c,) the constraint limits (a design is feasible where C ≤ limit).
    fixed : dict
        The other variables and the values they are held at.
    influence : dict
        With more than two variables: each variable's influence score (:func:`influence`); else empty.
    """

    variables: tuple[str, str]
    axes: tuple[Array, Array]
    log: tuple[bool, bool]
    X: Array
    F: Array
    C: Array
    objectives: tuple[str, ...]
    constraints: tuple[str, ...]
    limits: Array
    fixed: dict[str, float]
    influence: dict[str, float]

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """(n, n): every constraint within its limit (a metric that does not apply, NaN, holds)."""
        with np.errstate(invalid="ignore"):
            return np.asarray(np.all(np.isnan(self.C) | (self.C <= self.limits), axis=-1) & np.all(np.isfinite(self.F), axis=-1))


def _axis(v: Any, n: int) -> Array:
    """n values of variable ``v`` over its bounds (geometric on a log scale), the bounds exact."""
    a = np.geomspace(v.low, v.high, n) if v.log else np.linspace(v.low, v.high, n)
    a[0], a[-1] = v.low, v.high
    return np.asarray(a, dtype=float)


def influence(problem: Any, at: Sequence[float], points: int = SWEEP_POINTS) -> dict[str, float]:
    """How much each variable moves the objectives, the others held at ``at``.

    Each variable is swept over its bounds (``points`` values, all variables in one batched
    ``evaluate``); its score is the sum over objectives of (max − min)/median of the finite values
    (a relative range, so objectives of different units add).
    """
    x0 = np.asarray(at, dtype=float)
    rows = []
    for k, v in enumerate(problem.variables):
        X = np.tile(x0, (points, 1))
        X[:, k] = _axis(v, points)
        rows.append(X)
    F = problem.evaluate(np.vstack(rows)).F.reshape(len(problem.variables), points, -1)
    score = {}
    for k, v in enumerate(problem.variables):
        total = 0.0
        for f in F[k].T:
            f = f[np.isfinite(f)]
            if f.size >= 2 and np.median(np.abs(f)) > 0:
                total += float((f.max() - f.min()) / np.median(np.abs(f)))
        score[v.name] = total
    return score


def design_space(problem: Any, variables: Sequence[str] | None = None, n: int = 60, at: Sequence[float] | None = None) -> DesignSpace:
    """The problem's objectives and constraints on an n × n grid of two variables.

    Parameters
    ----------
    problem : QuarterCarProblem or VehicleProblem
        Any problem with ``variables`` (bounds, scale), ``objectives``, ``constraint_names``,
        ``limits`` and a batched ``evaluate(X)``.
    variables : sequence of two str, optional
        The variables to map; default: the two variables of a two-variable problem, else the two
        most influential ones at ``at`` (:func:`influence`).
    n : int
        Grid points per variable (≥ 2).
    at : sequence of float, shape (v,), optional
        The design the other variables are held at (required with more than two variables).

    Returns
    -------
    DesignSpace
    """
    if n < 2:
        raise ValueError(f"n must be at least 2, got {n}")
    names = [v.name for v in problem.variables]
    if len(names) < 2:
        raise ValueError("a design-space map needs at least two variables")
    scores: dict[str, float] = {}
    if variables is None:
        if len(names) == 2:
            variables = names
        else:
            if at is None:
                raise ValueError("with more than two variables, `at` (the design the others are held at) is required")
            scores = influence(problem, at)
            variables = sorted(names, key=lambda k: (-scores[k], names.index(k)))[:2]
            variables = sorted(variables, key=names.index)
    if len(variables) != 2 or any(v not in names for v in variables) or variables[0] == variables[1]:
        raise ValueError(f"variables must be two different names of {names}, got {list(variables)}")
    ia, ib = names.index(variables[0]), names.index(variables[1])
    va, vb = problem.variables[ia], problem.variables[ib]
    xa, xb = _axis(va, n), _axis(vb, n)
    base = np.asarray(at, dtype=float) if at is not None else np.array([v.low for v in problem.variables])
    X = np.tile(base, (n * n, 1))
    A, B = np.meshgrid(xa, xb)  # B[j, i] = xb[j], A[j, i] = xa[i]
    X[:, ia], X[:, ib] = A.ravel(), B.ravel()
    ev = problem.evaluate(X)
    fixed = {k: float(base[j]) for j, k in enumerate(names) if j not in (ia, ib)}
    return DesignSpace(
        variables=(variables[0], variables[1]), axes=(xa, xb), log=(bool(va.log), bool(vb.log)), X=X,
        F=np.asarray(ev.F, dtype=float).reshape(n, n, -1), C=np.asarray(ev.C, dtype=float).reshape(n, n, -1),
        objectives=tuple(problem.objectives), constraints=tuple(problem.constraint_names),
        limits=np.asarray(problem.limits, dtype=float), fixed=fixed, influence=scores,
    )


def tolerance_box(design: Mapping[str, float], tolerance: Mapping[str, float], variables: Sequence[str]) -> dict[str, tuple[float, float]]:
    """The tolerance box ``x·(1 ± t)`` of ``design`` in ``variables`` (a variable without a
    tolerance: the point itself)."""
    return {v: (design[v] * (1 - tolerance.get(v, 0.0)), design[v] * (1 + tolerance.get(v, 0.0))) for v in variables}
