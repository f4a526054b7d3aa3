"""``grid``: dense vectorised evaluation of a tensor grid, then non-dominated filtering.

Each variable gets ``points`` values, geometric on a log scale and uniform on a linear one; all
``points**v`` designs are evaluated in chunks by the exact H2 path. It is the exact reference for two
or three variables: its error is the grid spacing (for 1000 points per decade-spanning log axis,
about 0.2–0.7 % per variable), nothing else. The grid has no randomness: ``seed`` is only recorded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from .contract import Optimizer, Problem, Progress, Settings
from .front import Candidates, Front, Provenance

__all__ = ["CHUNK", "grid_designs", "GridSettings", "OPTIMIZER", "run"]

CHUNK = 65536  # designs per evaluation call: bounds the temporaries (~100 MB for the default study)


@dataclass(frozen=True)
class GridSettings(Settings):
    """``points``: grid values per variable (≥ 2; ``points**v`` designs in all)."""

    optimizer: ClassVar[str] = "grid"
    points: int = field(default=400, metadata={"minimum": 2})


def grid_designs(problem: Problem, points: int | NDArray[np.int64]) -> NDArray[np.float64]:
    """The tensor grid (points**v, v) of designs in SI units, first variable slowest."""
    pts = np.broadcast_to(np.asarray(points, dtype=int), (len(problem.variables),))
    axes = [v.from_unit(np.linspace(0.0, 1.0, int(p))) for v, p in zip(problem.variables, pts)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def run(problem: Problem, settings: GridSettings, seed: int | None = None, progress: Progress | None = None) -> Front:
    """Evaluate the grid and return its feasible front; ``progress(done, total)`` after each chunk."""
    t0 = time.perf_counter()
    X = grid_designs(problem, settings.points)
    n = X.shape[0]
    F = np.empty((n, len(problem.objectives)))
    C = np.empty((n, len(problem.constraint_names)))
    for start in range(0, n, CHUNK):
        sl = slice(start, min(n, start + CHUNK))
        ev = problem.evaluate(X[sl])
        F[sl], C[sl] = ev.F, ev.C
        if progress is not None:
            progress(sl.stop, n)
    prov = Provenance("grid", settings.as_dict(), seed, n, time.perf_counter() - t0, "tensor grid, exact H2 at every node")
    return Front.from_candidates(
        [v.name for v in problem.variables], problem.objectives, problem.constraint_names, problem.limits, Candidates(X, F, C), prov
    )


OPTIMIZER = Optimizer("grid", GridSettings, run)
