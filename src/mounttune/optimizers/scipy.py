"""``scipy``: one objective — a single metric or a weighted sum — by differential evolution or a local method.

The scalar objective is ``Σ w_j f_j`` over the study's objectives (SI units; ``objective = name``
means a weight of one on that metric, the default is the first objective). Variables are scaled to
[0, 1] (geometric for log-scale variables). Constraints are ``(value − limit)/|limit| ≤ 0``:

* ``differential_evolution`` (default): vectorised population evaluation, constraints by scipy's
  :class:`~scipy.optimize.NonlinearConstraint` (Lampinen's feasibility rules), seeded;
* ``SLSQP`` and ``trust-constr``: the same NonlinearConstraint, started from the best feasible
  point of a coarse grid;
* ``L-BFGS-B``, ``Nelder-Mead``, ``Powell`` (no constraint support): a quadratic penalty
  1e6·Σ max(0, g)² on the normalised violations, started likewise.

The front holds the single optimum (if feasible); every evaluated design is kept as a candidate.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .constraints import normalised_constraints
from .contract import Optimizer, Problem, Progress, Settings
from .front import Candidates, Front, Provenance, violation
from .grid import MAX_DESIGNS, grid_designs, require_finite

__all__ = ["max_evaluations", "METHODS", "OPTIMIZER", "PENALTY", "run", "ScipySettings", "START_DESIGNS", "START_GRID", "start_points"]

PENALTY = 1e6
METHODS: tuple[str, ...] = ("differential_evolution", "L-BFGS-B", "SLSQP", "Nelder-Mead", "Powell", "trust-constr")
START_GRID = 20  # coarse-grid points per variable for the local methods' starting point
START_DESIGNS = 100_000  # ... but at most this many start designs in all (20**4 would be 160 000)


@dataclass(frozen=True)
class ScipySettings(Settings):
    """``method`` (one of :data:`METHODS`); the scalar objective as one ``objective`` name or
    ``weights`` by objective name (≥ 0; default: the first objective); ``maxiter``; ``popsize``
    (differential evolution: population per variable); ``tol`` (differential evolution's relative
    tolerance). The objective names are checked against the problem by :meth:`check_objectives`."""

    optimizer: ClassVar[str] = "scipy"
    method: str = field(default="differential_evolution", metadata={"choices": METHODS})
    objective: str | None = None
    weights: dict[str, float] | None = None
    maxiter: int = 200
    popsize: int = 20
    tol: float = 1e-10

    @classmethod
    def check_together(cls, values: Mapping[str, Any], where: str) -> None:
        if values.get("objective") is not None and values.get("weights") is not None:
            raise InputError(where, "objective and weights", "give one of objective or weights")

    def check_size(self, n_variables: int, names: Mapping[str, str] | None = None) -> int:
        """The most designs a run may evaluate (every one is kept as a candidate); :class:`InputError`
        naming ``names["maxiter"]`` (default ``optimizer.scipy.maxiter``) if that exceeds
        :data:`~mounttune.optimizers.grid.MAX_DESIGNS`."""
        total = max_evaluations(self, n_variables)
        if total > MAX_DESIGNS:
            what = "(maxiter + 1)·popsize·variables" if self.method == "differential_evolution" else "start grid + maxiter"
            raise InputError(
                (names or {}).get("maxiter", "optimizer.scipy.maxiter"), self.maxiter,
                f"keep {what} at most {MAX_DESIGNS:.0e} evaluated designs (every one is kept in memory; "
                f"this run could evaluate {total:.3g})",
            )
        return total

    def check_objectives(self, objectives: tuple[str, ...], where: str | None = None) -> None:
        """:class:`InputError` unless ``objective`` and the ``weights`` keys are among ``objectives``."""
        where = where or "optimizer.scipy"
        rule = "be one of the study's objectives: " + ", ".join(objectives)
        if self.objective is not None and self.objective not in objectives:
            raise InputError(f"{where}.objective", self.objective, rule)
        for k in self.weights or {}:
            if k not in objectives:
                raise InputError(f"{where}.weights key", k, rule)

    def scalar_weights(self, objectives: tuple[str, ...]) -> NDArray[np.float64]:
        """Weights (m,) of the scalar objective over ``objectives`` (default: the first one alone)."""
        self.check_objectives(objectives)
        w = np.zeros(len(objectives))
        if self.weights is not None:
            for k, v in self.weights.items():
                w[objectives.index(k)] = v
        else:
            w[objectives.index(self.objective or objectives[0])] = 1.0
        return w


class _Stop(Exception):
    """Carries an :class:`InputError` out of scipy's callbacks (not a ValueError, so scipy lets it pass)."""

    def __init__(self, error: InputError) -> None:
        super().__init__(str(error))
        self.error = error


def start_points(n_variables: int) -> int:
    """Start-grid points per variable of the local methods: :data:`START_GRID`, fewer when
    ``START_GRID**v`` would exceed :data:`START_DESIGNS`."""
    return max(2, min(START_GRID, int(START_DESIGNS ** (1.0 / max(n_variables, 1)) + 1e-9)))


def max_evaluations(settings: ScipySettings, n_variables: int) -> int:
    """An upper estimate of the designs a run evaluates (differential evolution: every generation
    of popsize·v designs; the local methods: the start grid plus maxiter iterations)."""
    if settings.method == "differential_evolution":
        return (settings.maxiter + 1) * settings.popsize * n_variables
    return start_points(n_variables) ** n_variables + settings.maxiter


def run(problem: Problem, settings: ScipySettings, seed: int | None = 0, progress: Progress | None = None) -> Front:
    """Minimise the scalar objective; see the module docstring.

    ``progress(done, estimate)`` after every evaluation call: designs evaluated so far against an
    estimate of the total (differential evolution: (maxiter + 1) generations of popsize·v designs;
    the local methods: the start grid plus maxiter iterations), raised to ``done`` when passed.
    """
    from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

    t0 = time.perf_counter()
    method, maxiter, popsize, tol = settings.method, settings.maxiter, settings.popsize, settings.tol
    w = settings.scalar_weights(problem.objectives)
    limits = np.asarray(problem.limits, dtype=float)
    v = len(problem.variables)
    estimate = settings.check_size(v)
    hist_x: list[NDArray[np.float64]] = []
    hist_f: list[NDArray[np.float64]] = []
    hist_c: list[NDArray[np.float64]] = []
    cache: dict[bytes, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    done = 0

    def report(n: int) -> None:
        nonlocal done, estimate
        done += n
        estimate = max(estimate, done)
        if progress is not None:
            progress(done, estimate)

    def unit_to_x(Z: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([var.from_unit(np.clip(Z[:, j], 0.0, 1.0)) for j, var in enumerate(problem.variables)], axis=1)

    def evaluate(Z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Scalar objective (S,) and normalised constraints (S, c) of unit designs Z (S, v)."""
        key = Z.tobytes()
        if key in cache:
            return cache[key]
        X = unit_to_x(Z)
        ev = problem.evaluate(X)
        if not hist_x:  # the first population or start point: stop at once if nothing can be ranked
            try:
                require_finite(problem, ev.F, "the first evaluation call")
            except InputError as exc:  # scipy turns a ValueError of the callback into a RuntimeError
                raise _Stop(exc) from None
        hist_x.append(X)
        hist_f.append(ev.F)
        hist_c.append(ev.C)
        report(X.shape[0])
        with np.errstate(invalid="ignore"):
            s = np.where(np.all(np.isfinite(ev.F), axis=1), ev.F @ w, np.inf)
        # scipy's constraint handling needs finite values: an infinite violation becomes 1e30
        g = np.nan_to_num(normalised_constraints(ev.C, limits), posinf=1e30)
        cache.clear()
        cache[key] = (s, g)
        return s, g

    def as_rows(z: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
        z = np.asarray(z, dtype=float)
        return (z[None, :], True) if z.ndim == 1 else (z.T, False)

    def fun(z: NDArray[np.float64]) -> Any:
        Z, single = as_rows(z)
        s = evaluate(Z)[0]
        return float(s[0]) if single else s

    def cons(z: NDArray[np.float64]) -> Any:
        Z, single = as_rows(z)
        g = evaluate(Z)[1]
        return g[0] if single else g.T

    def penalised(z: NDArray[np.float64]) -> float:
        s, g = evaluate(np.asarray(z, dtype=float)[None, :])
        return float(s[0] + PENALTY * abs(s[0]) * np.sum(np.maximum(g[0], 0.0) ** 2))

    constraints = [NonlinearConstraint(cons, -np.inf, 0.0)] if limits.size else []
    if method == "differential_evolution":
        try:
            res = differential_evolution(
                fun, [(0.0, 1.0)] * v, seed=seed, maxiter=maxiter, popsize=popsize, tol=tol,
                constraints=constraints, vectorized=True, updating="deferred", polish=False,
            )
        except _Stop as stop:
            raise stop.error from None
        z_best, msg = res.x, str(res.message)
    else:
        Xc = grid_designs(problem, start_points(v))
        ev = problem.evaluate(Xc)
        require_finite(problem, ev.F, "the start grid")
        hist_x.append(Xc)
        hist_f.append(ev.F)
        hist_c.append(ev.C)
        report(Xc.shape[0])
        score = np.where(violation(ev.C, limits) == 0, ev.F @ w, np.inf)
        i0 = int(np.argmin(score)) if np.isfinite(score).any() else int(np.argmin(violation(ev.C, limits)))
        z0 = np.array([var.to_unit(Xc[i0, j]) for j, var in enumerate(problem.variables)], dtype=float)
        bounds = [(0.0, 1.0)] * v
        if method in ("SLSQP", "trust-constr"):
            # a 1e-9 back-off: these methods stop with violations of their tolerance (~1e-10)
            tight = [NonlinearConstraint(cons, -np.inf, -1e-9)] if limits.size else []
            res = minimize(fun, z0, method=method, bounds=bounds, constraints=tight, options={"maxiter": maxiter})
        else:
            res = minimize(penalised, z0, method=method, bounds=bounds, options={"maxiter": maxiter})
        z_best, msg = res.x, str(res.message)
    x_best = unit_to_x(np.asarray(z_best, dtype=float)[None, :])
    ev = problem.evaluate(x_best)
    X = np.vstack(hist_x + [x_best])
    F = np.vstack(hist_f + [ev.F])
    C = np.vstack(hist_c + [ev.C])
    status = ("",) * (X.shape[0] - 1) + (msg,)
    report(1)
    if progress is not None:
        progress(done, done)  # finished: the estimate was only an estimate
    prov = Provenance(
        "scipy",
        {"method": method, "weights": dict(zip(problem.objectives, w.tolist())), "maxiter": maxiter, "popsize": popsize, "tol": tol},
        seed,
        X.shape[0],
        time.perf_counter() - t0,
        f"scalar objective Σ w·f; {msg}",
    )
    # only the final design may be the front; every evaluation stays a candidate
    return Front.from_candidates(
        [var.name for var in problem.variables], problem.objectives, problem.constraint_names, limits,
        Candidates(X, F, C, status), prov, front_index=[X.shape[0] - 1],
    )


OPTIMIZER = Optimizer("scipy", ScipySettings, run)
