"""Optimisers behind one interface: ``optimize(problem, method, settings, seed) -> Front``.

=========  ==================================================================================
grid       dense vectorised tensor grid + non-dominated filtering (exact reference, v ≤ 3)
ipopt      casadi + IPOPT epsilon-constraint sweep, exact derivatives of the exact RMS
optuna     multi-objective optuna (NSGA-II, TPE or GP), persisted, batched ask/tell
scipy      single objective (one metric or a weighted sum): differential evolution or local
=========  ==================================================================================

Every optimiser returns a :class:`~mounttune.optimize.front.Front` with provenance. Heavy
dependencies (casadi, optuna) are imported only when their optimiser runs.
"""

from __future__ import annotations

from typing import Any, Callable

from ..errors import InputError
from .contract import Problem
from .front import Candidates, Front, Provenance

Progress = Callable[[int, int], None]


def optimize(
    problem: Problem,
    method: str,
    settings: dict[str, Any],
    seed: int | None = 0,
    progress: Progress | None = None,
    **kwargs: Any,
) -> Front:
    """Run optimiser ``method`` on ``problem``; ``kwargs`` go to the optimiser (e.g. ``storage``)."""
    if method == "grid":
        from .grid import run_grid

        return run_grid(problem, settings, seed, progress)
    if method == "ipopt":
        from .ipopt import run_ipopt

        return run_ipopt(problem, settings, seed, progress)
    if method == "optuna":
        from .optuna import run_optuna

        return run_optuna(problem, settings, seed, progress, **kwargs)
    if method == "scipy":
        from .scipy import run_scipy

        return run_scipy(problem, settings, seed, progress)
    raise InputError("optimizer", method, "be one of grid, ipopt, optuna, scipy")
