"""``grid``: dense vectorised evaluation of a tensor grid, then non-dominated filtering.

Each variable gets ``points`` values, geometric on a log scale and uniform on a linear one; all
``points**v`` designs are evaluated in chunks by the exact H2 path. It is the exact reference for two
or three variables: its error is the grid spacing (for 1000 points per decade-spanning log axis,
about 0.2–0.7 % per variable), nothing else.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from .contract import Problem
from .front import Candidates, Front, Provenance


def grid_designs(problem: Problem, points: int | NDArray[np.int64]) -> NDArray[np.float64]:
    """The tensor grid (points**v, v) of designs in SI units, first variable slowest."""
    pts = np.broadcast_to(np.asarray(points, dtype=int), (len(problem.variables),))
    axes = [v.from_unit(np.linspace(0.0, 1.0, int(p))) for v, p in zip(problem.variables, pts)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def run_grid(
    problem: Problem,
    settings: dict[str, Any],
    seed: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    chunk: int = 65536,
) -> Front:
    """Evaluate the grid and return its feasible front (``settings['points']`` per variable)."""
    t0 = time.perf_counter()
    X = grid_designs(problem, settings.get("points", 400))
    n = X.shape[0]
    F = np.empty((n, len(problem.objectives)))
    C = np.empty((n, len(problem.constraint_names)))
    for start in range(0, n, chunk):
        sl = slice(start, min(n, start + chunk))
        ev = problem.evaluate(X[sl])
        F[sl], C[sl] = ev.F, ev.C
        if progress is not None:
            progress(sl.stop, n)
    prov = Provenance("grid", dict(settings), seed, n, 0.0, "tensor grid, exact H2 at every node")
    front = Front.from_candidates(
        [v.name for v in problem.variables], problem.objectives, problem.constraint_names, problem.limits, Candidates(X, F, C), prov
    )
    return _with_time(front, t0)


def _with_time(front: Front, t0: float) -> Front:
    from dataclasses import replace

    return replace(front, provenance=replace(front.provenance, wall_time=time.perf_counter() - t0))
