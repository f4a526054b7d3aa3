"""Robustness of chosen designs over a tolerance box of their design variables.

Rubber mounts vary with temperature, ageing and production. For a design x and relative
tolerances t_j (the study's ``[report.tolerance]``, default ±15 % k3, ±20 % c3) the box is
x_j·(1 − t_j) ≤ x'_j ≤ x_j·(1 + t_j) for the toleranced variables; the others stay at x_j.

The box is sampled on a dense tensor grid, ``points`` values per toleranced variable, linearly
spaced and odd in number, so the grid contains every corner and the centre. Every sample is
evaluated with the study problem's vectorised, exact-H2 ``evaluate``. The reported worst case is the
maximum over the samples: exact at each sample, and a lower bound of the true worst case over
the continuous box (equal to it when the metric's worst case lies on a corner, as it does for
metrics monotone in each variable).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..optimizers.contract import Problem

__all__ = ["MAX_SAMPLES", "Robustness", "VEHICLE_MAX_SAMPLES", "box_samples", "box_budget", "grid_points", "robustness"]

MAX_SAMPLES = 20_000
# a vehicle study's box: 5 values per toleranced variable for four variables (each sample is a
# whole-vehicle evaluation, ~0.3 ms)
VEHICLE_MAX_SAMPLES = 625


def grid_points(dims: int, max_samples: int = MAX_SAMPLES) -> int:
    """Points per toleranced variable: odd, at most 21, at most ``max_samples`` in all (≥ 3)."""
    if dims == 0:
        return 1
    n = min(21, int(np.floor(max_samples ** (1.0 / dims))))
    n = max(3, n - (1 - n % 2))
    return n


@dataclass(frozen=True)
class Robustness:
    """Metrics of one design over its tolerance box (SI units).

    ``X`` (s, v) are the samples, ``F`` (s, m) and ``C`` (s, c) their objectives and constraint
    values; row 0 is the nominal design (the centre). ``corners`` indexes the 2^d corner rows and
    ``coarse`` the 3^d rows at −1, 0, +1 tolerance on each axis (corners, mid-edges, centre), which
    the figures draw as bands.
    """

    tolerance: dict[str, float]
    points: int
    X: NDArray[np.float64]
    F: NDArray[np.float64]
    C: NDArray[np.float64]
    corners: NDArray[np.int64]
    coarse: NDArray[np.int64]

    @property
    def samples(self) -> int:
        return int(self.X.shape[0])

    @property
    def F_worst(self) -> NDArray[np.float64]:
        return np.max(self.F, axis=0)

    @property
    def F_best(self) -> NDArray[np.float64]:
        return np.min(self.F, axis=0)

    @property
    def C_worst(self) -> NDArray[np.float64]:
        with np.errstate(invalid="ignore"):
            return np.where(np.all(np.isnan(self.C), axis=0), np.nan, np.nanmax(np.where(np.isnan(self.C), -np.inf, self.C), axis=0))


def box_samples(x: NDArray[np.float64], names: tuple[str, ...], tolerance: dict[str, float], points: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64], int]:
    """Samples of the box around ``x`` (v,): rows (s, v), corner rows, coarse rows, points per axis.

    Row 0 is ``x`` itself.
    """
    tol_names = [n for n in names if tolerance.get(n, 0.0) > 0.0]
    d = len(tol_names)
    n = grid_points(d) if points is None else points
    u = np.linspace(-1.0, 1.0, n)
    axes = [u] * d
    grid = np.array(list(itertools.product(*axes))) if d else np.zeros((1, 0))
    rows = np.tile(np.asarray(x, dtype=float), (grid.shape[0], 1))
    for k, name in enumerate(tol_names):
        j = names.index(name)
        rows[:, j] = x[j] * (1.0 + tolerance[name] * grid[:, k])
    centre = np.flatnonzero(np.all(grid == 0.0, axis=1))
    order = np.concatenate([centre, np.setdiff1d(np.arange(grid.shape[0]), centre)])
    rows, grid = rows[order], grid[order]
    corners = np.flatnonzero(np.all(np.abs(grid) == 1.0, axis=1)) if d else np.zeros(0, dtype=np.int64)
    coarse = np.flatnonzero(np.all(np.isin(grid, (-1.0, 0.0, 1.0)), axis=1)) if d else np.zeros(1, dtype=np.int64)
    return rows, corners.astype(np.int64), coarse.astype(np.int64), n


def box_budget(vehicle: bool) -> int:
    """Samples of a tolerance box: :data:`VEHICLE_MAX_SAMPLES` for a vehicle study, else :data:`MAX_SAMPLES`."""
    return VEHICLE_MAX_SAMPLES if vehicle else MAX_SAMPLES


def robustness(problem: Problem, x: NDArray[np.float64], tolerance: dict[str, float], max_samples: int = MAX_SAMPLES) -> Robustness:
    """Evaluate the design ``x`` (v,) over its tolerance box (see the module docstring), with at
    most ``max_samples`` samples (:func:`grid_points`)."""
    names = tuple(v.name for v in problem.variables)
    dims = sum(1 for n in names if tolerance.get(n, 0.0) > 0.0)
    rows, corners, coarse, n = box_samples(np.asarray(x, dtype=float), names, tolerance, grid_points(dims, max_samples))
    ev = problem.evaluate(rows)
    return Robustness({k: v for k, v in tolerance.items() if k in names}, n, rows, ev.F, ev.C, corners, coarse)
