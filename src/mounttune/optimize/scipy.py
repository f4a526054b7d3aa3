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
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .contract import Problem
from .front import Candidates, Front, Provenance, violation
from .grid import grid_designs

PENALTY = 1e6


def scalar_weights(problem: Problem, settings: dict[str, Any]) -> NDArray[np.float64]:
    """Weights (m,) of the scalar objective from ``objective`` or ``weights`` (default: first objective)."""
    w = np.zeros(len(problem.objectives))
    if "weights" in settings:
        for k, v in settings["weights"].items():
            w[problem.objectives.index(k)] = float(v)
    else:
        w[problem.objectives.index(settings.get("objective", problem.objectives[0]))] = 1.0
    return w


def run_scipy(
    problem: Problem,
    settings: dict[str, Any],
    seed: int | None = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Front:
    """Minimise the scalar objective; see the module docstring."""
    from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

    t0 = time.perf_counter()
    method = str(settings.get("method", "differential_evolution"))
    maxiter = int(settings.get("maxiter", 200))
    popsize = int(settings.get("popsize", 20))
    tol = float(settings.get("tol", 1e-10))
    w = scalar_weights(problem, settings)
    limits = np.asarray(problem.limits, dtype=float)
    scale = np.where(limits != 0, np.abs(limits), 1.0)
    v = len(problem.variables)
    hist_x: list[NDArray[np.float64]] = []
    hist_f: list[NDArray[np.float64]] = []
    hist_c: list[NDArray[np.float64]] = []
    cache: dict[bytes, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}

    def unit_to_x(Z: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack([var.from_unit(np.clip(Z[:, j], 0.0, 1.0)) for j, var in enumerate(problem.variables)], axis=1)

    def evaluate(Z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Scalar objective (S,) and normalised constraints (S, c) of unit designs Z (S, v)."""
        key = Z.tobytes()
        if key in cache:
            return cache[key]
        X = unit_to_x(Z)
        ev = problem.evaluate(X)
        hist_x.append(X)
        hist_f.append(ev.F)
        hist_c.append(ev.C)
        with np.errstate(invalid="ignore"):
            s = np.where(np.all(np.isfinite(ev.F), axis=1), ev.F @ w, np.inf)
            g = np.nan_to_num((ev.C - limits) / scale, nan=0.0, posinf=1e30)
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
        res = differential_evolution(
            fun, [(0.0, 1.0)] * v, seed=seed, maxiter=maxiter, popsize=popsize, tol=tol,
            constraints=constraints, vectorized=True, updating="deferred", polish=False,
        )
        z_best, msg = res.x, str(res.message)
    else:
        Xc = grid_designs(problem, 20)
        ev = problem.evaluate(Xc)
        hist_x.append(Xc)
        hist_f.append(ev.F)
        hist_c.append(ev.C)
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
    cand = Candidates(X, F, C, status)
    feasible = bool(Front.feasibility(ev.F, ev.C, limits)[0])
    idx = np.array([X.shape[0] - 1] if feasible else [], dtype=np.int64)
    prov = Provenance(
        "scipy",
        {"method": method, "weights": dict(zip(problem.objectives, w.tolist())), "maxiter": maxiter, "popsize": popsize, "tol": tol},
        seed,
        X.shape[0],
        time.perf_counter() - t0,
        f"scalar objective Σ w·f; {msg}",
    )
    return Front(
        tuple(var.name for var in problem.variables), tuple(problem.objectives), tuple(problem.constraint_names), limits,
        X[idx], F[idx], C[idx], tuple(status[i] for i in idx), cand, prov, idx,
    )
