"""``grid``: dense vectorised evaluation of a tensor grid, then non-dominated filtering.

Each variable gets ``points`` values, geometric on a log scale and uniform on a linear one; all
``points**v`` designs are evaluated in chunks by the exact H2 path. It is the exact reference for two
or three variables: its error is the grid spacing (for 1000 points per decade-spanning log axis,
about 0.2–0.7 % per variable), nothing else. The grid has no randomness: ``seed`` is only recorded.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .contract import Optimizer, Problem, Progress, Settings
from .front import Candidates, Front, Provenance

__all__ = ["CHUNK", "check_grid_size", "grid_designs", "GridSettings", "MAX_DESIGNS", "OPTIMIZER", "require_finite", "run"]

CHUNK = 65536  # designs per evaluation call: bounds the temporaries (~100 MB for the default study)
# Every grid design is kept as a candidate (X, F, C: ~100 bytes each with the sort); 1e7 designs take
# about 15 s and 1.5 GB for the default study, 1e8 would need ~15 GB.
MAX_DESIGNS = 10_000_000


def check_grid_size(points: int, n_variables: int, field: str) -> int:
    """``points**n_variables`` if it is at most :data:`MAX_DESIGNS`, else :class:`InputError` naming ``field``.

    The one size rule of every tensor grid (the grid optimiser, IPOPT's coarse anchor grid, scipy's
    start grid), checked before anything is allocated.

    Examples
    --------
    >>> check_grid_size(400, 2, "--points")
    160000
    >>> check_grid_size(100000, 2, "--points")
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: --points must be at most 3162 for 2 variables (points**2 designs, at most 1e+07 in all: every design is kept in memory), got 100000
    """
    total = int(points) ** int(n_variables)
    if total > MAX_DESIGNS:
        most = int(MAX_DESIGNS ** (1.0 / n_variables) + 1e-9)
        raise InputError(
            field, points,
            f"be at most {most} for {n_variables} variable{'s' if n_variables != 1 else ''} "
            f"(points**{n_variables} designs, at most {MAX_DESIGNS:.0e} in all: every design is kept in memory)",
        )
    return total


def require_finite(problem: Problem, F: NDArray[np.float64], what: str) -> None:
    """:class:`InputError` naming the objectives when no design of ``F`` (n, m) has them all finite.

    An optimiser that only sees infinities cannot rank designs (IPOPT fails on every point, a search
    never improves): stop before it starts, and say which objectives are never finite.
    """
    finite = np.isfinite(F)
    if F.shape[0] and not finite.all(axis=1).any():
        never = [o for j, o in enumerate(problem.objectives) if not finite[:, j].any()] or list(problem.objectives)
        raise InputError(
            "objectives", ", ".join(never),
            f"be finite for at least one design; every one of the {F.shape[0]} designs of {what} gives inf or NaN",
        )


@dataclass(frozen=True)
class GridSettings(Settings):
    """``points``: grid values per variable (≥ 2; ``points**v`` designs in all, at most :data:`MAX_DESIGNS`)."""

    optimizer: ClassVar[str] = "grid"
    points: int = field(default=400, metadata={"minimum": 2})

    def check_size(self, n_variables: int, names: Mapping[str, str] | None = None) -> int:
        """The number of designs for ``n_variables`` variables; :class:`InputError` naming
        ``names["points"]`` (default ``optimizer.grid.points``) if there would be too many."""
        return check_grid_size(self.points, n_variables, (names or {}).get("points", "optimizer.grid.points"))


def grid_designs(problem: Problem, points: int | NDArray[np.int64], field: str = "points") -> NDArray[np.float64]:
    """The tensor grid (points**v, v) of designs in SI units, first variable slowest.

    :class:`InputError` naming ``field`` if it would hold more than :data:`MAX_DESIGNS` designs.
    """
    pts = np.broadcast_to(np.asarray(points, dtype=int), (len(problem.variables),))
    if int(np.prod([float(p) for p in pts])) > MAX_DESIGNS:
        check_grid_size(int(pts.max()), len(pts), field)
    axes = [v.from_unit(np.linspace(0.0, 1.0, int(p))) for v, p in zip(problem.variables, pts)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def run(problem: Problem, settings: GridSettings, seed: int | None = None, progress: Progress | None = None) -> Front:
    """Evaluate the grid and return its feasible front; ``progress(done, total)`` after each chunk."""
    t0 = time.perf_counter()
    settings.check_size(len(problem.variables))
    X = grid_designs(problem, settings.points, "optimizer.grid.points")
    n = X.shape[0]
    F = np.empty((n, len(problem.objectives)))
    C = np.empty((n, len(problem.constraint_names)))
    for start in range(0, n, CHUNK):
        sl = slice(start, min(n, start + CHUNK))
        ev = problem.evaluate(X[sl])
        F[sl], C[sl] = ev.F, ev.C
        if progress is not None:
            progress(sl.stop, n)
    require_finite(problem, F, f"the {settings.points}**{len(problem.variables)} grid")
    prov = Provenance("grid", settings.as_dict(), seed, n, time.perf_counter() - t0, "tensor grid, exact H2 at every node")
    return Front.from_candidates(
        [v.name for v in problem.variables], problem.objectives, problem.constraint_names, problem.limits, Candidates(X, F, C), prov
    )


OPTIMIZER = Optimizer("grid", GridSettings, run)
