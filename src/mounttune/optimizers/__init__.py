"""Optimisers behind one interface: ``optimize(problem, method, settings, seed) -> Front``.

=========  ==================================================================================
grid       dense vectorised tensor grid + non-dominated filtering (exact reference, v ≤ 3)
ipopt      casadi + IPOPT epsilon-constraint sweep, exact derivatives of the exact RMS
optuna     multi-objective optuna (NSGA-II, TPE or GP), persisted, batched ask/tell
scipy      single objective (one metric or a weighted sum): differential evolution or local
=========  ==================================================================================

Each is registered in ``mounttune.optimizers.contract`` with its typed settings; every optimiser
returns a :class:`~mounttune.optimizers.front.Front` with provenance. Heavy dependencies (casadi,
optuna) are imported only when their optimiser runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .contract import (
    Problem,
    Progress,
    Settings,
    get_optimizer,
    optimizer_names,
    settings_for,
)
from .front import Candidates, Front, Provenance


def optimize(
    problem: Problem,
    method: str,
    settings: Settings | Mapping[str, Any] | None = None,
    seed: int | None = 0,
    progress: Progress | None = None,
    **run_options: Any,
) -> Front:
    """Run the optimiser registered as ``method`` on ``problem``.

    Parameters
    ----------
    problem : Problem
        Variables, objectives and constraints (SI units); see ``mounttune.optimizers.contract.Problem``.
    method : str
        A registered name (``mounttune.optimizers.contract.optimizer_names``); otherwise
        :class:`~mounttune.errors.InputError` naming ``optimizer``.
    settings : Settings, mapping or None
        The optimiser's settings dataclass, a table of them (validated as ``optimizer.<method>``),
        or ``None`` for the defaults.
    seed : int or None
        Seed of the optimiser's randomness (recorded in the provenance of every front).
    progress : callable(done, total), optional
        Called as the work advances.
    **run_options
        Options of the run that are not settings (optuna: ``results_dir``, ``study_name``, ...).

    Returns
    -------
    Front
        The feasible non-dominated designs, every evaluated candidate, provenance.

    Examples
    --------
    >>> from mounttune import QuarterCarProblem, parse_study
    >>> study = parse_study({"variables": {"k3": {"low": 1e4, "high": 1e5}, "c3": {"low": 100.0, "high": 3000.0}}})
    >>> front = optimize(QuarterCarProblem(study), "grid", {"points": 30})
    >>> front.provenance.optimizer, front.provenance.evaluations, bool(len(front) > 5)
    ('grid', 900, True)
    """
    opt = get_optimizer(method)
    return opt.run(problem, settings_for(method, settings), seed, progress, **run_options)


__all__ = ["Candidates", "Front", "Problem", "Progress", "Provenance", "Settings", "optimize", "optimizer_names"]
